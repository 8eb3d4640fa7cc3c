#include "map_builder/map_builder_config.h"

#include <cmath>

#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"

namespace map_builder::core
{
namespace
{
[[noreturn]] void refuse(const std::string& name, const std::string& value, const std::string& reason)
{
  throw ParameterError("invalid parameter " + name + " = " + value + ": " + reason);
}

/// A parameter's value as a stream prints a double by default (6 significant digits).
std::string str(double value)
{
  return formatSignificant(value, 6);
}
}  // namespace

void MapBuilderConfig::validate() const
{
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(placement.pose[i]))
      refuse("model_pose[" + std::to_string(i) + "]", str(placement.pose[i]), "must be a finite number");
  if (!std::isfinite(placement.scale) || !(placement.scale > 0.0))
    refuse("model_scale", str(placement.scale), "must be a finite number greater than 0");
  if (!map_models.empty())
  {
    if (!map_model.empty())
      refuse("map_model", "\"" + map_model + "\"", "set either map_model or map_models, not both");
    const ModelPlacement identity;
    for (int i = 0; i < 6; ++i)
      if (placement.pose[i] != identity.pose[i])
        refuse("model_pose[" + std::to_string(i) + "]", str(placement.pose[i]),
               "applies to map_model only; give each map_models entry its own pose");
    if (placement.scale != identity.scale)
      refuse("model_scale", str(placement.scale),
             "applies to map_model only; give each map_models entry its own scale");
  }
  for (std::size_t e = 0; e < map_models.size(); ++e)
  {
    const std::string name = "map_models[" + std::to_string(e) + "]";
    const SceneEntry& entry = map_models[e];
    if (entry.file.empty())
      refuse(name + ".file", "\"\"", "must name a model file");
    for (int i = 0; i < 6; ++i)
      if (!std::isfinite(entry.placement.pose[i]))
        refuse(name + ".pose[" + std::to_string(i) + "]", str(entry.placement.pose[i]), "must be a finite number");
    if (!std::isfinite(entry.placement.scale) || !(entry.placement.scale > 0.0))
      refuse(name + ".scale", str(entry.placement.scale), "must be a finite number greater than 0");
  }
  for (std::size_t p = 0; p < model_options.exclude_models.size(); ++p)
    if (model_options.exclude_models[p].empty())
      refuse("exclude_models[" + std::to_string(p) + "]", "\"\"", "must be a model name or glob pattern");
  load_cache.validate();
  load_worker.validate();
  if (probability_data_file.empty())
    refuse("probability_data_file", "\"\"", "must name a directory or a .map file");
  if (frame_id.empty())
    refuse("frame_id", "\"\"", "must not be empty");
  if (!std::isfinite(ground_clearance) || ground_clearance < 0.0)
    refuse("ground_clearance", str(ground_clearance), "must be a finite number >= 0");
  if (!std::isfinite(projection_max_height) || projection_max_height < 0.0)
    refuse("projection_max_height", str(projection_max_height), "must be a finite number >= 0 (0 means none)");
  if (projection_max_height > 0.0 && projection_max_height <= ground_clearance)
    refuse("projection_max_height", str(projection_max_height),
           "must be greater than ground_clearance = " + str(ground_clearance) + " (or 0 for none)");
  if (max_cells < 1)
    refuse("max_cells", std::to_string(max_cells), "must be at least 1");
  if (max_dense_cells < 1)
    refuse("max_dense_cells", std::to_string(max_dense_cells), "must be at least 1");
  if (max_marker_cubes < 1)
    refuse("max_marker_cubes", std::to_string(max_marker_cubes), "must be at least 1");
  if (threads < 0)
    refuse("threads", std::to_string(threads), "must be >= 0 (0 means one per core)");
  if (has_initial_grid)
  {
    try
    {
      if (initial_grid_fit)
        initial_fit.validate();
      else
      {
        initial_grid.validate(max_cells);
        if (fill_interior && initial_grid.cellCount() > max_dense_cells)
          throw GridSpecError("it has " + std::to_string(initial_grid.cellCount()) +
                              " cells, more than max_dense_cells = " + std::to_string(max_dense_cells) +
                              ", so it is built tile by tile, and fill_interior needs the whole grid at once");
      }
    }
    catch (const GridSpecError& error)
    {
      throw ParameterError(std::string("invalid parameter initial_grid: ") + error.what());
    }
  }
}

std::vector<SceneEntry> MapBuilderConfig::sceneEntries() const
{
  if (!map_models.empty())
    return map_models;
  SceneEntry entry;
  entry.file = map_model;
  entry.placement = placement;
  return { entry };
}

}  // namespace map_builder::core