#include "map_builder/core/errors.h"
#include "map_builder/core/voxelizer.h"

namespace map_builder::core
{
std::unique_ptr<Voxelizer> makeVoxelizer(const std::string& name)
{
  if (name == "reference")
    return std::make_unique<ReferenceVoxelizer>();
  if (name == "fast")
    return std::make_unique<FastVoxelizer>();
  throw ParameterError("voxelizer \"" + name + "\": unknown name, expected \"reference\" or \"fast\"");
}

}  // namespace map_builder::core