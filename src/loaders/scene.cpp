#include "map_builder/loaders/scene.h"

#include <algorithm>
#include <functional>
#include <string>

#include "loaders/internal/scene_assembly.h"
#include "map_builder/util/errors.h"

namespace map_builder::core
{
namespace detail
{
LoadedModel assembleScene(const std::vector<SceneEntry>& entries, const std::string& scene_name,
                          const std::function<LoadedModel(const SceneEntry&)>& load_entry)
{
  if (entries.empty())
    throw ModelLoadError("Cannot load the scene: map_models lists no file");
  if (entries.size() == 1)
  {
    LoadedModel model = load_entry(entries[0]);
    if (!scene_name.empty())
      model.name = scene_name;
    return model;
  }

  LoadedModel scene;
  scene.name = scene_name.empty() ? modelNameFromPath(entries[0].file) : scene_name;
  scene.format = "scene of " + std::to_string(entries.size()) + " files";
  for (std::size_t e = 0; e < entries.size(); ++e)
  {
    LoadedModel part;
    try
    {
      part = load_entry(entries[e]);
    }
    catch (const ModelLoadError& error)
    {
      throw ModelLoadError("map_models[" + std::to_string(e) + "]: " + error.what());
    }
    scene.path += (e ? " + " : "") + part.path;
    scene.format += (e ? ", " : ": ") + part.format;
    scene.mesh.append(part.mesh);
    scene.planes.insert(scene.planes.end(), part.planes.begin(), part.planes.end());
    scene.excluded_models.insert(scene.excluded_models.end(), part.excluded_models.begin(), part.excluded_models.end());
    scene.warnings.insert(scene.warnings.end(), part.warnings.begin(), part.warnings.end());
    for (const LoadStage& stage : part.stages)
    {
      auto same = std::find_if(scene.stages.begin(), scene.stages.end(),
                               [&stage](const LoadStage& other) { return other.name == stage.name; });
      if (same == scene.stages.end())
        scene.stages.push_back(stage);
      else
      {
        same->seconds += stage.seconds;
        same->detail += "; " + stage.detail;
      }
    }
    scene.load_seconds += part.load_seconds;
  }
  scene.degenerate_triangles = scene.mesh.degenerateCount();
  return scene;
}
}  // namespace detail

LoadedModel loadScene(const std::vector<SceneEntry>& entries, const ModelLoadOptions& options,
                      const std::string& scene_name, const LoadCacheSettings& cache)
{
  return detail::assembleScene(entries, scene_name,
                               [&](const SceneEntry& entry)
                               { return loadModelCached(entry.file, entry.placement, options, cache); });
}

}  // namespace map_builder::core
