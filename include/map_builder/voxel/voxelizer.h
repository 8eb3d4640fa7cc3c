#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>

#include "map_builder/geometry/dense_grid.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/triangle_mesh.h"

namespace map_builder::core
{
/// Options shared by every voxeliser (doc/contract.md sections 2 and 7).
struct VoxelizeOptions
{
  /// Also occupy empty cells that cannot reach the grid boundary (doc/contract.md section 2, interior fill).
  bool fill_interior = false;
  /// Worker threads; 0 means one per hardware core. The result never depends on it.
  int threads = 0;
  /// Called now and then from the calling thread with the fraction done in [0, 1]; may be empty.
  std::function<void(double)> progress;
  /// Free bytes the grid keeps in front of its cells (DenseGrid), for a message header written there.
  std::size_t headroom_bytes = 0;
};

/**
 * Turns a triangle mesh into the dense grid of doc/contract.md section 2 (surface mode): a cell is 1 iff
 * its closed box meets at least one triangle (touching counts), then optionally interior fill.
 *
 * Triangle-driven exact voxeliser: each triangle is tested only against the cells its bounds
 * reach, with a separating-axis box/triangle test whose every sign is decided exactly (adaptive
 * floating-point filters with an exact fallback), so faces lying on cell planes count as touching
 * without any tolerance. Zero-area triangles (segments, points) occupy the cells they touch;
 * triangles with a non-finite coordinate are ignored. Work is split into disjoint y slabs handed
 * out to the threads, so the result is identical for any thread count.
 */
class FastVoxelizer
{
public:
  /// Short name for logs and the benchmark.
  std::string name() const { return "fast"; }
  /// @throws GridSpecError when `spec` is invalid (validated with no cell limit).
  DenseGrid voxelize(const TriangleMesh& mesh, const GridSpec& spec,
                     const VoxelizeOptions& options = VoxelizeOptions()) const;
};

/// Exact closed-box / triangle overlap (touching counts): the fast voxeliser's cell test.
bool triangleIntersectsBox(const Triangle& triangle, const Eigen::Vector3d& box_min, const Eigen::Vector3d& box_max);

/**
 * Interior fill of doc/contract.md section 2, in place: every 0 cell not 6-connected through 0 cells to the
 * grid's outer boundary becomes 1.
 */
void fillInterior(DenseGrid& grid);

}  // namespace map_builder::core