#pragma once

// Private to src/loaders: a scene put together from its entries' loads (loadScene()'s rules), for
// loadScene() itself and for the load worker's parent, which takes a scene whose every entry is in
// the load cache from there without starting a worker.

#include <functional>
#include <string>
#include <vector>

#include "map_builder/loaders/scene.h"

namespace map_builder::core
{
namespace detail
{
/// loadScene()'s result, each entry loaded by `load_entry`. @throws ModelLoadError as loadScene().
LoadedModel assembleScene(const std::vector<SceneEntry>& entries, const std::string& scene_name,
                          const std::function<LoadedModel(const SceneEntry&)>& load_entry);
}  // namespace detail
}  // namespace map_builder::core
