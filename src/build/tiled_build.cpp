#include "map_builder/build/tiled_build.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "map_builder/build/projection_2d.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/parallel_for.h"
#include "map_builder/util/timing.h"
#include "octomap/internal/octomap_blocks.h"
#include "voxel/internal/voxelizer_internal.h"

namespace map_builder::core
{
namespace
{
constexpr unsigned MIN_TILE_LEVEL = 2;  // the OctoMap of a cube needs its level-1 blocks and their parents
constexpr unsigned MAX_TILE_LEVEL = detail::TREE_DEPTH - 1;

/// The cells of the largest cube of `level` along one axis.
int largestExtent(const detail::KeyAxis& axis, unsigned level)
{
  int largest = 0;
  for (int cube = axis.firstKey() >> level; cube <= axis.lastKey() >> level; ++cube)
    largest = std::max(largest, axis.firstCellFrom((cube + 1) << level) - axis.firstCellFrom(cube << level));
  return largest;
}

TilePlan planFor(const detail::KeyLattice& lattice, std::uint64_t max_tile_cells)
{
  TilePlan plan;
  plan.level = MIN_TILE_LEVEL;
  for (unsigned level = MAX_TILE_LEVEL; level > MIN_TILE_LEVEL; --level)
  {
    std::uint64_t cells = 1;
    for (const detail::KeyAxis& axis : lattice.axis)
      cells *= std::uint64_t(largestExtent(axis, level));
    if (cells <= max_tile_cells)
    {
      plan.level = level;
      break;
    }
  }
  for (int a = 0; a < 3; ++a)
  {
    const detail::KeyAxis& axis = lattice.axis[a];
    plan.first_cube[std::size_t(a)] = axis.firstKey() >> plan.level;
    std::vector<int>& begin = plan.cell_begin[std::size_t(a)];
    for (int cube = plan.first_cube[std::size_t(a)]; cube <= axis.lastKey() >> plan.level; ++cube)
      begin.push_back(axis.firstCellFrom(cube << plan.level));
    begin.push_back(axis.cellCount());
  }
  return plan;
}

/// The bounds of cells [begin, end) of one axis of the grid's bounds: the same doubles, so each
/// tile's cells are decided exactly as the dense grid's.
std::vector<double> boundsSlice(const std::vector<double>& bounds, int begin, int end)
{
  return std::vector<double>(bounds.begin() + begin, bounds.begin() + end + 1);
}

/**
 * Per column of tiles (x fastest), the triangles that may meet it: those whose box, widened by a
 * cell, reaches the column's cells and the grid's layers (the rasteriser decides exactly).
 * Triangles with a non-finite coordinate are left out, as the voxeliser ignores them.
 */
struct ColumnBins
{
  std::vector<std::size_t> begin;  // per column, into members; one more at the end
  std::vector<std::uint32_t> members;
};

ColumnBins binTriangles(const TriangleMesh& mesh, const GridSpec& spec, const TilePlan& plan)
{
  const int columns_x = plan.tiles(0), columns = plan.tiles(0) * plan.tiles(1);
  // The tile of each cell along x and y.
  std::vector<int> tile_of_cell[2];
  for (int a = 0; a < 2; ++a)
  {
    const std::vector<int>& begin = plan.cell_begin[std::size_t(a)];
    for (int t = 0; t + 1 < int(begin.size()); ++t)
      tile_of_cell[a].insert(tile_of_cell[a].end(), std::size_t(begin[std::size_t(t) + 1] - begin[std::size_t(t)]), t);
  }
  const Eigen::Vector3d lower = gridMin(spec);
  const int counts[3] = { spec.nx(), spec.ny(), spec.nz() };
  // The column range of a triangle, or false when it cannot meet the grid.
  auto range = [&](const Triangle& triangle, int(&lo)[2], int(&hi)[2])
  {
    for (int a = 0; a < 3; ++a)
    {
      const double x0 = triangle[0][a], x1 = triangle[1][a], x2 = triangle[2][a];
      if (!std::isfinite(x0) || !std::isfinite(x1) || !std::isfinite(x2))
        return false;
      const int first = floorCell(std::min({ x0, x1, x2 }), lower[a], spec.grid_size) - 1;
      const int last = floorCell(std::max({ x0, x1, x2 }), lower[a], spec.grid_size) + 1;
      if (last < 0 || first >= counts[a])
        return false;
      if (a < 2)
      {
        lo[a] = tile_of_cell[a][std::size_t(std::max(first, 0))];
        hi[a] = tile_of_cell[a][std::size_t(std::min(last, counts[a] - 1))];
      }
    }
    return true;
  };
  ColumnBins bins;
  bins.begin.assign(std::size_t(columns) + 1, 0);
  int lo[2], hi[2];
  for (const Triangle& triangle : mesh.triangles)
    if (range(triangle, lo, hi))
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x)
          ++bins.begin[std::size_t(x + columns_x * y) + 1];
  for (int c = 0; c < columns; ++c)
    bins.begin[std::size_t(c) + 1] += bins.begin[std::size_t(c)];
  bins.members.resize(bins.begin.back());
  std::vector<std::size_t> fill(bins.begin.begin(), bins.begin.end() - 1);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    if (range(mesh.triangles[t], lo, hi))
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x)
          bins.members[fill[std::size_t(x + columns_x * y)]++] = std::uint32_t(t);
  return bins;
}

