#pragma once
// map_builder_bench's targets (doc/benchmark.md): each rule, the figures that decide it, PASS or FAIL.

#include <cstdint>
#include <string>
#include <vector>

#include "load_timing.h"
#include "measurement.h"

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
/// The house at 0.05 m: its set_grid path against its memory floor (memory_floor.h).
constexpr double TARGET_SETGRID_OVER_FLOOR = 3.0;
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

/// Every target, PASS, FAIL or n/a (no case it applies to), with the figures that decide it.
std::vector<TargetLine> evaluateTargets(const std::vector<CaseResult>& results);

/// The measured case of `source` (HOUSE_SOURCE, TERRAIN_SOURCE, a file) at cell size `cell` whose
/// set_grid path was timed, as the targets compare against it; null when there is none.
const CaseResult* findSource(const std::vector<CaseResult>& results, const char* source, double cell);

/// One line per world of `--load-world`: loaded again through the load cache within CACHED_LOAD_TARGET_S,
/// with the uncached load's model.
std::vector<TargetLine> worldLoadTargets(const std::vector<WorldLoad>& loads);

}  // namespace map_builder::bench
