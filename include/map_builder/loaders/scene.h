#pragma once

#include <string>
#include <vector>

#include "map_builder/loaders/load_cache.h"
#include "map_builder/loaders/model_loader.h"

namespace map_builder::core
{
/// One file of a composed scene (parameter `map_models`): `{file, pose, scale}`.
struct SceneEntry
{
  std::string file;          ///< VRML, any mesh assimp reads, or SDF (.world / .sdf)
  ModelPlacement placement;  ///< `pose` [x y z roll pitch yaw] and `scale`, applied to the whole file
};

/**
 * Loads a composed scene: every entry through loadModelCached() with its own placement, the shared
 * `options` (exclude_models and geometry_source apply to the SDF entries) and `cache` (each entry
 * is an entry of the load cache of its own), concatenated in order. A single entry is exactly
 * loadModelCached(entry.file, entry.placement, options, cache).
 *
 * The result's `name` (the archive's model name) is `scene_name` when non-empty, else the first
 * entry's stem (modelNameFromPath()); `path` and `format` list the entries; `planes`,
 * `excluded_models`, `warnings` and `stages` (summed per stage name, with `load_seconds`) are
 * collected from every entry.
 *
 * @throws ModelLoadError when `entries` is empty, or the first entry's error prefixed with
 *         `map_models[<index>]: ` (scenes of several entries only).
 */
LoadedModel loadScene(const std::vector<SceneEntry>& entries, const ModelLoadOptions& options = ModelLoadOptions(),
                      const std::string& scene_name = "", const LoadCacheSettings& cache = LoadCacheSettings::off());

}  // namespace map_builder::core
