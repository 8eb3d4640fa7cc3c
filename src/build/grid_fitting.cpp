#include "map_builder/build/grid_fitting.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <utility>

#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"

namespace map_builder::core
{
namespace
{
/// SetGrid's counts are int16.
constexpr double MAX_COUNT = 32767.0;
/// Beyond this many cells from 0 a lattice index is no longer exact in a double (and far beyond
/// OctoMap's key range, 32768 cells), so the fit stops counting.
constexpr double MAX_LATTICE_INDEX = 4.0e15;

/// Numbers in the fit's messages: 9 significant digits, as the loaders print them.
std::string number(double value, int digits = 9)
{
  return formatSignificant(value, digits);
}

/// A cell count: every digit while a double holds it exactly, else 3 significant ones.
std::string count(double cells)
{
  return cells < 1e15 ? formatFixed(cells, 0) : formatSignificant(cells, 3);
}

/// The largest integer k with k * g <= value, in the arithmetic the grid uses (double(k) * g).
double latticeFloor(double value, double g)
{
  double k = std::floor(value / g);
  while (k * g > value)
    k -= 1.0;
  while ((k + 1.0) * g <= value)
    k += 1.0;
  return k;
}

/// The smallest n >= 0 with origin + n * g >= value (the grid's own upper bound, cellLowerX(n)).
double cellsUpTo(double origin, double value, double g)
{
  if (value <= origin)
    return 0.0;
  double n = std::ceil((value - origin) / g);
  if (n > MAX_LATTICE_INDEX)
    return n;
  while (origin + n * g < value)
    n += 1.0;
  while (n > 0.0 && origin + (n - 1.0) * g >= value)
    n -= 1.0;
  return n;
}

/// The smallest n >= 0 with origin + (-n) * g <= value (cellLowerZ(0) with grid_number_z_lo = n).
double cellsDownTo(double origin, double value, double g)
{
  if (value >= origin)
    return 0.0;
  double n = std::ceil((origin - value) / g);
  if (n > MAX_LATTICE_INDEX)
    return n;
  while (origin + (-n) * g > value)
    n += 1.0;
  while (n > 0.0 && origin + (-(n - 1.0)) * g <= value)
    n -= 1.0;
  return n;
}

/// Everything a fit depends on but the cell size.
struct FitInputs
{
  Eigen::AlignedBox3d geometry;
  Eigen::AlignedBox3d covered;
  std::optional<double> floor_z;
  std::optional<double> origin_z;
  double ground_clearance_m = 0.0;
  std::uint64_t max_cells = 0;
};

/// One fit at cell size g: the grid, or why it is not acceptable (with the counts it would have).
struct Attempt
{
  bool ok = false;
  GridSpec spec;
  double counts[3] = { 0.0, 0.0, 0.0 };  ///< NX, NY, NZ as they would be, even beyond int16
  std::string why;                       ///< empty when ok
  std::string origin_z_rule;

