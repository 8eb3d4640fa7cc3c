#include "map_builder/ros/msg_conversions.h"

#include <algorithm>

#include "map_builder/util/errors.h"

namespace map_builder
{
namespace
{
// SetGrid requests, GridSpec messages and core::GridSpec carry the same eight fields.
template <class From, class To>
To copyGridFields(const From& from)
{
  To to;
  to.origin_x = from.origin_x;
  to.origin_y = from.origin_y;
  to.origin_z = from.origin_z;
  to.grid_size = from.grid_size;
  to.grid_number_x = from.grid_number_x;
  to.grid_number_y = from.grid_number_y;
  to.grid_number_z_hi = from.grid_number_z_hi;
  to.grid_number_z_lo = from.grid_number_z_lo;
  return to;
}
}  // namespace

core::GridSpec fromSetGridRequest(const SetGrid::Request& request)
{
  return copyGridFields<SetGrid::Request, core::GridSpec>(request);
}

core::GridFitRequest fromFitGridRequest(const FitGrid::Request& request)
{
  core::GridFitRequest fit;
  fit.grid_size = request.grid_size;
  fit.margin_m = request.margin;
  if (request.has_z_min)
    fit.z_min = request.z_min;
  if (request.has_z_max)
    fit.z_max = request.z_max;
  if (request.has_origin_z)
    fit.origin_z = request.origin_z;
  return fit;
}

core::GridSpec fromMsg(const map_builder::GridSpec& msg)
{
  return copyGridFields<map_builder::GridSpec, core::GridSpec>(msg);
}

map_builder::GridSpec toMsg(const core::GridSpec& spec)
{
  return copyGridFields<core::GridSpec, map_builder::GridSpec>(spec);
}

nav_msgs::MapMetaData toMapMetaData(const core::GridSpec& spec, const ros::Time& load_time)
{
  nav_msgs::MapMetaData info;
  info.map_load_time = load_time;
  info.resolution = float(spec.grid_size);
  info.width = std::uint32_t(spec.nx());
  info.height = std::uint32_t(spec.ny());
  info.origin.position.x = spec.origin_x;
  info.origin.position.y = spec.origin_y;
  info.origin.position.z = spec.origin_z;
  info.origin.orientation.w = 1.0;
  return info;
}

nav_msgs::OccupancyGrid toOccupancyGrid(const core::GridSpec& spec, const std::vector<std::uint8_t>& map2d,
                                        const std_msgs::Header& header)
{
  nav_msgs::OccupancyGrid grid;
  grid.header = header;
  grid.info = toMapMetaData(spec, header.stamp);
  grid.data.resize(map2d.size());
  std::transform(map2d.begin(), map2d.end(), grid.data.begin(),
                 [](std::uint8_t cell) { return std::int8_t(cell ? 100 : 0); });
  return grid;
}

geometry_msgs::PointStamped toMapOffset(const core::GridSpec& spec, const std_msgs::Header& header)
{
  geometry_msgs::PointStamped offset;
  offset.header = header;
  offset.point.x = spec.origin_x;
  offset.point.y = spec.origin_y;
  offset.point.z = spec.origin_z;
  return offset;
}

octomap_msgs::Octomap toOctomapMsg(const core::OctomapPayload& payload, bool binary, const std_msgs::Header& header)
{
  octomap_msgs::Octomap msg;
  msg.header = header;
  msg.binary = binary;
  msg.id = core::OCTOMAP_TREE_ID;
  msg.resolution = payload.resolution;
  msg.data = binary ? payload.binary : payload.full;
  if (msg.data.empty())
    throw core::MapBuilderError(std::string("the ") + (binary ? "binary" : "full") + " OctoMap payload was not built");
  return msg;
}

ProbabilityGrid toProbabilityGrid(const core::ProbabilityArchive& archive, const std::string& source_file,
                                  const std_msgs::Header& header)
{
  ProbabilityGrid msg;
  msg.header = header;
  msg.spec = toMsg(archive.spec);
  msg.model_name = archive.model_name;
  msg.archived = ros::Time(archive.time.toUnixSeconds());
  msg.source_file = source_file;
  msg.probability.assign(archive.probability.begin(), archive.probability.end());
  return msg;
}

}  // namespace map_builder
