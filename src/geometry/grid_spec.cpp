#include "map_builder/geometry/grid_spec.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"

namespace map_builder::core
{
namespace
{
// OctoMap keys are 16-bit with the origin at key 32768: a coordinate maps to a key only when
// |coordinate| < 32768 * resolution.
constexpr double OCTOMAP_KEY_HALF_RANGE = 32768.0;

[[noreturn]] void refuse(const std::string& field, const std::string& value, const std::string& reason)
{
  throw GridSpecError("invalid grid: " + field + " = " + value + ": " + reason);
}
}  // namespace

std::string gridSizeFault(double grid_size)
{
  static_assert(MIN_GRID_SIZE_M == 1e-9 && MAX_GRID_SIZE_M == 1e9, "the message below gives the range");
  if (!std::isfinite(grid_size))
    return "must be a finite number";
  if (!(grid_size > 0.0))
    return "must be greater than 0";
  if (grid_size < MIN_GRID_SIZE_M || grid_size > MAX_GRID_SIZE_M)
    return "must be from 1e-9 to 1e9 m (a cell outside that is a unit or typing error, and the 2D map's resolution "
           "and the OctoMap's coordinates are float32 numbers, where 1e300 is inf and 1e-300 is 0)";
  return "";
}

std::uint64_t GridSpec::cellCount() const
{
  if (grid_number_x < 0 || grid_number_y < 0 || nz() < 0)
    return 0;
  return std::uint64_t(grid_number_x) * std::uint64_t(grid_number_y) * std::uint64_t(nz());
}

std::uint64_t GridSpec::layerCellCount() const
{
  if (grid_number_x < 0 || grid_number_y < 0)
    return 0;
  return std::uint64_t(grid_number_x) * std::uint64_t(grid_number_y);
}

bool GridSpec::operator==(const GridSpec& other) const
{
  return firstDifference(other).empty();
}

std::string GridSpec::firstDifference(const GridSpec& other) const
{
  // Plain == on doubles: NaN differs from everything, -0.0 equals 0.0 (same cell boxes).
  if (!(origin_x == other.origin_x))
    return "origin_x";
  if (!(origin_y == other.origin_y))
    return "origin_y";
  if (!(origin_z == other.origin_z))
    return "origin_z";
  if (!(grid_size == other.grid_size))
    return "grid_size";
  if (grid_number_x != other.grid_number_x)
    return "grid_number_x";
  if (grid_number_y != other.grid_number_y)
    return "grid_number_y";
  if (grid_number_z_hi != other.grid_number_z_hi)
    return "grid_number_z_hi";
  if (grid_number_z_lo != other.grid_number_z_lo)
    return "grid_number_z_lo";
  return "";
}

std::string GridSpec::toString() const
{
  std::ostringstream out;
  out << "origin (" << formatFullPrecision(origin_x) << ", " << formatFullPrecision(origin_y) << ", "
      << formatFullPrecision(origin_z) << ") size " << formatFullPrecision(grid_size) << " cells " << grid_number_x
      << " x " << grid_number_y << " x (" << grid_number_z_hi << " above + " << grid_number_z_lo << " below)";
  return out.str();
}

void GridSpec::validate(std::uint64_t max_cells) const
{
  const std::pair<const char*, double> doubles[] = {
    { "origin_x", origin_x }, { "origin_y", origin_y }, { "origin_z", origin_z }, { "grid_size", grid_size }
  };
  for (const auto& field : doubles)
    if (!std::isfinite(field.second))
      refuse(field.first, formatFullPrecision(field.second), "must be a finite number");
  const std::string grid_size_fault = gridSizeFault(grid_size);
  if (!grid_size_fault.empty())
    refuse("grid_size", formatFullPrecision(grid_size), grid_size_fault);
  if (grid_number_x < 1)
    refuse("grid_number_x", std::to_string(grid_number_x), "must be at least 1");
  if (grid_number_y < 1)
    refuse("grid_number_y", std::to_string(grid_number_y), "must be at least 1");
  if (grid_number_z_hi < 0)
    refuse("grid_number_z_hi", std::to_string(grid_number_z_hi), "must be at least 0");
  if (grid_number_z_lo < 0)
    refuse("grid_number_z_lo", std::to_string(grid_number_z_lo), "must be at least 0");
  if (nz() < 1)
    refuse("grid_number_z_hi + grid_number_z_lo", std::to_string(nz()), "the grid needs at least one layer");
  if (cellCount() > max_cells)
    refuse("grid_number_x * grid_number_y * (grid_number_z_hi + grid_number_z_lo)", std::to_string(cellCount()),
           "more cells than max_cells = " + std::to_string(max_cells));

  // The extreme cell centres along each axis must have OctoMap keys.
  const double limit = OCTOMAP_KEY_HALF_RANGE * grid_size;
  const Eigen::Vector3d lowest = cellCenter(*this, 0, 0, 0);
  const Eigen::Vector3d highest = cellCenter(*this, nx() - 1, ny() - 1, nz() - 1);
  const char* origin_names[] = { "origin_x", "origin_y", "origin_z" };
  const double origins[] = { origin_x, origin_y, origin_z };
  for (int axis = 0; axis < 3; ++axis)
  {
    const double worst = std::max(std::abs(lowest[axis]), std::abs(highest[axis]));
    if (!(worst < limit))
      refuse(origin_names[axis], formatFullPrecision(origins[axis]),
             "the grid reaches a cell centre at " + formatFullPrecision(worst) +
                 " m from 0 along that axis, outside "
                 "OctoMap's key range (|coordinate| < 32768 * grid_size = " +
                 formatFullPrecision(limit) + " m)");
  }
}

Eigen::Vector3d cellCenter(const GridSpec& spec, int i, int j, int k)
{
  const double half = 0.5 * spec.grid_size;
  return Eigen::Vector3d(cellLowerX(spec, i) + half, cellLowerY(spec, j) + half, cellLowerZ(spec, k) + half);
}

Eigen::Vector3d gridMin(const GridSpec& spec)
{
  return Eigen::Vector3d(cellLowerX(spec, 0), cellLowerY(spec, 0), cellLowerZ(spec, 0));
}

Eigen::Vector3d gridMax(const GridSpec& spec)
{
  return Eigen::Vector3d(cellLowerX(spec, spec.nx()), cellLowerY(spec, spec.ny()), cellLowerZ(spec, spec.nz()));
}

int floorCell(double p, double lower, double grid_size)
{
  const double cell = std::floor((p - lower) / grid_size);
  // Saturate instead of overflowing for points far outside any grid.
  if (cell < double(std::numeric_limits<int>::min() / 2))
    return std::numeric_limits<int>::min() / 2;
  if (cell > double(std::numeric_limits<int>::max() / 2))
    return std::numeric_limits<int>::max() / 2;
  return int(cell);
}

}  // namespace map_builder::core