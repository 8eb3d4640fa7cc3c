#include "map_builder/core/map_builder_config.h"

#include "map_builder/core/errors.h"

#include <cmath>
#include <sstream>

namespace map_builder::core
{
namespace
{
[[noreturn]] void refuse(const std::string& name, const std::string& value, const std::string& reason)
{
  throw ParameterError("invalid parameter " + name + " = " + value + ": " + reason);
}

std::string str(double value)
{
  std::ostringstream out;
  out << value;
  return out.str();
}
}  // namespace

void MapBuilderConfig::validate() const
{
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(placement.pose[i]))
      refuse("model_pose[" + std::to_string(i) + "]", str(placement.pose[i]), "must be a finite number");
  if (!std::isfinite(placement.scale) || !(placement.scale > 0.0))
    refuse("model_scale", str(placement.scale), "must be a finite number greater than 0");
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
  if (threads < 0)
    refuse("threads", std::to_string(threads), "must be >= 0 (0 means one per core)");
  if (has_initial_grid)
  {
    try
    {
      initial_grid.validate(max_cells);
    }
    catch (const GridSpecError& error)
    {
      throw ParameterError(std::string("invalid parameter initial_grid: ") + error.what());
    }
  }
}

}  // namespace map_builder::core