#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "map_builder/build/map_building.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/triangle_mesh.h"

namespace map_builder::core
{
/// No tile holds more cells than this, whatever max_dense_cells allows: 16 MiB of cells fit the
/// last-level cache of small machines, so a tile's OctoMap reads the cells just voxelised from there.
constexpr std::uint64_t MAX_TILE_CELLS = std::uint64_t(1) << 24;

/**
 * How a grid is cut into tiles: the key-aligned cubes of one level of OctoMap's lattice (2^level
 * keys a side), clipped to the grid. Along axis a, tile t holds the cells whose keys lie in its
 * cube: cells [cell_begin[a][t], cell_begin[a][t + 1]). Each tile's cells are therefore exactly
 * one subtree of the OctoMap.
 */
struct TilePlan
{
  unsigned level = 0;
  std::array<int, 3> first_cube{ { 0, 0, 0 } };  ///< cube coordinate (key >> level) of each axis' first tile
  std::array<std::vector<int>, 3> cell_begin;    ///< per axis: tiles + 1 cell indices, from 0 to the cell count

  int tiles(int axis) const { return int(cell_begin[std::size_t(axis)].size()) - 1; }
  std::uint64_t tileCount() const;
  /// The product of the largest extent along each axis: no tile has more cells.
  std::uint64_t largestTileCells() const;
};

/**
 * The plan of the largest tiles (level at most 15) that hold at most `max_tile_cells` cells,
 * or of level-2 tiles (at most 4 x 4 x 4 cells off the half-cell shift) when even those hold more.
 * @throws GridSpecError when a cell centre lies outside OctoMap's key range.
 */
TilePlan planTiles(const GridSpec& spec, std::uint64_t max_tile_cells);

/// The cells one tile may hold when `threads` tiles are built at once: their share of
/// `max_dense_cells`, at most MAX_TILE_CELLS.
std::uint64_t tileCellBudget(std::uint64_t max_dense_cells, int threads);

/**
 * buildMaps() for a grid that is not held whole: tile by tile (planTiles() with
 * tileCellBudget()), each tile voxelised by the fast voxeliser on the tile's cells with the
 * triangles binned to its column of tiles, reduced into its part of the 2D map and its subtree of
 * the OctoMap, then freed; the subtrees are joined under the root at the end. The 2D map and both
 * OctoMap payloads equal those of the dense build byte for byte; `grid` stays empty and `tiled`
 * is true; the grid consumers are not called, the OctoMap consumer is once the payloads are
 * complete. One tile per thread is in flight (at most
 * max_dense_cells cells in all); the rest of the peak is the 2D map, the tiles' subtrees and, at
 * the end, the payloads they are copied into.
 * @throws GridSpecError as checkBuild(): an invalid spec, or fill_interior.
 */
BuiltMaps buildMapsInTiles(const TriangleMesh& mesh, const GridSpec& spec, const BuildOptions& options);

}  // namespace map_builder::core
