#pragma once

#include "map_builder/core/grid_spec.h"
#include "map_builder/core/map_building.h"
#include "map_builder/core/triangle_mesh.h"

#include "map_builder/ros/serialized_messages.h"

#include <geometry_msgs/PointStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <std_msgs/Header.h>

#include <memory>

namespace map_builder
{
/// Every map one set_grid builds and every message it publishes; the large ones already serialised.
struct SetGridMessages
{
  std::shared_ptr<const core::BuiltMaps> maps;
  nav_msgs::OccupancyGrid map;  ///< `map`, its `info` is `map_metadata`; also the static_map answer
  geometry_msgs::PointStamped map_offset;
  Serialized<octomap_msgs::Octomap> octomap_binary, octomap_full;
  Serialized<Grid3D> grid_3d;
  Serialized<visualization_msgs::MarkerArray> markers;  ///< empty (no buffer) unless asked for
  double messages_seconds = 0.0;  ///< summed time spent making the messages (on whichever thread)
};

/**
 * The work of a set_grid before it publishes, shared by the node and the benchmark: buildMaps()
 * (with `options`), with the grid_3d and marker messages serialised from the grid and the OctoMap
 * messages from its payloads on the build's threads, then the small messages (as structs: publish()
 * serialises them). Adds its own
 * consumers to those already in `options`.
 * @throws what buildMaps() throws, core::MapBuilderError if a message cannot be made.
 */
SetGridMessages buildSetGridMessages(const core::TriangleMesh& mesh, const core::GridSpec& spec,
                                     core::BuildOptions options, const std_msgs::Header& header, bool markers);

}  // namespace map_builder
