#pragma once

// The load cache: loadModel() results kept on disk and handed back while every file the load read
// is unchanged (doc/costs.md, "The load cache": what makes an entry, where it lives, what it
// cannot see).

#include <cstdint>
#include <optional>
#include <string>

#include "map_builder/geometry/loaded_model.h"
#include "map_builder/loaders/model_loader.h"

namespace map_builder::core
{
/// The default of `load_cache_max_mb`.
constexpr std::int64_t DEFAULT_LOAD_CACHE_MAX_MB = 1024;
/// The largest `load_cache_max_mb` accepted (1 TiB).
constexpr std::int64_t MAX_LOAD_CACHE_MAX_MB = std::int64_t(1) << 20;

/// The parameters `load_cache`, `load_cache_dir` and `load_cache_max_mb` (doc/contract.md section 7).
struct LoadCacheSettings
{
  bool enabled = true;
  /// The folder of the entries; "" is defaultLoadCacheDirectory().
  std::string directory;
  /// Entries beyond this many MiB together are evicted, least recently used first.
  std::int64_t max_mb = DEFAULT_LOAD_CACHE_MAX_MB;  ///< signed, so that a negative value is refused, not wrapped

  /// No cache: every load reads its files (what the tests and the benchmark's first loads use).
  static LoadCacheSettings off();

  /// @throws ParameterError naming `load_cache_max_mb` when it is not 1 to MAX_LOAD_CACHE_MAX_MB.
  void validate() const;
};

/**
 * Where the entries live when `load_cache_dir` is empty: `$XDG_CACHE_HOME/map_builder/load_cache`
 * when XDG_CACHE_HOME is an absolute path, else `$ROS_HOME/map_builder/load_cache` when ROS_HOME is
 * one (the folder ROS 1 keeps its own state and caches in, e.g. rospack's), else
 * `$HOME/.cache/map_builder/load_cache`; "" when none of them is set (no cache then).
 */
std::string defaultLoadCacheDirectory();

/**
 * loadModel(path, placement, options) through the load cache of `cache`.
 *
 * A lookup finds the entry of this load by a key of everything besides files that decides the
 * result: `path` as given and made absolute, `placement`, `options`, the environment variables
 * the lookups read (HOME, GAZEBO_MODEL_PATH, GAZEBO_RESOURCE_PATH, SDF_PATH, ROS_PACKAGE_PATH,
 * GZ_FUEL_CACHE_PATH, IGN_FUEL_CACHE_PATH), the entry format and the build of map_builder and of
 * the parsers it uses. The entry is trusted only when its checksum holds, every file the load
 * read has the same bytes again (a file that was missing is still missing), and every model://,
 * package://, file:// and Fuel lookup the load made finds the same file again. Then the model comes
 * back as loadModel() returned it — triangles, planes, format, excluded models and warnings alike —
 * with a single stage `cache` ("hit: N files unchanged"). Otherwise the model is loaded, stored
 * (written to a temporary file and renamed into place, so a reader sees a whole entry or none), and
 * `stages` gains `cache` saying why it missed and whether it was stored. A load that cannot list
 * its inputs (xacro) is loaded and not stored. With `cache.enabled` false this is loadModel().
 *
 * A failing load is never stored; the cache itself never fails a load: a folder that cannot be
 * created or written, a corrupt, truncated or foreign entry only makes it a miss, named in the stage.
 * @throws ModelLoadError as loadModel().
 */
LoadedModel loadModelCached(const std::string& path, const ModelPlacement& placement, const ModelLoadOptions& options,
                            const LoadCacheSettings& cache);

/**
 * What loadModelCached(path, placement, options, cache) returns when its entry is trusted now (a
 * hit, with its single stage `cache`); nullopt for a miss, and with `cache.enabled` false. Nothing
 * but the entry and the files it lists is read, and no parser runs: the load worker's parent takes
 * hits from here without starting a worker.
 */
std::optional<LoadedModel> loadFromCacheOnly(const std::string& path, const ModelPlacement& placement,
                                             const ModelLoadOptions& options, const LoadCacheSettings& cache);

}  // namespace map_builder::core
