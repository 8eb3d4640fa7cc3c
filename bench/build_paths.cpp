#include "build_paths.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>

#include "map_builder/io/map_files.h"

namespace map_builder::bench
{
namespace fs = std::filesystem;
namespace mb = map_builder::core;
namespace mr = map_builder;

const mb::MapBuilderConfig NODE_CONFIG = []()
{
  mb::MapBuilderConfig config;
  config.max_cells = 3000000000ULL;
  return config;
}();

// The node's own code (src/ros/set_grid_messages.cpp): every message serialised as publish() gets it.
std_msgs::Header benchHeader()
{
  std_msgs::Header header;
  header.frame_id = "map";
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  header.stamp.fromNSec(std::uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(now).count()));
  return header;
}

mb::BuildOptions nodeOptions(int threads)
{
  mb::BuildOptions options;
  options.max_cells = NODE_CONFIG.max_cells;
  options.voxelize.threads = threads;
  return options;
}

mb::VoxelizeOptions voxelizeOptions(int threads)
{
  mb::VoxelizeOptions options;
  options.threads = threads;
  return options;
}

double PublishedBytes::sentBytes() const
{
  double total = 0.0;
  for (const ros::SerializedMessage& message : sent)
  {
    total += double(message.num_bytes);
  }
  return total;
}

PublishedBytes runSetGrid(const mb::TriangleMesh& mesh, const mb::GridSpec& spec, int threads)
{
  spec.validate(NODE_CONFIG.max_cells);
  (void)mb::isLatticeAligned(spec);  // the node warns on it
  PublishedBytes out{
    mr::buildSetGridMessages(mesh, spec, nodeOptions(threads), benchHeader(), true, NODE_CONFIG.max_marker_cubes), {}
  };
  const mr::SetGridMessages& m = out.messages;
  namespace ser = ros::serialization;
  out.sent = {
    ser::serializeMessage(m.map),          ser::serializeMessage(m.map.info), ser::serializeMessage(m.octomap_binary),
    ser::serializeMessage(m.octomap_full), ser::serializeMessage(m.grid_3d),  ser::serializeMessage(m.map_offset),
    ser::serializeMessage(m.markers)
  };
  return out;
}

WrittenFiles runCli(const mb::TriangleMesh& mesh, const mb::GridSpec& spec, int threads, const std::string& dir)
{
  mb::BuildOptions options = nodeOptions(threads);
  options.octomap_full = false;
  WrittenFiles files;
  for (const std::string& path : mb::writeAllMapFiles(dir, "bench", mb::buildMaps(mesh, spec, options)))
  {
    const double size = double(fs::file_size(path));
    files.largest_bytes = std::max(files.largest_bytes, size);
    files.total_bytes += size;
  }
  return files;
}

}  // namespace map_builder::bench
