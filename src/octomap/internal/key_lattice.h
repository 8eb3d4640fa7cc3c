#pragma once

// A grid's cells in OctoMap's key space (not installed): which key coordToKey() gives each cell
// centre, and which cells each key holds. Shared by the mask plane (which reads the cells of each
// key), the serialisation and the tiled build (which plans its tiles in keys).

#include <octomap/OcTree.h>

#include <vector>

#include "map_builder/geometry/grid_spec.h"

namespace map_builder::core
{
namespace detail
{
/**
 * One axis of a grid in OctoMap's key space: the key coordToKey() gives each cell centre, which
 * never decreases with the cell index. Off the half-cell shift the keys are consecutive; at it,
 * floor rounding can give two neighbours one key and skip the next key, so a key holds 0, 1 or
 * 2 cells. The cells of any key range are consecutive.
 */
class KeyAxis
{
public:
  KeyAxis() = default;
  /// @throws GridSpecError naming `caller` when a cell centre has no key.
  KeyAxis(const octomap::OcTree& lattice, const GridSpec& spec, int axis, const char* caller);

  /// The smallest and the largest key of a cell centre.
  int firstKey() const { return first_key_; }
  int lastKey() const { return first_key_ + int(cell_begin_.size()) - 2; }
  int cellCount() const { return int(keys_.size()); }
  int keyOf(int cell) const { return keys_[std::size_t(cell)]; }
  /// True when cell c has key firstKey() + c for every cell.
  bool contiguous() const { return contiguous_; }
  /// The first cell whose key is at least `key` (cellCount() when none is).
  int firstCellFrom(int key) const
  {
    if (key <= first_key_)
      return 0;
    if (key > lastKey())
      return cellCount();
    return cell_begin_[std::size_t(key - first_key_)];
  }
  /// The cells of `key`: [firstCellFrom(key), firstCellFrom(key + 1)).
  int cellsOf(int key) const { return firstCellFrom(key + 1) - firstCellFrom(key); }

private:
  int first_key_ = 0;
  bool contiguous_ = true;
  std::vector<int> keys_;        // per cell
  std::vector<int> cell_begin_;  // per key of [firstKey, lastKey + 1]: firstCellFrom(key)
};

/// The three key axes of a grid and the values OctoMap gives its leaves.
struct KeyLattice
{
  /// Validates nothing but the key range. @throws GridSpecError naming `caller` for a centre without a key.
  KeyLattice(const GridSpec& spec, const char* caller);

  KeyAxis axis[3];
  double resolution = 0.0;  ///< OcTree::getResolution() for g
  float occupied_log = 0.0f;
  float free_log = 0.0f;
};

}  // namespace detail
}  // namespace map_builder::core
