#pragma once

// Private helpers of the voxelisers (not installed): the cell layout and the exact triangle rasteriser.

#include <cstdint>
#include <functional>
#include <vector>

#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/triangle_mesh.h"

namespace map_builder::core
{
namespace detail
{
/// A rectilinear cell layout: along axis a, cell c is the closed interval [axis[a][c], axis[a][c + 1]]. Every
/// axis has at least two non-decreasing bounds; cells are stored at i + nx * (j + ny * k).
struct CellBounds
{
  std::vector<double> axis[3];
  int count(int a) const { return int(axis[a].size()) - 1; }
};

/// The bounds of a grid's cells, exactly as cellLowerX/Y/Z() compute them (so the two agree bit for bit).
CellBounds gridCellBounds(const GridSpec& spec);

/**
 * Sets cells[i + nx * (j + ny * k)] = 1 for every cell whose closed box meets at least one triangle (touching
 * counts), decided exactly; other cells are left as they are. Triangles with a non-finite coordinate are ignored.
 * The result does not depend on `threads` (0 = all cores): threads own disjoint y slabs.
 */
void rasterizeTriangles(const TriangleMesh& mesh, const CellBounds& bounds, std::uint8_t* cells, int threads,
                        const std::function<void(double)>& progress = nullptr);

}  // namespace detail
}  // namespace map_builder::core