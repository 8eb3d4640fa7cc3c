#pragma once

#include <map_builder/Grid3D.h>
#include <octomap_msgs/Octomap.h>
#include <ros/message_traits.h>
#include <ros/serialization.h>
#include <ros/serialized_message.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>

#include <cstddef>
#include <utility>

#include "map_builder/geometry/dense_grid.h"
#include "map_builder/octomap/occupied_cubes.h"
#include "map_builder/octomap/octomap_conversion.h"

namespace map_builder
{
/*
 * The large messages of a set_grid, serialised straight from the maps into the buffer roscpp
 * sends: byte for byte what ros::serialization::serializeMessage() makes of the message struct,
 * without building the struct first. A latched publisher serialises every message it is given,
 * so building a 10M-cell grid_3d as a struct and then publishing it copies every byte twice. The
 * grid and the OctoMap payloads are built with headroom for their messages' headers and the
 * messages are written around them, so their bytes exist once, shared by the maps and roscpp.
 */

/**
 * A message of type M, already serialised. `publisher.publish(serialized)` on a publisher of M
 * sends these bytes as they are: the serializeMessage() specialisations at the end of this file
 * hand roscpp the buffer instead of serialising again (the traits are M's, so the topic's type,
 * md5sum and latching are exactly those of M).
 */
template <class M>
struct Serialized
{
  ros::SerializedMessage bytes;
};

/// The bytes of a grid_3d message in front of its cells (length, header, spec, array length): the
/// headroom a grid needs for serializeGrid3D() to write the message around its cells.
std::size_t grid3DHeadroom(const std_msgs::Header& header);

/// The bytes of an octomap_msgs/Octomap message in front of its data, for either payload: the
/// headroom a payload needs for serializeOctomap() to write the message around it.
std::size_t octomapHeadroom(const std_msgs::Header& header);

/**
 * map_builder/Grid3D: `header`, the grid's GridSpec, its 0/1 cells in doc/contract.md section 1 order. When
 * the grid's cells have grid3DHeadroom(header) bytes of headroom not yet taken, the message is
 * written in place around them (the message then shares the grid's allocation); otherwise the
 * cells are copied into a new buffer.
 * @throws core::MapBuilderError if the message would exceed 4 GiB.
 */
Serialized<Grid3D> serializeGrid3D(const core::DenseGrid& grid, const std_msgs::Header& header);

/**
 * octomap_msgs/Octomap of a serialised tree: the binary payload (free/occupied bits, as
 * octomap_server's octomap_binary) or the full one (log-odds), id "OcTree", resolution g. In place
 * around the payload when it has octomapHeadroom(header) bytes of headroom not yet taken, as
 * serializeGrid3D().
 * @throws core::MapBuilderError if that payload was not made, or the message would exceed 4 GiB.
 */
Serialized<octomap_msgs::Octomap> serializeOctomap(const core::OctomapPayload& payload, bool binary,
                                                   const std_msgs::Header& header);

/**
 * visualization_msgs/MarkerArray for rviz: a DELETEALL marker, then per slab of `cubes` (one cube
 * size at one height) one CUBE_LIST: namespace "occupied_cells", id 65536 * level + z (the slab's
 * level and z block coordinate), cubes of edge cubeSize(level) at OctoMap's node centres, one colour
 * by the slab's height within the grid's OctoMap layers (blue at the lowest, green, red at the
 * highest). One colour per marker instead of one per point keeps the array at 24 bytes a cube.
 * @param spec the grid the OctoMap was built from (its lowest and highest layer set the colours).
 * @throws core::MapBuilderError if the array would exceed 4 GiB.
 */
Serialized<visualization_msgs::MarkerArray> serializeOccupiedCellsMarkers(const core::OccupiedCubes& cubes,
                                                                          const core::GridSpec& spec,
                                                                          const std_msgs::Header& header);

}  // namespace map_builder

namespace ros
{
namespace message_traits
{
template <class M>
struct MD5Sum<map_builder::Serialized<M>>
{
  static const char* value() { return MD5Sum<M>::value(); }
  static const char* value(const map_builder::Serialized<M>&) { return value(); }
};
template <class M>
struct DataType<map_builder::Serialized<M>>
{
  static const char* value() { return DataType<M>::value(); }
  static const char* value(const map_builder::Serialized<M>&) { return value(); }
};
template <class M>
struct Definition<map_builder::Serialized<M>>
{
  static const char* value() { return Definition<M>::value(); }
  static const char* value(const map_builder::Serialized<M>&) { return value(); }
};
}  // namespace message_traits

namespace serialization
{
// Publisher::publish(message) asks serializeMessage<M>(message) for the bytes it sends and latches.
template <>
inline SerializedMessage serializeMessage(const map_builder::Serialized<map_builder::Grid3D>& message)
{
  return message.bytes;
}
template <>
inline SerializedMessage serializeMessage(const map_builder::Serialized<octomap_msgs::Octomap>& message)
{
  return message.bytes;
}
template <>
inline SerializedMessage serializeMessage(const map_builder::Serialized<visualization_msgs::MarkerArray>& message)
{
  return message.bytes;
}
}  // namespace serialization
}  // namespace ros
