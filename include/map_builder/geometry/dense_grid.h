#pragma once

#include <cstdint>
#include <vector>

#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/headroom_array.h"

namespace map_builder::core
{
/**
 * A dense 3D occupancy grid: one byte per cell, 0 free, 1 occupied, in doc/contract.md section 1 order
 * (cellIndex()). One byte keeps the grid directly usable as the `grid_3d` message payload: with
 * headroom for that message's header in front of the cells, the message is written around the grid
 * instead of copying it (see HeadroomArray).
 */
class DenseGrid
{
public:
  DenseGrid() = default;
  /// All cells free, `headroom_bytes` free bytes in front of them. Does not validate `spec`;
  /// callers validate first.
  explicit DenseGrid(const GridSpec& spec, std::size_t headroom_bytes = 0)
    : spec_(spec), cells_(spec.cellCount(), headroom_bytes)
  {
  }

  const GridSpec& spec() const { return spec_; }
  std::uint8_t at(int i, int j, int k) const { return cells_[cellIndex(spec_, i, j, k)]; }
  void set(int i, int j, int k, std::uint8_t value) { cells_[cellIndex(spec_, i, j, k)] = value; }
  bool occupied(int i, int j, int k) const { return at(i, j, k) != 0; }

  const CellArray& cells() const { return cells_; }
  CellArray& cells() { return cells_; }

  /// Number of non-zero cells.
  std::uint64_t occupiedCount() const;

  bool operator==(const DenseGrid& other) const { return spec_ == other.spec_ && cells_ == other.cells_; }

private:
  GridSpec spec_;
  CellArray cells_;
};

}  // namespace map_builder::core