#include "map_builder/core/map_building.h"

#include "map_builder/core/octomap_conversion.h"

#include <chrono>

namespace map_builder::core
{
namespace
{
double secondsSince(std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}
}  // namespace

BuiltMaps buildMaps(const TriangleMesh& mesh, const GridSpec& spec, const BuildOptions& options)
{
  spec.validate(options.max_cells);
  BuiltMaps maps;

  auto start = std::chrono::steady_clock::now();
  maps.grid = FastVoxelizer().voxelize(mesh, spec, options.voxelize);
  maps.occupied_3d = maps.grid.occupiedCount();
  maps.voxelize_seconds = secondsSince(start);

  start = std::chrono::steady_clock::now();
  maps.map2d = project2d(mesh, maps.grid, options.projection, options.voxelize.fill_interior, options.voxelize.threads);
  maps.occupied_2d = 0;
  for (std::uint8_t cell : maps.map2d)
    maps.occupied_2d += cell != 0;
  maps.project_seconds = secondsSince(start);

  start = std::chrono::steady_clock::now();
  maps.octree = toOcTree(maps.grid);
  maps.octomap_seconds = secondsSince(start);
  return maps;
}

}  // namespace map_builder::core