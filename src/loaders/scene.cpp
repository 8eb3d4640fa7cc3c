#include "map_builder/loaders/scene.h"

#include <algorithm>
#include <string>

#include "map_builder/util/errors.h"

namespace map_builder::core
{
LoadedModel loadScene(const std::vector<SceneEntry>& entries, const ModelLoadOptions& options,
                      const std::string& scene_name, const LoadCacheSettings& cache)
{
  if (entries.empty())
    throw ModelLoadError("Cannot load the scene: map_models lists no file");
  if (entries.size() == 1)
  {
    LoadedModel model = loadModelCached(entries[0].file, entries[0].placement, options, cache);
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
      part = loadModelCached(entries[e].file, entries[e].placement, options, cache);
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

}  // namespace map_builder::core
