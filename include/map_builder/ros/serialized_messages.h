#pragma once

#include "map_builder/core/dense_grid.h"
#include "map_builder/core/octomap_conversion.h"

#include <map_builder/Grid3D.h>
#include <octomap_msgs/Octomap.h>
#include <ros/message_traits.h>
#include <ros/serialization.h>
#include <ros/serialized_message.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>

namespace map_builder
{
/*
 * The large messages of a set_grid, serialised straight from the maps into the buffer roscpp
 * sends: byte for byte what ros::serialization::serializeMessage() makes of the message struct,
 * without building the struct first. A latched publisher serialises every message it is given,
 * so building a 10M-cell grid_3d or a marker array as a struct and then publishing it copies every
 * byte twice; these write each byte once, and can run on the build's threads.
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

/// map_builder/Grid3D: `header`, the grid's GridSpec, its 0/1 cells in SPEC section 1 order.
Serialized<Grid3D> serializeGrid3D(const core::DenseGrid& grid, const std_msgs::Header& header);

/**
 * octomap_msgs/Octomap of a serialised tree: the binary payload (free/occupied bits, as
 * octomap_server's octomap_binary) or the full one (log-odds), id "OcTree", resolution g.
 * @throws core::MapBuilderError if that payload was not made.
 */
Serialized<octomap_msgs::Octomap> serializeOctomap(const core::OctomapPayload& payload, bool binary,
                                                   const std_msgs::Header& header);

/**
 * visualization_msgs/MarkerArray for rviz: a DELETEALL marker, then per z layer k with a shown cell
 * one CUBE_LIST (namespace "occupied_cells", id k, cubes of edge g, one colour from blue at the
 * lowest layer through green to red at the highest) of the centres of its occupied cells, in index
 * order. A cell is shown unless its six face neighbours are all occupied (cells on the grid's faces
 * always show). One colour per marker instead of one per point keeps the array 24 bytes a cell.
 */
Serialized<visualization_msgs::MarkerArray> serializeOccupiedCellsMarkers(const core::DenseGrid& grid,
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
