#pragma once

#include <cstdint>
#include <vector>

#include "map_builder/geometry/dense_grid.h"
#include "map_builder/geometry/triangle_mesh.h"

namespace map_builder::core
{
/// The 2D rule's options (doc/contract.md section 3).
struct ProjectionOptions
{
  /// Height above origin_z where the projected prism starts [m]; >= 0. 0 keeps the original rule.
  double ground_clearance_m = 0.0;
  /// Height above origin_z where the prism ends [m]; 0 means none (HI * g). Used when smaller.
  double max_height_m = 0.0;
};

/**
 * The prism of doc/contract.md section 3's exact rule: [z_low, z_high] = [oz + ground_clearance, oz + top].
 * @returns false when `options` keep the original rule (any occupied cell at or above origin_z),
 *          which needs no prism; z_low > z_high is an empty prism (the clearance above the top).
 * @throws ParameterError for an option that is negative or not finite.
 */
bool exactProjectionRange(const GridSpec& spec, const ProjectionOptions& options, double& z_low, double& z_high);

/**
 * The 2D map of doc/contract.md section 3: NX*NY bytes in OccupancyGrid row order, 1 where the closed prism
 * [cell x range] x [cell y range] x [oz + ground_clearance, oz + top] meets the model, else 0.
 * With default options this is exactly OR over k >= LO of grid(i, j, k) and the mesh is not read.
 * Otherwise the mesh is tested exactly against each prism (touching counts), and with interior
 * fill a filled 3D cell whose z range overlaps the prism's with positive thickness also occupies
 * it (so the defaults still reduce to the OR over k >= LO).
 *
 * @param grid the surface or filled 3D grid of the same spec.
 * @param interior_filled whether `grid` was interior-filled (its filled cells then count).
 */
std::vector<std::uint8_t> project2d(const TriangleMesh& mesh, const DenseGrid& grid, const ProjectionOptions& options,
                                    bool interior_filled = false, int threads = 0);

}  // namespace map_builder::core