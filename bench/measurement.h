#pragma once
// map_builder_bench's measurement: times every stage of a set_grid on one case, checks the fast
// voxeliser against the FCL reference (reference_check.h), and measures the set_grid path's peak
// memory in a child process (memory_peaks.h).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cases.h"
#include "memory_floor.h"
#include "memory_peaks.h"
#include "timing.h"

namespace map_builder::bench
{
/// Grids up to this size are voxelised whole by the reference; larger ones are sampled.
constexpr std::uint64_t FULL_REFERENCE_MAX_CELLS = 200000;
constexpr std::size_t REFERENCE_SAMPLE_CELLS = 200000;
constexpr std::size_t QUICK_REFERENCE_SAMPLE_CELLS = 20000;
/// FCL's contact tolerance; doc/contract.md section 2 allows differences only this close to touching [m].
constexpr double FCL_TOLERANCE_M = 1e-6;
constexpr std::size_t MAX_LISTED_MISMATCHES = 1000;
constexpr std::size_t MAX_NOTED_MISMATCHES = 5;

struct CaseResult
{
  Case c;
  std::uint64_t cells = 0;
  std::uint64_t occupied_3d = 0;
  std::uint64_t occupied_2d = 0;
  std::string skipped;  // non-empty: why the case was not measured
  std::vector<std::string> notes;
  /// Too large for a dense grid in the bench (DENSE_MAX_CELLS): only the set_grid path, the CLI
  /// path and the OctoMap against the reference are measured.
  bool large = false;

  // Reference.
  bool reference_sampled = false;
  Timing reference;                // full voxelise, or the sample's probes
  double reference_build_s = 0.0;  // sampled: one CellProbe construction (BVH build)
  double reference_s = 0.0;        // full median, or build + per-cell time x cells
  std::uint64_t compared = 0;
  std::uint64_t fast_only = 0;                // fast 1, reference 0
  std::uint64_t reference_only = 0;           // fast 0, reference 1
  std::vector<std::uint64_t> mismatch_cells;  // the first MAX_LISTED_MISMATCHES cell indices
  std::uint64_t near_touching = 0;            // mismatches decided differently by moving the box faces <= 1e-6 m
  /// The set_grid path's OctoMap at the sampled cells' centres against the reference.
  std::uint64_t octomap_compared = 0;
  std::uint64_t octomap_mismatches = 0;  // occupancy differs, or the centre is unknown

  // Fast voxeliser.
  Timing fast;
  Timing fast_1thread;
  std::uint64_t thread_differences = 0;  // cells differing between the N-thread and 1-thread grids

  Timing project;
  Timing octomap;              // serializeOctomap(), both payloads, as buildMaps() calls it
  Timing octomap_update_node;  // not run above UPDATE_NODE_MAX_CELLS
  bool octomap_equal = false;  // payloads byte for byte the updateNode tree's, node counts equal
  std::size_t octree_nodes = 0;

  Timing msg_occupancy, msg_markers;  // msg_markers: OccupiedCubes and the marker array
  std::size_t bytes_occupancy = 0, bytes_octomap_binary = 0, bytes_octomap_full = 0, bytes_grid_3d = 0,
              bytes_markers = 0;
  std::uint64_t marker_cubes = 0, marker_leaves = 0;
  unsigned marker_min_level = 0;

  Timing setgrid;
  /// The buffers the set_grid path writes and keeps or publishes, each copied into fresh pages after
  /// each set_grid run (memory_floor.h).
  MemoryFloor floor;
  // Medians of each set_grid stage over the set_grid runs.
  double stage_voxelize = 0.0, stage_project = 0.0, stage_octomap = 0.0, stage_messages = 0.0;

  MemoryResult memory;

  std::uint64_t mismatches() const { return fast_only + reference_only; }
  double speedup() const { return fast.measured() && fast.median() > 0.0 ? reference_s / fast.median() : 0.0; }
  double setgridOverVoxelize() const { return fast.median() > 0.0 ? setgrid.median() / fast.median() : 0.0; }
  /// The set_grid path against its memory floor; 0 when not measured.
  double setgridOverFloor() const { return floor.measured() ? setgrid.median() / floor.seconds() : 0.0; }
  double octomapSpeedup() const
  {
    return octomap.median() > 0.0 && octomap_update_node.measured() ? octomap_update_node.median() / octomap.median()
                                                                    : 0.0;
  }
  /// The fast voxelisation, or for a large case the set_grid path's own voxelise stage.
  double voxelizeSeconds() const { return fast.measured() ? fast.median() : stage_voxelize; }
  /// Each stage's time on its own: voxelise, 2D, OctoMap, markers (as measured one by one; a large
  /// case has only the set_grid path's stages, which overlap), then the whole set_grid.
  std::vector<double> stageCosts() const
  {
    return { voxelizeSeconds(), project.measured() ? project.median() : stage_project,
             octomap.measured() ? octomap.median() : stage_octomap,
             msg_markers.measured() ? msg_markers.median() : stage_messages, setgrid.median() };
  }
};

/// Cases above this many cells get no dense grid in the bench (the fast voxeliser on its own, the
/// one-thread run, the stages one by one): a grid the node builds in tiles need not fit.
constexpr std::uint64_t DENSE_MAX_CELLS = 600000000;
/// The updateNode baseline builds a pointer tree of every cell: above this it takes minutes and GBs.
constexpr std::uint64_t UPDATE_NODE_MAX_CELLS = 20000000;

/// How a run measures (from the command line).
struct MeasureSettings
{
  int runs = 5;
  int threads = 0;           // as given: 0 = all cores
  int resolved_threads = 1;  // the count used
  bool fast_only = false;    // only the fast voxeliser (scripts/bench_peers)
  std::size_t reference_sample = REFERENCE_SAMPLE_CELLS;
};

/// Measures case `c` (which must be usable): every stage, the reference, the set_grid path and its
/// memory. A case the node refuses comes back with `skipped` saying why. @throws what a stage throws.
CaseResult measureCase(const MeasureSettings& settings, const Case& c);

}  // namespace map_builder::bench
