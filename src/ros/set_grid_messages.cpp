#include "map_builder/ros/set_grid_messages.h"

#include <atomic>
#include <chrono>

#include "map_builder/ros/msg_conversions.h"

namespace map_builder
{
namespace
{
/// Adds the time `work` takes to `total` (the consumers run on several threads at once).
template <class Work>
void timed(std::atomic<std::int64_t>& total_ns, Work&& work)
{
  const auto start = std::chrono::steady_clock::now();
  work();
  total_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - start).count();
}
}  // namespace

SetGridMessages buildSetGridMessages(const core::TriangleMesh& mesh, const core::GridSpec& spec,
                                     core::BuildOptions options, const std_msgs::Header& header, bool markers,
                                     std::uint64_t max_marker_cubes)
{
  SetGridMessages out;
  std::atomic<std::int64_t> serialize_ns(0);
  options.voxelize.headroom_bytes = grid3DHeadroom(header);
  options.octomap_headroom.binary = options.octomap_headroom.full = octomapHeadroom(header);
  options.octomap_consumer = [&](const core::OctomapPayload& payload)
  {
    timed(serialize_ns,
          [&]
          {
            out.octomap_binary = serializeOctomap(payload, true, header);
            out.octomap_full = serializeOctomap(payload, false, header);
            if (markers)
            {
              const core::OccupiedCubes cubes(payload, max_marker_cubes, core::gridZKeys(spec));
              out.markers = serializeOccupiedCellsMarkers(cubes, spec, header);
              out.marker_cubes = cubes.count();
              out.marker_leaves = cubes.leafCount();
              out.marker_min_level = cubes.minLevel();
            }
          });
  };
  auto maps = std::make_shared<core::BuiltMaps>(core::buildMaps(mesh, spec, options));
  timed(serialize_ns,
        [&]
        {
          // A grid built in tiles has no dense grid, so no grid_3d (its markers come from the OctoMap all the same).
          if (!maps->tiled)
            out.grid_3d = serializeGrid3D(maps->grid, header);
          out.map = toOccupancyGrid(spec, maps->map2d, header);
          out.map_offset = toMapOffset(spec, header);
        });
  out.maps = std::move(maps);
  out.messages_seconds = double(serialize_ns.load()) * 1e-9;
  return out;
}

}  // namespace map_builder
