#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>

#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/loaded_model.h"

namespace map_builder::core
{
/**
 * Farthest from 0 a fit's margin, z_min, z_max and origin_z may reach [m]: as far as a loaded
 * model's coordinates may (loadModel() refuses any beyond +-1e9 m), so a value beyond it is a
 * unit or typing error, refused naming it rather than blamed on the geometry.
 */
constexpr double MAX_FIT_DISTANCE_M = 1e9;

/// What a fitted grid is asked for (`fit_grid`, `--fit`, `initial_grid: {fit: true, ...}`).
struct GridFitRequest
{
  double grid_size = 0.0;  ///< cell edge g [m]; as GridSpec::grid_size (gridSizeFault())
  double margin_m = 0.0;   ///< free space kept around the finite geometry on every side [m]; in [0, MAX_FIT_DISTANCE_M]
  /// Lowest z the grid must reach [m]; unset: the geometry's lowest point minus the margin.
  std::optional<double> z_min;
  /// Highest z the grid must reach [m]; unset: the geometry's highest point plus the margin.
  std::optional<double> z_max;
  /// The grid's origin_z [m], a multiple of grid_size; unset: from the ground plane (see fitGrid()).
  std::optional<double> origin_z;

  /// Checks every field (z values within +-MAX_FIT_DISTANCE_M). @throws GridSpecError naming the field, its value and
  /// the reason.
  void validate() const;
};

/// A fitted grid and what it was fitted to.
struct FittedGrid
{
  GridSpec spec;
  Eigen::AlignedBox3d geometry;   ///< bounds of the finite geometry (the triangles) [m]
  Eigen::AlignedBox3d covered;    ///< the box the grid had to cover: geometry plus margin, z as requested [m]
  std::optional<double> floor_z;  ///< height of the ground plane that set origin_z, if one did [m]
  std::string origin_z_rule;      ///< how origin_z was chosen, for the user

  /// One line: the spec, its cell count, the covered box and the origin_z rule.
  std::string summary() const;
};

/**
 * The grid of cell `request.grid_size` that covers the model's finite geometry grown by the
 * margin, with its origin on the g lattice (origin_x, origin_y, origin_z are integer multiples
 * k * g, computed as double(k) * g), so the OctoMap's leaves are the grid's cells.
 *
 * - x and y: origin = the largest multiple of g at or below (lowest point - margin); the count is
 *   the smallest n >= 1 with origin + n * g (the grid's own upper bound) at or above
 *   (highest point + margin). So every triangle lies inside the closed grid box with the margin,
 *   and dropping a boundary row of cells would uncover part of it.
 * - Infinite planes (`model.planes`) bound nothing. The highest *ground plane* (a plane whose
 *   normal is exactly +z, at height h) sets the default origin_z: the lowest multiple z0 of g,
 *   not below the highest multiple at or below h, with h < z0 + ground_clearance — the 2D map's
 *   prism starts at origin_z + ground_clearance and is closed, so that is where the floor leaves
 *   it. With ground_clearance 0 a floor at h = 0 gives origin_z = g (the floor touches only the
 *   layers below origin_z); with any ground_clearance in (0, g] it gives origin_z = 0.
 * - Without a ground plane (and without `request.origin_z`) origin_z is the grid's bottom
 *   (grid_number_z_lo = 0): everything is in the 2D map.
 * - z: the grid covers [z_min, z_max] (each from the request, or the geometry's lowest point minus
 *   the margin / highest plus the margin) in whole layers from origin_z. A default origin_z
 *   outside that range is moved to its nearest end; a requested one is kept and the grid grows to
 *   reach it. At least one layer.
 *
 * @param ground_clearance_m the node's `ground_clearance` (used for the default origin_z only).
 * @param max_cells the largest grid accepted.
 * @throws GridSpecError for an invalid request (validate()), a model without triangles, a
 *         requested origin_z that is not a multiple of g (naming the two nearest that are), and a
 *         grid over `max_cells` or over the int16 counts of SetGrid — then naming the cell count
 *         and the finest grid_size that fits, found by bisection and checked by fitting it.
 */
FittedGrid fitGrid(const LoadedModel& model, const GridFitRequest& request, double ground_clearance_m,
                   std::uint64_t max_cells);

}  // namespace map_builder::core
