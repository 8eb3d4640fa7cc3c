#pragma once
// map_builder_bench's two measured paths, as the programs run them after loading a model: the node's
// set_grid up to the network, and map_builder_cli's build and files.

#include <ros/serialization.h>
#include <std_msgs/Header.h>

#include <string>
#include <vector>

#include "map_builder/build/map_building.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/triangle_mesh.h"
#include "map_builder/map_builder_config.h"
#include "map_builder/ros/serialized_messages.h"
#include "map_builder/ros/set_grid_messages.h"
#include "map_builder/voxel/voxelizer.h"

namespace map_builder::bench
{
/// The node's defaults, as config/map_builder.yaml sets them, but for max_cells, raised as doc/contract.md
/// section 7 tells a user of outdoor worlds to (`max_cells: 3.0e+9`): the default 500M (doc/contract.md
/// section 7) would refuse the terrain.
extern const core::MapBuilderConfig NODE_CONFIG;

/// The header of every message, stamped now in the "map" frame.
std_msgs::Header benchHeader();

/// The node's build options (surface mode, the original 2D rule) with `threads`.
core::BuildOptions nodeOptions(int threads);

core::VoxelizeOptions voxelizeOptions(int threads);

/// The bytes publish() sends for each message of a set_grid, kept as the latched topics keep them.
struct PublishedBytes
{
  map_builder::SetGridMessages messages;
  std::vector<ros::SerializedMessage> sent;

  double sentBytes() const;
};

/**
 * What a set_grid does up to the network (MapBuilderServer::buildAndPublish()): validate, build
 * every map and message (buildSetGridMessages()), then what publish() does with each: roscpp
 * serialises the small structs, and takes the large messages' buffers as they are.
 * @throws what the node answers a refused request with.
 */
PublishedBytes runSetGrid(const core::TriangleMesh& mesh, const core::GridSpec& spec, int threads);

/// Files written by the command-line tool's path, in `dir`: the largest one's size and the total.
struct WrittenFiles
{
  double largest_bytes = 0.0;
  double total_bytes = 0.0;
};

/**
 * What map_builder_cli does after loading: buildMaps() without the full payload, then
 * writeAllMapFiles() consuming the maps (each freed once its files are written), into `dir`.
 */
WrittenFiles runCli(const core::TriangleMesh& mesh, const core::GridSpec& spec, int threads, const std::string& dir);

}  // namespace map_builder::bench
