#include "map_builder/ros/serialized_messages.h"

#include "map_builder/core/errors.h"
#include "map_builder/core/visible_cells.h"
#include "map_builder/ros/msg_conversions.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace map_builder
{
namespace
{
namespace ser = ros::serialization;

/// A buffer as serializeMessage() lays it out: the message's uint32 length, then the message.
ros::SerializedMessage allocateMessage(std::uint64_t length, const char* what)
{
  if (length > std::numeric_limits<std::uint32_t>::max() - 4)
    throw core::MapBuilderError(std::string("the ") + what + " message would be " + std::to_string(length) +
                                " bytes, more than a ROS message can hold (4 GiB); use a smaller grid");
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

void writeBytes(ser::OStream& stream, const void* data, std::size_t size)
{
  stream.next(std::uint32_t(size));
  if (size)
    std::memcpy(stream.advance(std::uint32_t(size)), data, size);
}

// visualization_msgs/Marker in its field order, split around `points`, which is written from the grid.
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

/// Blue at t = 0, green at 0.5, red at 1.
std_msgs::ColorRGBA heightColor(double t)
{
  std_msgs::ColorRGBA color;
  color.r = float(std::clamp(2.0 * t - 1.0, 0.0, 1.0));
  color.g = float(1.0 - std::abs(2.0 * t - 1.0));
  color.b = float(std::clamp(1.0 - 2.0 * t, 0.0, 1.0));
  color.a = 1.0f;
  return color;
}
}  // namespace

Serialized<Grid3D> serializeGrid3D(const core::DenseGrid& grid, const std_msgs::Header& header)
{
  const map_builder::GridSpec spec = toMsg(grid.spec());
  const std::vector<std::uint8_t>& cells = grid.cells();
  ros::SerializedMessage message = allocateMessage(
      std::uint64_t(ser::serializationLength(header)) + ser::serializationLength(spec) + 4 + cells.size(), "grid_3d");
  ser::OStream stream = bodyStream(message);
  stream.next(header);
  stream.next(spec);
  writeBytes(stream, cells.data(), cells.size());
  expectFilled(stream, "grid_3d");
  return { message };
}

Serialized<octomap_msgs::Octomap> serializeOctomap(const core::OctomapPayload& payload, bool binary,
                                                   const std_msgs::Header& header)
{
  const std::vector<std::int8_t>& data = binary ? payload.binary : payload.full;
  const char* what = binary ? "octomap_binary" : "octomap_full";
  if (data.empty())
    throw core::MapBuilderError(std::string("the ") + (binary ? "binary" : "full") + " OctoMap payload was not built");
  const std::string id = core::OCTOMAP_TREE_ID;
  const std::uint8_t binary_flag = binary ? 1 : 0;
  const double resolution = payload.resolution;
  ros::SerializedMessage message =
      allocateMessage(std::uint64_t(ser::serializationLength(header)) + sizeof(binary_flag) +
                          ser::serializationLength(id) + sizeof(resolution) + 4 + data.size(),
                      what);
  ser::OStream stream = bodyStream(message);
  stream.next(header);
  stream.next(binary_flag);
  stream.next(id);
  stream.next(resolution);
  writeBytes(stream, data.data(), data.size());
  expectFilled(stream, what);
  return { message };
}

Serialized<visualization_msgs::MarkerArray> serializeOccupiedCellsMarkers(const core::DenseGrid& grid,
                                                                         const std_msgs::Header& header)
{
  const core::GridSpec& spec = grid.spec();
  visualization_msgs::Marker clear;
  clear.header = header;
  clear.action = visualization_msgs::Marker::DELETEALL;

  visualization_msgs::Marker cubes;  // each layer's, without its points
  cubes.header = header;
  cubes.ns = "occupied_cells";
  cubes.type = visualization_msgs::Marker::CUBE_LIST;
  cubes.action = visualization_msgs::Marker::ADD;
  cubes.pose.orientation.w = 1.0;
  cubes.scale.x = cubes.scale.y = cubes.scale.z = spec.grid_size;

  // A centre coordinate depends on its own axis' index only.
  const int nz = spec.nz();
  std::vector<double> xs(static_cast<std::size_t>(spec.nx())), ys(static_cast<std::size_t>(spec.ny())),
      zs(static_cast<std::size_t>(nz));
  for (int i = 0; i < spec.nx(); ++i)
    xs[i] = core::cellCenter(spec, i, 0, 0).x();
  for (int j = 0; j < spec.ny(); ++j)
    ys[j] = core::cellCenter(spec, 0, j, 0).y();
  for (int k = 0; k < nz; ++k)
    zs[k] = core::cellCenter(spec, 0, 0, k).z();

  const core::VisibleCells shown(grid);
  constexpr std::uint64_t POINT_BYTES = 3 * sizeof(double);  // geometry_msgs/Point
  const std::uint64_t layer_marker_bytes = ser::serializationLength(cubes);  // with empty point and colour arrays
  std::uint64_t length = 4 + ser::serializationLength(clear);
  std::uint32_t markers = 1;
  for (const std::uint64_t count : shown.layerCounts())
  {
    if (count)
    {
      length += layer_marker_bytes + POINT_BYTES * count;
      ++markers;
    }
  }
  ros::SerializedMessage message = allocateMessage(length, "occupied_cells_vis_array");
  ser::OStream stream = bodyStream(message);
  stream.next(markers);
  stream.next(clear);
  for (int k = 0; k < int(shown.layerCounts().size()); ++k)  // NZ layers; none for a grid without cells
  {
    const std::uint64_t count = shown.layerCounts()[std::size_t(k)];
    if (!count)
      continue;
    cubes.id = k;
    cubes.color = heightColor(nz > 1 ? double(k) / double(nz - 1) : 0.0);
    writeMarkerUpToPoints(stream, cubes);
    stream.next(std::uint32_t(count));
    std::uint8_t* out = stream.advance(std::uint32_t(POINT_BYTES * count));
    shown.forEachInLayer(k, [&](int i, int j, int layer) {
      std::memcpy(out, &xs[std::size_t(i)], sizeof(double));
      std::memcpy(out + sizeof(double), &ys[std::size_t(j)], sizeof(double));
      std::memcpy(out + 2 * sizeof(double), &zs[std::size_t(layer)], sizeof(double));
      out += POINT_BYTES;
    });
    writeMarkerAfterPoints(stream, cubes);
  }
  expectFilled(stream, "occupied_cells_vis_array");
  return { message };
}

}  // namespace map_builder
