#include "map_builder/geometry/dense_grid.h"

#include <algorithm>

namespace map_builder::core
{
std::uint64_t DenseGrid::occupiedCount() const
{
  return std::uint64_t(cells_.size()) - std::uint64_t(std::count(cells_.begin(), cells_.end(), std::uint8_t(0)));
}

}  // namespace map_builder::core