/// Per stage, the time one worker spent.
struct StageTimes
{
  double voxelize = 0.0, project = 0.0, octomap = 0.0;
};
}  // namespace

std::uint64_t TilePlan::tileCount() const
{
  return std::uint64_t(tiles(0)) * std::uint64_t(tiles(1)) * std::uint64_t(tiles(2));
}

std::uint64_t TilePlan::largestTileCells() const
{
  std::uint64_t cells = 1;
  for (const std::vector<int>& begin : cell_begin)
  {
    int largest = 0;
    for (std::size_t t = 0; t + 1 < begin.size(); ++t)
      largest = std::max(largest, begin[t + 1] - begin[t]);
    cells *= std::uint64_t(largest);
  }
  return cells;
}

TilePlan planTiles(const GridSpec& spec, std::uint64_t max_tile_cells)
{
  return planFor(detail::KeyLattice(spec, "planTiles"), max_tile_cells);
}

std::uint64_t tileCellBudget(std::uint64_t max_dense_cells, int threads)
{
  return std::min(MAX_TILE_CELLS, max_dense_cells / std::uint64_t(std::max(threads, 1)));
}

BuiltMaps buildMapsInTiles(const TriangleMesh& mesh, const GridSpec& spec, const BuildOptions& options)
{
  checkBuild(spec, options);
  const int threads = resolveThreads(options.voxelize.threads);
  const detail::KeyLattice lattice(spec, "buildMapsInTiles");
  const TilePlan plan = planFor(lattice, tileCellBudget(options.max_dense_cells, threads));
  const ColumnBins bins = binTriangles(mesh, spec, plan);
  const detail::CellBounds bounds = detail::gridCellBounds(spec);
  double z_low = 0.0, z_high = 0.0;
  const bool exact_2d = exactProjectionRange(spec, options.projection, z_low, z_high);

  BuiltMaps maps;
  maps.spec = spec;
  maps.tiled = true;
  maps.map2d.assign(std::size_t(spec.layerCellCount()), 0);
  const int tiles_x = plan.tiles(0), tiles_y = plan.tiles(1), tiles_z = plan.tiles(2);
  const int columns = tiles_x * tiles_y;
  std::vector<detail::CubeSubtree> subtrees(std::size_t(plan.tileCount()));
  std::vector<std::uint64_t> occupied(std::size_t(columns), 0);

  // Each worker builds whole columns of tiles, one tile at a time, with its own buffers: a column's
  // tiles share its triangles and its part of the 2D map, which no other column writes.
  const int workers = std::min(threads, columns);
  std::vector<StageTimes> times(static_cast<std::size_t>(workers));
  std::atomic<int> next_column(0), done_columns(0);
  const std::thread::id caller = std::this_thread::get_id();
  parallelFor(workers, workers,
              [&](int worker)
              {
                StageTimes& time = times[std::size_t(worker)];
                TriangleMesh column_mesh;
                std::vector<std::uint8_t> cells, prism_cells;
                for (int column; (column = next_column++) < columns;)
                {
                  const int tx = column % tiles_x, ty = column / tiles_x;
                  const int i0 = plan.cell_begin[0][std::size_t(tx)], i1 = plan.cell_begin[0][std::size_t(tx) + 1];
                  const int j0 = plan.cell_begin[1][std::size_t(ty)], j1 = plan.cell_begin[1][std::size_t(ty) + 1];
                  const std::size_t width = std::size_t(i1 - i0), depth = std::size_t(j1 - j0);
                  column_mesh.triangles.clear();
                  for (std::size_t m = bins.begin[std::size_t(column)]; m < bins.begin[std::size_t(column) + 1]; ++m)
                    column_mesh.triangles.push_back(mesh.triangles[bins.members[m]]);

                  detail::CellBounds tile_bounds;
                  tile_bounds.axis[0] = boundsSlice(bounds.axis[0], i0, i1);
                  tile_bounds.axis[1] = boundsSlice(bounds.axis[1], j0, j1);
                  if (exact_2d && z_low <= z_high)
                  {
                    // The exact 2D rule: the column's prisms against its triangles, as project2d() tests the grid's.
                    auto begin = std::chrono::steady_clock::now();
                    detail::CellBounds prism = tile_bounds;
                    prism.axis[2] = { z_low, z_high };
                    prism_cells.assign(width * depth, 0);
                    detail::rasterizeTriangles(column_mesh, prism, prism_cells.data(), 1);
                    for (std::size_t j = 0; j < depth; ++j)
                      std::copy_n(prism_cells.data() + j * width, width,
                                  maps.map2d.data() + std::size_t(i0) + std::size_t(spec.nx()) * (std::size_t(j0) + j));
                    time.project += secondsSince(begin);
                  }
                  for (int tz = 0; tz < tiles_z; ++tz)
                  {
                    const int k0 = plan.cell_begin[2][std::size_t(tz)], k1 = plan.cell_begin[2][std::size_t(tz) + 1];
                    auto begin = std::chrono::steady_clock::now();
                    tile_bounds.axis[2] = boundsSlice(bounds.axis[2], k0, k1);
                    const std::size_t layer = width * depth;
                    cells.assign(layer * std::size_t(k1 - k0), 0);
                    detail::rasterizeTriangles(column_mesh, tile_bounds, cells.data(), 1);
                    time.voxelize += secondsSince(begin);

                    if (!exact_2d)
                    {
                      // The original rule: any occupied cell at or above origin_z.
                      begin = std::chrono::steady_clock::now();
                      for (int k = std::max(k0, int(spec.grid_number_z_lo)); k < k1; ++k)
                        for (std::size_t j = 0; j < depth; ++j)
                        {
                          const std::uint8_t* src = cells.data() + layer * std::size_t(k - k0) + width * j;
                          std::uint8_t* dst =
                              maps.map2d.data() + std::size_t(i0) + std::size_t(spec.nx()) * (std::size_t(j0) + j);
                          for (std::size_t i = 0; i < width; ++i)
                            dst[i] |= std::uint8_t(src[i] != 0);
                        }
                      time.project += secondsSince(begin);
                    }

                    begin = std::chrono::steady_clock::now();
                    detail::CellBlock block;
                    block.cells = cells.data();
                    block.begin = { i0, j0, k0 };
                    block.end = { i1, j1, k1 };
                    const std::size_t t =
                        std::size_t(tx) +
                        std::size_t(tiles_x) * (std::size_t(ty) + std::size_t(tiles_y) * std::size_t(tz));
                    detail::CubeSubtree& out = subtrees[t];
                    out.cube = { plan.first_cube[0] + tx, plan.first_cube[1] + ty, plan.first_cube[2] + tz };
                    out.counts = detail::serializeCube(
                        lattice, block, plan.level, out.cube,
                        [&out, full = options.octomap_full](const detail::SubtreeCounts& counts)
                        {
                          out.binary = detail::ReleasedBytes(2 * counts.inner);
                          if (full)
                            out.full = detail::ReleasedBytes(detail::FULL_NODE_BYTES * counts.nodes);
                          return std::make_pair(out.binary.data(), full ? out.full.data() : nullptr);
                        },
                        1);
                    // The tile holds exactly the cells of its cube's keys, all of which the OctoMap counted as it read
                    // them.
                    occupied[std::size_t(column)] += out.counts.occupied_cells;
                    time.octomap += secondsSince(begin);
                  }
                  ++done_columns;
                  if (options.voxelize.progress && std::this_thread::get_id() == caller)
                    options.voxelize.progress(double(done_columns) / double(columns));
                }
              });

  auto begin = std::chrono::steady_clock::now();
  maps.octomap =
      detail::assembleOctomap(lattice, plan.level, subtrees, true, options.octomap_full, options.octomap_headroom);
  const double assembly_seconds = secondsSince(begin);
  for (const std::uint64_t count : occupied)
    maps.occupied_3d += count;
  maps.octomap.occupied_cells = maps.occupied_3d;
  maps.occupied_2d = std::uint64_t(std::count(maps.map2d.begin(), maps.map2d.end(), 1));
  for (const StageTimes& time : times)
  {
    maps.voxelize_seconds += time.voxelize / double(workers);
    maps.project_seconds += time.project / double(workers);
    maps.octomap_seconds += time.octomap / double(workers);
  }
  maps.octomap_seconds += assembly_seconds;
  if (options.octomap_consumer)
    options.octomap_consumer(maps.octomap);
  if (options.voxelize.progress)
    options.voxelize.progress(1.0);
  return maps;
}

}  // namespace map_builder::core
