#include "map_builder/build/map_building.h"

#include "map_builder/build/tiled_build.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/parallel_for.h"
#include "map_builder/util/timing.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <vector>

namespace map_builder::core
{
namespace
{
/// DenseGrid::occupiedCount() in 32-bit partial sums, which the compiler vectorises (std::count's
/// 64-bit count it does not: a cell per cycle, 5 ms on a 10M-cell grid).
template <typename Cells>
std::uint64_t countOccupied(const Cells& cells)
{
  constexpr std::size_t CHUNK = std::size_t(1) << 20;
  std::uint64_t total = 0;
  for (std::size_t begin = 0; begin < cells.size(); begin += CHUNK)
  {
    const std::uint8_t* __restrict data = cells.data() + begin;
    const std::size_t count = std::min(CHUNK, cells.size() - begin);
    std::uint32_t sum = 0;
    for (std::size_t c = 0; c < count; ++c)
      sum += data[c] != 0;
    total += sum;
  }
  return total;
}
}  // namespace

bool buildsInTiles(const GridSpec& spec, std::uint64_t max_dense_cells)
{
  return spec.cellCount() > max_dense_cells;
}

void checkBuild(const GridSpec& spec, const BuildOptions& options)
{
  spec.validate(options.max_cells);
  if (options.voxelize.fill_interior && buildsInTiles(spec, options.max_dense_cells))
    throw GridSpecError("invalid grid: grid_number_x * grid_number_y * (grid_number_z_hi + grid_number_z_lo) = " +
                        std::to_string(spec.cellCount()) +
                        ": more cells than max_dense_cells = " + std::to_string(options.max_dense_cells) +
                        ", so the grid is built tile by tile, and fill_interior needs the whole grid at once (whether "
                        "a cell is enclosed depends on every other cell); use at most max_dense_cells cells, raise "
                        "max_dense_cells or turn fill_interior off");
}

BuiltMaps buildMaps(const TriangleMesh& mesh, const GridSpec& spec, const BuildOptions& options)
{
  checkBuild(spec, options);
  if (buildsInTiles(spec, options.max_dense_cells))
    return buildMapsInTiles(mesh, spec, options);
  BuiltMaps maps;
  maps.spec = spec;

  auto start = std::chrono::steady_clock::now();
  maps.grid = FastVoxelizer().voxelize(mesh, spec, options.voxelize);
  maps.voxelize_seconds = secondsSince(start);

  // The OctoMap, the 2D map and the caller's consumers only read the grid. The OctoMap is the long
  // stage and gets every thread (one fewer beside grid consumers). The 2D map then runs beside the
  // OctoMap consumer (the markers: a walk of the finished payload on one thread), where it hides in
  // that walk's time instead of taking a core and memory bandwidth from the OctoMap.
  const int threads = resolveThreads(options.voxelize.threads);
  const std::size_t consumers = options.grid_consumers.size();
  const int octomap_threads = consumers ? std::max(1, threads - 1) : threads;
  // The default 2D rule is one pass over the grid, quick on one thread; the exact prism rule
  // (clearance or max height) rasterises the mesh again and gets every thread.
  const bool exact_2d = options.projection.ground_clearance_m != 0.0 || options.projection.max_height_m != 0.0;
  const int project_threads = exact_2d ? threads : 1;
  // Tasks: the OctoMap, then the consumers.
  parallelFor(int(consumers) + 1, threads,
              [&](int task)
              {
                if (task > 0)
                {
                  options.grid_consumers[task - 1](maps.grid);
                  return;
                }
                const auto begin = std::chrono::steady_clock::now();
                maps.octomap =
                    serializeOctomap(maps.grid, true, options.octomap_full, octomap_threads, options.octomap_headroom);
                maps.octomap_seconds = secondsSince(begin);
                maps.occupied_3d = maps.octomap.occupied_cells;
              });
  // Tasks: the 2D map, then the OctoMap consumer.
  parallelFor(options.octomap_consumer ? 2 : 1, threads,
              [&](int task)
              {
                if (task > 0)
                {
                  options.octomap_consumer(maps.octomap);
                  return;
                }
                const auto begin = std::chrono::steady_clock::now();
                maps.map2d =
                    project2d(mesh, maps.grid, options.projection, options.voxelize.fill_interior, project_threads);
                maps.occupied_2d = countOccupied(maps.map2d);
                maps.project_seconds = secondsSince(begin);
              });
  return maps;
}

void releaseFreedMemory()
{
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

bool keepFreedMemoryForReuse()
{
#if defined(__GLIBC__)
  // Setting either value also stops glibc's own threshold adaptation, so both are set.
  return mallopt(M_MMAP_THRESHOLD, int(REUSED_BUFFER_MAX_BYTES)) == 1 && mallopt(M_TRIM_THRESHOLD, 256 << 20) == 1;
#else
  return false;
#endif
}

}  // namespace map_builder::core
