#pragma once

// The load worker: the third-party parsers (sdformat, assimp, Coin3D, urdfdom, GDAL, FreeImage,
// xacro) run in a child process with limits, so that a file that crashes them, hangs them or makes
// them allocate without end costs a clear error, never the node (doc/robustness.md).

#include <cstdint>
#include <string>
#include <vector>

#include "map_builder/geometry/loaded_model.h"
#include "map_builder/loaders/load_cache.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/loaders/scene.h"

namespace map_builder::core
{
/// The default of `load_memory_limit_mb`: the worker's address space.
constexpr std::int64_t DEFAULT_LOAD_MEMORY_LIMIT_MB = 4096;
/// The default of `load_time_limit` [s].
constexpr double DEFAULT_LOAD_TIME_LIMIT = 120.0;
/// The default of `load_output_limit_mb`: the packed model the worker hands back.
constexpr std::int64_t DEFAULT_LOAD_OUTPUT_LIMIT_MB = 2048;
/// The largest memory and output limit accepted (1 TiB), and the longest time limit (a week).
constexpr std::int64_t MAX_LOAD_LIMIT_MB = std::int64_t(1) << 20;
constexpr double MAX_LOAD_TIME_LIMIT = 7 * 24 * 3600.0;

/// The parameters `load_in_worker`, `load_memory_limit_mb`, `load_time_limit` and `load_output_limit_mb`.
struct LoadWorkerSettings
{
  /// Load in a worker process (the default); false runs the parsers in this process.
  bool enabled = true;
  /// The worker's address space (RLIMIT_AS) [MiB]: every library it maps and every allocation count.
  std::int64_t memory_limit_mb = DEFAULT_LOAD_MEMORY_LIMIT_MB;
  /// How long a load may take [s], wall clock; the worker's CPU time is bounded by this times its threads.
  double time_limit_s = DEFAULT_LOAD_TIME_LIMIT;
  /// The most the worker may hand back [MiB] (72 bytes a triangle).
  std::int64_t output_limit_mb = DEFAULT_LOAD_OUTPUT_LIMIT_MB;

  /// Loads in this process: what the tests of the loaders themselves and the benchmark's reference use.
  static LoadWorkerSettings off();

  /// @throws ParameterError naming the parameter, its value and the range.
  void validate() const;
};

/**
 * loadScene(entries, options, scene_name, cache), run in a worker process (`map_builder_load_worker`,
 * found beside the library or the program, or at $MAP_BUILDER_LOAD_WORKER) that sets its own limits
 * from `worker` before it reads anything, and hands the model back through a pipe as the load
 * cache's packed bytes (encodeLoadedModel()), which come back with one copy of the whole, none per
 * triangle. A scene whose every entry is in the load cache is taken from there without a worker
 * (loadFromCacheOnly(): no parser reads anything); otherwise the worker loads it through the cache.
 *
 * The result, and every ModelLoadError and ParameterError the load throws, are those of loadScene()
 * in this process. A worker that ends any other way becomes a ModelLoadError naming the model, the
 * last file the worker opened, and the limit it hit with the parameter that raises it: killed after
 * `time_limit_s`, out of CPU time, out of memory, more output than `output_limit_mb`, or a crash
 * (its signal). The stage `worker` says how long the worker took and its peak memory.
 *
 * With `worker.enabled` false, or `options.keep_parsed_model_files` (parses kept for later loads
 * need one process), this is loadScene() in this process.
 * @throws ModelLoadError as above, also when the worker program cannot be found or started.
 * @throws ParameterError for invalid `worker` or `cache` settings.
 */
LoadedModel loadSceneInWorker(const std::vector<SceneEntry>& entries, const ModelLoadOptions& options,
                              const std::string& scene_name, const LoadCacheSettings& cache,
                              const LoadWorkerSettings& worker);

/**
 * The worker program's path: $MAP_BUILDER_LOAD_WORKER when set, else the first executable
 * `map_builder_load_worker` beside this library (or the program it is linked into), in its
 * `map_builder/` subfolder (catkin's lib/map_builder), in `../bin` or `../lib/map_builder`, at the
 * install prefix, or in the build tree. "" when none exists; `searched` lists where it looked.
 */
std::string findLoadWorker(std::string& searched);

/**
 * The worker's whole life, for the `map_builder_load_worker` program: sets the limits its arguments
 * give (`--memory-limit-mb N --cpu-limit-s S`), reads the request from standard input, loads, and
 * writes the reply to standard output (everything the libraries print goes to standard error).
 * @returns the process's exit status.
 */
int runLoadWorker(int argc, char** argv);

}  // namespace map_builder::core
