#pragma once
// map_builder_bench's cases exported for scripts/bench_peers (--export-mesh DIR), which runs Open3D
// on the same triangles and grids.

#include <string>
#include <vector>

#include "map_builder/geometry/dense_grid.h"
#include "measurement.h"

namespace map_builder::bench
{
/**
 * Writes case `r` into `dir` for scripts/bench_peers: its triangles (<case>.ply, binary PLY), its
 * fast occupancy (<case>.occ, a byte per cell, when `grid` is given) and <case>.json.
 * @returns the manifest entry (cases.json): the name of <case>.json. @throws core::MapBuilderError.
 */
std::string exportCase(const std::string& dir, const CaseResult& r, const core::DenseGrid* grid);

/// cases.json: the thread count and the manifest entries of exportCase().
std::string exportManifest(const std::vector<std::string>& manifest, int threads);

}  // namespace map_builder::bench
