#pragma once
// map_builder_bench's checks against the FCL reference: the fast grid cell by cell (the whole grid or
// a sample), the mismatches classified by FCL's tolerance, and the published OctoMap at the sampled
// cells' centres.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "map_builder/geometry/dense_grid.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/triangle_mesh.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "measurement.h"

namespace map_builder::bench
{
/// Counts cell `index` in `result` when the two decisions differ (and lists the first MAX_LISTED_MISMATCHES).
void countMismatch(bool fast, bool reference, std::uint64_t index, CaseResult& result);

/// Both grids cell by cell into `result`.
void compareFull(const core::DenseGrid& fast, const core::DenseGrid& reference, CaseResult& result);

/// doc/contract.md section 2 allows differences only where FCL's tolerance decides: a cell the fast voxeliser
/// marks must stop meeting the mesh when shrunk by 1e-6 m, a cell only the reference marks must
/// meet it when grown by 1e-6 m. Adds notes listing the first mismatched cells.
void classifyMismatches(const core::TriangleMesh& mesh, const core::GridSpec& spec, CaseResult& result);

/// `count` distinct uniformly random cells of `spec` (a fixed seed), in index order.
std::vector<std::uint64_t> sampleCells(const core::GridSpec& spec, std::size_t count);

/// The reference's decision for each sampled cell, probed by one CellProbe per thread (timed); the
/// time per cell is extrapolated to the whole grid.
std::vector<std::uint8_t> probeReference(const MeasureSettings& settings, const core::TriangleMesh& mesh,
                                         const core::GridSpec& spec, const std::vector<std::uint64_t>& sample,
                                         CaseResult& result);

/**
 * The OctoMap's value at each sampled cell's centre, read from the binary payload: 1 occupied,
 * 0 free, -1 unknown. One walk of the tree with the cells sorted in its order, so it costs the
 * tree's size and no tree is built (the terrain's has tens of millions of nodes).
 */
std::vector<std::int8_t> octomapAtCells(const core::OctomapPayload& payload, const core::GridSpec& spec,
                                        const std::vector<std::uint64_t>& sample);

/// Cells occupied in one grid and not the other (the larger size when the sizes differ).
std::size_t countDifferences(const core::DenseGrid& a, const core::DenseGrid& b);

}  // namespace map_builder::bench
