#pragma once
// map_builder_bench's report: the tables printed, the targets checked, the JSON written, and the
// cases exported for scripts/bench_peers.

#include "measurement.h"

#include "map_builder/geometry/dense_grid.h"

#include <ostream>
#include <string>
#include <vector>

namespace map_builder::bench
{
// Targets (doc/benchmark.md).
constexpr double TARGET_REFERENCE_SPEEDUP = 1000.0;
constexpr std::uint64_t REFERENCE_TARGET_MIN_CELLS = 1000000;
constexpr double TARGET_SETGRID_OVER_VOXELIZE = 3.0;
constexpr std::uint64_t SETGRID_TARGET_MIN_CELLS = 10000000;
constexpr double TARGET_OCTOMAP_SPEEDUP = 20.0;
constexpr double TARGET_PER_CELL_GROWTH = 1.0;
/// The house at 0.02 m: its OctoMap stage and its whole set_grid against the fast voxelisation.
constexpr double TARGET_FINE_OCTOMAP_OVER_VOXELIZE = 2.0;
constexpr double TARGET_FINE_SETGRID_OVER_VOXELIZE = 4.0;
/// The terrain's peak RSS through the node and the CLI.
constexpr double TARGET_TERRAIN_PEAK_BYTES = 2e9;
constexpr double LINEARITY_COARSE_M = 0.05;
constexpr double LINEARITY_FINE_M = 0.02;

struct TargetLine
{
  std::string name;
  std::string status;  // PASS, FAIL, n/a
  std::string detail;
};
/// The voxelisation, stage, set_grid path and memory tables of the measured cases.
void printTables(std::ostream& out, const std::vector<CaseResult>& results, int threads, bool fast_only);

/// Every target, PASS, FAIL or n/a (no case it applies to), with the figures that decide it.
std::vector<TargetLine> evaluateTargets(const std::vector<CaseResult>& results);

/// Every figure of the run as one JSON document.
std::string jsonReport(const std::vector<CaseResult>& results, const std::vector<TargetLine>& targets, int threads,
                       int runs, bool fast_only);

/**
 * Writes case `r` into `dir` for scripts/bench_peers: its triangles (<case>.ply, binary PLY), its
 * fast occupancy (<case>.occ, a byte per cell, when `grid` is given) and <case>.json.
 * @returns the manifest entry (cases.json) naming <case>.json. @throws core::MapBuilderError.
 */
std::string exportCase(const std::string& dir, const CaseResult& r, const core::DenseGrid* grid);

/// cases.json: the thread count and the manifest entries of exportCase().
std::string exportManifest(const std::vector<std::string>& manifest, int threads);

}  // namespace map_builder::bench
