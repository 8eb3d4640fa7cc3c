#pragma once
// map_builder_bench's loads of real worlds: each loaded as the node loads it, without the load
// cache and then through a fresh one (its first load stores the entry, every later one hits).

#include <cstddef>
#include <string>
#include <vector>

#include "timing.h"

namespace map_builder::bench
{
/// The load cache's target for a world loaded again (issue: repeat loads within 0.2 s).
constexpr double CACHED_LOAD_TARGET_S = 0.2;
/// The CLI's end-to-end runs: --fit CLI_GRID_SIZE_M in the band --z-range CLI_Z_MIN_M CLI_Z_MAX_M
/// (a storey; real worlds hold stray models far off, the AWS hospital one 7.6e8 m down).
constexpr double CLI_GRID_SIZE_M = 0.05;
constexpr double CLI_Z_MIN_M = -0.3;
constexpr double CLI_Z_MAX_M = 3.5;

/// One world to load (`--load-world FILE [GAZEBO_MODEL_PATH]`).
struct WorldToLoad
{
  std::string file;
  std::string gazebo_model_path;  ///< "" keeps the environment's
};

/// How long one world takes to load.
struct WorldLoad
{
  WorldToLoad world;
  std::size_t triangles = 0;  ///< of the uncached load
  std::size_t warnings = 0;   ///< of the uncached load
  std::size_t files = 0;      ///< files the cache checks on a hit
  Timing before;              ///< sdformat reading every <include> in the world (read_includes_in_world), no cache
  Timing first;               ///< loadModel(), no cache
  std::string before_stages;  ///< the last such load's timingSummary()
  std::string first_stages;   ///< the last uncached load's timingSummary()
  std::string cached_stages;  ///< the last hit's timingSummary()
  Timing stored;              ///< the first load through an empty cache: the load, the files' hashes, the store
  Timing cached;              ///< every later load through it: all hits
  /// map_builder_cli from the world to every map file (--fit CLI_GRID_SIZE_M), a process per run:
  /// without the load cache, and through a cache it filled itself
  Timing cli_first, cli_cached;
  std::string cli_error;  ///< why the CLI was not timed
  /// loadSceneInWorker() as the nodes and the CLI load: without the cache, and through the filled one
  Timing worker_first, worker_cached;
  double worker_peak_mib = 0.0;    ///< the uncached worker's peak resident memory
  bool worker_same_model = false;  ///< the worker gave the in-process load's triangles, planes and warnings
  std::string cached_outcome;      ///< the last hit's cache stage ("hit: 189 files unchanged")
  bool same_model = false;         ///< the hits gave the uncached load's triangles, planes and warnings
  std::string error;               ///< why the world was not measured

  bool passes() const
  {
    return error.empty() && same_model && cached.measured() && cached.median() <= CACHED_LOAD_TARGET_S &&
           worker_same_model && worker_cached.measured() && worker_cached.median() <= CACHED_LOAD_TARGET_S;
  }
};

/// Loads `world` `runs` times as sdformat alone reads it and without the cache, once into an empty
/// cache and `runs` times from it.
WorldLoad measureWorldLoad(const WorldToLoad& world, int runs);

}  // namespace map_builder::bench