  double cells() const { return counts[0] * counts[1] * counts[2]; }
};

Attempt attemptFit(const FitInputs& in, double g)
{
  Attempt a;
  double origins[2] = { 0.0, 0.0 };
  for (int axis = 0; axis < 2; ++axis)
  {
    const double lo = in.covered.min()[axis], hi = in.covered.max()[axis];
    if (!(std::max(std::abs(lo), std::abs(hi)) / g < MAX_LATTICE_INDEX))
    {
      a.counts[axis] = std::numeric_limits<double>::infinity();
      a.why = std::string("the geometry reaches ") + (axis == 0 ? "x" : "y") + " = " +
              number(std::abs(lo) > std::abs(hi) ? lo : hi) + " m, too far from 0 for cells of " + number(g) + " m";
      return a;
    }
    origins[axis] = latticeFloor(lo, g) * g;
    a.counts[axis] = std::max(1.0, cellsUpTo(origins[axis], hi, g));
  }

  const double zlo = in.covered.min().z(), zhi = in.covered.max().z();
  if (!(std::max(std::abs(zlo), std::abs(zhi)) / g < MAX_LATTICE_INDEX) ||
      (in.floor_z && !(std::abs(*in.floor_z) / g < MAX_LATTICE_INDEX)))
  {
    a.counts[2] = std::numeric_limits<double>::infinity();
    a.why = "the geometry reaches z = " + number(std::abs(zlo) > std::abs(zhi) ? zlo : zhi) +
            " m, too far from 0 for cells of " + number(g) + " m";
    return a;
  }
  double oz = 0.0;
  if (in.origin_z)
  {
    oz = *in.origin_z;
    a.origin_z_rule = "origin_z " + number(oz) + " as requested";
  }
  else
  {
    const double bottom = latticeFloor(zlo, g) * g;
    // Without a ground plane, z = 0 is the floor when it lies inside the z range: Gazebo worlds
    // whose floor is a mesh, URDF environments and OpenHRP models all stand on it.
    const bool floor_at_zero = !in.floor_z && zlo < 0.0 && 0.0 < zhi;
    if (in.floor_z || floor_at_zero)
    {
      // The 2D prism starts at origin_z + ground_clearance and is closed: the floor leaves it when it lies below.
      const double h = in.floor_z ? *in.floor_z : 0.0;
      const double k = latticeFloor(h, g);
      oz = k * g;
      if (!(h < oz + in.ground_clearance_m))
        oz = (k + 1.0) * g;
      a.origin_z_rule = "origin_z " + number(oz) + ": the lowest multiple of grid_size at which the " +
                        (in.floor_z ? "ground plane" : "floor (no ground plane; 0 is inside the z range)") +
                        " at z = " + number(h) + " leaves the 2D map (ground_clearance " +
                        number(in.ground_clearance_m) + ")";
      const double top = bottom + cellsUpTo(bottom, zhi, g) * g;
      if (oz < bottom || oz > top)
      {
        oz = oz < bottom ? bottom : top;
        a.origin_z_rule +=
            ", moved to the " + std::string(oz == bottom ? "bottom" : "top") + " of the z range, " + number(oz);
      }
    }
    else
    {
      oz = bottom;
      a.origin_z_rule = "origin_z " + number(oz) +
                        ": the grid's bottom (no ground plane and 0 not inside the z range: "
                        "all of it is in the 2D map)";
    }
  }
  const double lo_layers = cellsDownTo(oz, zlo, g);
  double hi_layers = cellsUpTo(oz, zhi, g);
  if (lo_layers + hi_layers == 0.0)
    hi_layers = 1.0;
  a.counts[2] = lo_layers + hi_layers;

  const std::pair<const char*, double> int16_counts[] = { { "grid_number_x", a.counts[0] },
                                                          { "grid_number_y", a.counts[1] },
                                                          { "grid_number_z_hi", hi_layers },
                                                          { "grid_number_z_lo", lo_layers } };
  for (const auto& field : int16_counts)
  {
    if (field.second > MAX_COUNT)
    {
      a.why =
          std::string(field.first) + " would be " + count(field.second) + ", more than SetGrid's int16 allows (32767)";
      return a;
    }
  }
  if (a.cells() > double(in.max_cells))
  {
    a.why = "more than max_cells = " + std::to_string(in.max_cells);
    return a;
  }
  a.spec.origin_x = origins[0];
  a.spec.origin_y = origins[1];
  a.spec.origin_z = oz;
  a.spec.grid_size = g;
  a.spec.grid_number_x = std::int16_t(a.counts[0]);
  a.spec.grid_number_y = std::int16_t(a.counts[1]);
  a.spec.grid_number_z_hi = std::int16_t(hi_layers);
  a.spec.grid_number_z_lo = std::int16_t(lo_layers);
  try
  {
    a.spec.validate(in.max_cells);
  }
  catch (const GridSpecError& e)
  {
    a.why = e.what();
    return a;
  }
  a.ok = true;
  return a;
}

std::string dimensions(const Attempt& a)
{
  return count(a.counts[0]) + " x " + count(a.counts[1]) + " x " + count(a.counts[2]) + " = " + count(a.cells()) +
         " cells";
}

/// The finest cell size >= `g` (which does not fit) that fits, rounded up to 3 significant digits and checked.
std::optional<Attempt> finestFit(const FitInputs& in, double g)
{
  if (in.origin_z && *in.origin_z != 0.0)
  {
    // origin_z must stay a multiple of the cell: the candidates are |origin_z| / n.
    const double oz = std::abs(*in.origin_z);
    double fine = std::round(oz / g);  // fails
    Attempt coarse = attemptFit(in, oz);
    if (!coarse.ok)
      return std::nullopt;
    double lo = 1.0;  // fits
    while (fine - lo > 1.0)
    {
      const double mid = std::floor((lo + fine) / 2.0);
      if (attemptFit(in, oz / mid).ok)
        lo = mid;
      else
        fine = mid;
    }
    return attemptFit(in, oz / lo);
  }
  double lo = g, hi = g;
  Attempt fits;
  for (int step = 0; step < 2100 && !fits.ok; ++step)
  {
    hi *= 2.0;
    if (!std::isfinite(hi))
      return std::nullopt;
    fits = attemptFit(in, hi);
  }
  if (!fits.ok)
    return std::nullopt;
  for (int step = 0; step < 200 && hi - lo > hi * 1e-12; ++step)
  {
    const double mid = lo + (hi - lo) / 2.0;
    if (attemptFit(in, mid).ok)
      hi = mid;
    else
      lo = mid;
  }
  // A number a user can type: hi rounded up to 3 significant digits, stepped up until it fits.
  const double unit = std::pow(10.0, std::floor(std::log10(hi)) - 2.0);
  double digits = std::ceil(hi / unit * (1.0 - 1e-9));
  for (int step = 0; step < 50; ++step, digits += 1.0)
  {
    const double rounded = std::strtod(number(digits * unit, 3).c_str(), nullptr);
    Attempt attempt = attemptFit(in, rounded);
    if (attempt.ok)
      return attempt;
  }
  return attemptFit(in, hi);
}

}  // namespace

void GridFitRequest::validate() const
{
  auto refuse = [](const std::string& field, double value, const std::string& reason)
  { throw GridSpecError("cannot fit a grid: " + field + " = " + formatFullPrecision(value) + ": " + reason); };
  const std::string grid_size_fault = gridSizeFault(grid_size);
  if (!grid_size_fault.empty())
    refuse("grid_size", grid_size, grid_size_fault);
  const std::string reach =
      formatFullPrecision(MAX_FIT_DISTANCE_M) + " m, as far as a loaded model's coordinates may reach";
  if (!std::isfinite(margin_m) || margin_m < 0.0)
    refuse("margin", margin_m, "must be a finite number >= 0");
  if (margin_m > MAX_FIT_DISTANCE_M)
    refuse("margin", margin_m, "must be at most " + reach);
  const std::pair<const char*, const std::optional<double>*> heights[] = { { "z_min", &z_min },
                                                                           { "z_max", &z_max },
                                                                           { "origin_z", &origin_z } };
  for (const auto& [field, value] : heights)
  {
    if (*value && !std::isfinite(**value))
      refuse(field, **value, "must be a finite number");
    if (*value && std::abs(**value) > MAX_FIT_DISTANCE_M)
      refuse(field, **value, "must be within +-" + reach);
  }
  if (z_min && z_max && !(*z_min <= *z_max))
    refuse("z_max", *z_max, "must not be below z_min = " + formatFullPrecision(*z_min));
}

FittedGrid fitGrid(const LoadedModel& model, const GridFitRequest& request, double ground_clearance_m,
                   std::uint64_t max_cells)
{
  request.validate();
  if (!std::isfinite(ground_clearance_m) || ground_clearance_m < 0.0)
    throw GridSpecError("cannot fit a grid: ground_clearance = " + formatFullPrecision(ground_clearance_m) +
                        ": must be a finite number >= 0");
  if (model.mesh.empty())
    throw GridSpecError("cannot fit a grid: the model has no finite geometry (" + std::to_string(model.planes.size()) +
                        " infinite plane(s) and no triangles); give the grid with set_grid");
  const double g = request.grid_size;
  if (request.origin_z)
  {
    const double cells = *request.origin_z / g;
    if (!(std::abs(cells - std::round(cells)) <= 1e-9))
    {
      const double below = std::floor(cells) * g, above = std::ceil(cells) * g;
      throw GridSpecError("cannot fit a grid: origin_z = " + formatFullPrecision(*request.origin_z) +
                          " is not a multiple of grid_size " + number(g) + " (the nearest are " + number(below) +
                          " and " + number(above) +
                          "), so the OctoMap's leaves would not be the grid's cells; "
                          "use set_grid for an origin off the lattice");
    }
  }

  FitInputs in;
  in.geometry = model.mesh.bounds();
  in.covered = Eigen::AlignedBox3d(in.geometry.min() - Eigen::Vector3d::Constant(request.margin_m),
                                   in.geometry.max() + Eigen::Vector3d::Constant(request.margin_m));
  if (request.z_min)
    in.covered.min().z() = *request.z_min;
  if (request.z_max)
    in.covered.max().z() = *request.z_max;
  if (!(in.covered.min().z() <= in.covered.max().z()))
  {
    const std::string field = request.z_min ? "z_min" : "z_max";
    const double value = request.z_min ? *request.z_min : *request.z_max;
    throw GridSpecError("cannot fit a grid: " + field + " = " + formatFullPrecision(value) +
                        " leaves no z range: the " + (request.z_min ? "top" : "bottom") + " is " +
                        number(request.z_min ? in.covered.max().z() : in.covered.min().z()) + " (the geometry's " +
                        (request.z_min ? "highest point plus" : "lowest point minus") + " the margin)");
  }
  for (const InfinitePlane& plane : model.planes)
  {
    // Exactly upward planes only: a ground plane keeps its normal exact under yaw-only poses.
    if (plane.normal.x() == 0.0 && plane.normal.y() == 0.0 && plane.normal.z() > 0.0)
      in.floor_z = in.floor_z ? std::max(*in.floor_z, plane.point.z()) : plane.point.z();
  }
  in.origin_z = request.origin_z;
  in.ground_clearance_m = ground_clearance_m;
  in.max_cells = max_cells;

  const Attempt attempt = attemptFit(in, g);
  if (!attempt.ok)
  {
    std::string message = "cannot fit a grid of grid_size " + number(g) + " to the geometry with margin " +
                          number(request.margin_m) + ": it needs " + dimensions(attempt) + ", " + attempt.why;
    const std::optional<Attempt> finest = finestFit(in, g);
    if (finest)
      message += "; the finest grid_size that fits is " + formatRoundTrip(finest->spec.grid_size) + " (" +
                 dimensions(*finest) + ")";
    else
      message += "; no grid_size gives a grid that fits";
    // Real worlds hold the odd model placed kilometres away (a prop dropped from the sky): the
    // spans and the two ways round it save the user a search through the world file.
    const Eigen::AlignedBox3d& box = in.geometry;
    message += ". The finite geometry spans x [" + number(box.min().x(), 6) + ", " + number(box.max().x(), 6) +
               "] y [" + number(box.min().y(), 6) + ", " + number(box.max().y(), 6) + "] z [" +
               number(box.min().z(), 6) + ", " + number(box.max().z(), 6) +
               "] m; if a model far from the rest stretches it, leave that model out with exclude_models, "
               "or fit a band of heights with z_min / z_max";
    throw GridSpecError(message);
  }

  FittedGrid fitted;
  fitted.spec = attempt.spec;
  fitted.geometry = in.geometry;
  fitted.covered = in.covered;
  if (!request.origin_z)
    fitted.floor_z = in.floor_z;
  fitted.origin_z_rule = attempt.origin_z_rule;
  return fitted;
}

std::string FittedGrid::summary() const
{
  std::ostringstream out;
  auto range = [&out](const char* axis, double lo, double hi)
  { out << axis << " [" << number(lo, 6) << ", " << number(hi, 6) << "]"; };
  out << "fitted " << spec.toString() << " (" << spec.cellCount() << " cells) to ";
  range("x", covered.min().x(), covered.max().x());
  out << " ";
  range("y", covered.min().y(), covered.max().y());
  out << " ";
  range("z", covered.min().z(), covered.max().z());
  out << " m (finite geometry ";
  range("x", geometry.min().x(), geometry.max().x());
  out << " ";
  range("y", geometry.min().y(), geometry.max().y());
  out << " ";
  range("z", geometry.min().z(), geometry.max().z());
  out << " m); " << origin_z_rule;
  return out.str();
}

}  // namespace map_builder::core
