#pragma once

#include <geometry_msgs/PointStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <std_msgs/Header.h>

#include <cstdint>
#include <memory>

#include "map_builder/build/map_building.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/triangle_mesh.h"
#include "map_builder/ros/serialized_messages.h"

namespace map_builder
{
/// Every map one set_grid builds and every message it publishes; the large ones already serialised.
struct SetGridMessages
{
  std::shared_ptr<const core::BuiltMaps> maps;
  nav_msgs::OccupancyGrid map;  ///< `map`, its `info` is `map_metadata`; also the static_map answer
  geometry_msgs::PointStamped map_offset;
  Serialized<octomap_msgs::Octomap> octomap_binary, octomap_full;
  Serialized<Grid3D> grid_3d;                           ///< empty (no buffer) for a grid built in tiles
  Serialized<visualization_msgs::MarkerArray> markers;  ///< empty (no buffer) unless asked for
  std::uint64_t marker_cubes = 0;                       ///< cubes in `markers`
  std::uint64_t marker_leaves = 0;                      ///< occupied OctoMap leaves (cubes before merging)
  unsigned marker_min_level = 0;                        ///< OccupiedCubes::minLevel(): > 0 when merged to fit
  double messages_seconds = 0.0;                        ///< summed time spent making the messages (on whichever thread)
};

/**
 * The work of a set_grid before it publishes, shared by the node and the benchmark: buildMaps()
 * (with `options`), the grid and the OctoMap payloads built with headroom for their messages, which
 * are written around them (grid_3d, octomap_binary, octomap_full: no copy), the markers from the
 * binary payload (OccupiedCubes, at most `max_marker_cubes` cubes) on the OctoMap's thread, then the
 * small messages (as structs: publish() serialises them). A grid built in tiles gets every message
 * but grid_3d.
 * @throws what buildMaps() throws, core::MapBuilderError if a message cannot be made.
 */
SetGridMessages buildSetGridMessages(const core::TriangleMesh& mesh, const core::GridSpec& spec,
                                     core::BuildOptions options, const std_msgs::Header& header, bool markers,
                                     std::uint64_t max_marker_cubes);

}  // namespace map_builder
