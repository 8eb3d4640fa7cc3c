#include "map_builder/ros/serialized_messages.h"

#include <algorithm>
#include <array>
#include <boost/shared_array.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "map_builder/ros/msg_conversions.h"
#include "map_builder/util/errors.h"

namespace map_builder
{
namespace
{
namespace ser = ros::serialization;

void checkLength(std::uint64_t length, const char* what)
{
  if (length > std::numeric_limits<std::uint32_t>::max() - 4)
    throw core::MapBuilderError(std::string("the ") + what + " message would be " + std::to_string(length) +
                                " bytes, more than a ROS message can hold (4 GiB); use a smaller grid");
}

/// A buffer as serializeMessage() lays it out: the message's uint32 length, then the message.
ros::SerializedMessage allocateMessage(std::uint64_t length, const char* what)
{
  checkLength(length, what);
  ros::SerializedMessage message;
  message.num_bytes = length + 4;
  message.buf.reset(new std::uint8_t[message.num_bytes]);
  ser::OStream prefix(message.buf.get(), 4);
  prefix.next(std::uint32_t(length));
  message.message_start = message.buf.get() + 4;
  return message;
}

ser::OStream bodyStream(const ros::SerializedMessage& message)
{
  return ser::OStream(message.buf.get() + 4, std::uint32_t(message.num_bytes - 4));
}

/// The computed length and the bytes written must agree exactly, or the receiver misreads.
void expectFilled(ser::OStream& stream, const char* what)
{
  if (stream.getLength() != 0)
    throw core::MapBuilderError(std::string("internal error: the ") + what + " message is " +
                                std::to_string(stream.getLength()) + " bytes shorter than computed");
}

/// A message laid out in `room`'s tail and the array behind it: the buffer roscpp sends is that
/// array's own allocation, kept alive by the message.
template <typename T>
ros::SerializedMessage messageAround(const core::HeadroomArray<T>& array, std::uint8_t* room, std::size_t prefix)
{
  ros::SerializedMessage message;
  std::uint8_t* begin = room + (array.headroom() - prefix);
  message.buf = boost::shared_array<std::uint8_t>(begin, [owner = array.allocation()](std::uint8_t*) {});
  message.num_bytes = prefix + array.size();
  message.message_start = begin + 4;
  return message;
}

/**
 * A message whose body ends with `array` as a uint8/int8[] field: `write_prefix` writes the fields
 * before it into the stream it is given (up to, without, the array's length). In place when the
 * array has `prefix` bytes of headroom to take, else into a new buffer with the array copied.
 */
template <typename T, typename WritePrefix>
ros::SerializedMessage messageEndingWith(const core::HeadroomArray<T>& array, std::size_t prefix, const char* what,
                                         WritePrefix&& write_prefix)
{
  const std::uint64_t length = std::uint64_t(prefix) - 4 + array.size();
  checkLength(length, what);
  std::uint8_t* room = array.headroom() >= prefix ? array.takeHeadroom() : nullptr;
  ros::SerializedMessage message = room ? messageAround(array, room, prefix) : allocateMessage(length, what);
  ser::OStream stream(message.buf.get(), std::uint32_t(prefix));
  stream.next(std::uint32_t(length));
  write_prefix(stream);
  stream.next(std::uint32_t(array.size()));
  expectFilled(stream, what);
  if (!room && !array.empty())
    std::memcpy(message.buf.get() + prefix, array.data(), array.size());
  return message;
}

// visualization_msgs/Marker in its field order, split around `points`, which is written from the cubes.
void writeMarkerUpToPoints(ser::OStream& stream, const visualization_msgs::Marker& marker)
{
  stream.next(marker.header);
  stream.next(marker.ns);
  stream.next(marker.id);
  stream.next(marker.type);
  stream.next(marker.action);
  stream.next(marker.pose);
  stream.next(marker.scale);
  stream.next(marker.color);
  stream.next(marker.lifetime);
  stream.next(marker.frame_locked);
}

void writeMarkerAfterPoints(ser::OStream& stream, const visualization_msgs::Marker& marker)
{
  stream.next(marker.colors);
  stream.next(marker.text);
  stream.next(marker.mesh_resource);
  stream.next(marker.mesh_use_embedded_materials);
}

/// core::heightColor() as a message colour.
std_msgs::ColorRGBA heightColor(double t)
{
  const std::array<float, 3> rgb = core::heightColor(t);
  std_msgs::ColorRGBA color;
  color.r = rgb[0];
  color.g = rgb[1];
  color.b = rgb[2];
  color.a = 1.0f;
  return color;
}

/// The fields of octomap_msgs/Octomap before `data`.
void writeOctomapPrefix(ser::OStream& stream, const std_msgs::Header& header, bool binary, double resolution)
{
  stream.next(header);
  stream.next(std::uint8_t(binary ? 1 : 0));
  stream.next(std::string(core::OCTOMAP_TREE_ID));
  stream.next(resolution);
}

}  // namespace

std::size_t grid3DHeadroom(const std_msgs::Header& header)
{
  return 4 + ser::serializationLength(header) + ser::serializationLength(map_builder::GridSpec()) + 4;
}

std::size_t octomapHeadroom(const std_msgs::Header& header)
{
  return 4 + ser::serializationLength(header) + 1 + ser::serializationLength(std::string(core::OCTOMAP_TREE_ID)) +
         sizeof(double) + 4;
}

Serialized<Grid3D> serializeGrid3D(const core::DenseGrid& grid, const std_msgs::Header& header)
{
  const map_builder::GridSpec spec = toMsg(grid.spec());
  return { messageEndingWith(grid.cells(), grid3DHeadroom(header), "grid_3d",
                             [&](ser::OStream& stream)
                             {
                               stream.next(header);
                               stream.next(spec);
                             }) };
}

Serialized<octomap_msgs::Octomap> serializeOctomap(const core::OctomapPayload& payload, bool binary,
                                                   const std_msgs::Header& header)
{
  const core::PayloadBytes& data = binary ? payload.binary : payload.full;
  if (data.empty())
    throw core::MapBuilderError(std::string("the ") + (binary ? "binary" : "full") + " OctoMap payload was not built");
  return { messageEndingWith(data, octomapHeadroom(header), binary ? "octomap_binary" : "octomap_full",
                             [&](ser::OStream& stream)
                             { writeOctomapPrefix(stream, header, binary, payload.resolution); }) };
}

Serialized<visualization_msgs::MarkerArray> serializeOccupiedCellsMarkers(const core::OccupiedCubes& cubes,
                                                                          const core::GridSpec& spec,
                                                                          const std_msgs::Header& header)
{
  visualization_msgs::Marker clear;
  clear.header = header;
  clear.action = visualization_msgs::Marker::DELETEALL;

  visualization_msgs::Marker slab;  // each slab's, without its points
  slab.header = header;
  slab.ns = "occupied_cells";
  slab.type = visualization_msgs::Marker::CUBE_LIST;
  slab.action = visualization_msgs::Marker::ADD;
  slab.pose.orientation.w = 1.0;

  // Colours run over the OctoMap keys of the grid's lowest and highest layer.
  const std::pair<int, int> z_keys = core::gridZKeys(spec);
  const auto color = [&](const core::OccupiedCubes::Slab& s)
  { return heightColor(core::slabHeightFraction(s, z_keys)); };

  constexpr std::uint64_t POINT_BYTES = 3 * sizeof(double);                // geometry_msgs/Point
  const std::uint64_t slab_marker_bytes = ser::serializationLength(slab);  // with empty point and colour arrays
  std::uint64_t length = 4 + ser::serializationLength(clear);
  for (const core::OccupiedCubes::Slab& s : cubes.slabs())
    length += slab_marker_bytes + POINT_BYTES * s.count;
  ros::SerializedMessage message = allocateMessage(length, "occupied_cells_vis_array");
  ser::OStream stream = bodyStream(message);
  stream.next(std::uint32_t(1 + cubes.slabs().size()));
  stream.next(clear);
  // Each slab's marker is written up to its points, which the walk below fills in at each slab's cursor.
  std::vector<std::uint8_t*> cursors[core::OCTREE_ROOT_LEVEL + 1];  // per level, z from cubes.firstZ(level)
  for (const core::OccupiedCubes::Slab& s : cubes.slabs())
  {
    slab.id = int(65536 * s.level) + s.z;
    slab.scale.x = slab.scale.y = slab.scale.z = cubes.cubeSize(s.level);
    slab.color = color(s);
    writeMarkerUpToPoints(stream, slab);
    stream.next(std::uint32_t(s.count));
    std::vector<std::uint8_t*>& level_cursors = cursors[s.level];
    if (level_cursors.empty())
      level_cursors.assign(std::size_t(cubes.zCount(s.level)), nullptr);
    level_cursors[std::size_t(s.z - cubes.firstZ(s.level))] = stream.advance(std::uint32_t(POINT_BYTES * s.count));
    writeMarkerAfterPoints(stream, slab);
  }
  expectFilled(stream, "occupied_cells_vis_array");
  const double resolution = cubes.resolution();
  cubes.forEach(
      [&](unsigned level, int x, int y, int z)
      {
        const double centre[3] = { core::octreeBlockCentre(resolution, level, x),
                                   core::octreeBlockCentre(resolution, level, y),
                                   core::octreeBlockCentre(resolution, level, z) };
        std::uint8_t*& out = cursors[level][std::size_t(z - cubes.firstZ(level))];
        std::memcpy(out, centre, sizeof(centre));
        out += POINT_BYTES;
      });
  return { message };
}

}  // namespace map_builder
