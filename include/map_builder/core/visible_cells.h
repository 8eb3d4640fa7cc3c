#pragma once

#include "map_builder/core/dense_grid.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace map_builder::core
{
/**
 * The occupied cells a CUBE_LIST marker of the grid shows: every occupied cell except those whose
 * six face neighbours are all occupied (cells on the grid's faces always show). Held as one bit per
 * cell, each row (j, k) in its own run of 64-bit words (bit b of word w is cell i = 64 w + b), so
 * finding them costs one pass over the grid's bytes, and the neighbour tests run on 64 cells at once.
 */
class VisibleCells
{
public:
  explicit VisibleCells(const DenseGrid& grid);

  std::uint64_t count() const { return count_; }
  /// Shown cells per layer k (NZ elements).
  const std::vector<std::uint64_t>& layerCounts() const { return layer_counts_; }

  /// Calls f(i, j, k) for every shown cell of layer k, in index order.
  template <typename F>
  void forEachInLayer(int k, F&& f) const
  {
    for (int j = 0; j < ny_; ++j)
    {
      const std::uint64_t* words = bits_.data() + rowOffset(j, k);
      for (int w = 0; w < words_per_row_; ++w)
      {
        for (std::uint64_t bits = words[w]; bits != 0; bits &= bits - 1)
          f(64 * w + __builtin_ctzll(bits), j, k);
      }
    }
  }

  /// Calls f(i, j, k) for every shown cell, in index order (SPEC section 1).
  template <typename F>
  void forEach(F&& f) const
  {
    for (int k = 0; k < int(layer_counts_.size()); ++k)
    {
      if (layer_counts_[std::size_t(k)] != 0)
        forEachInLayer(k, f);
    }
  }

private:
  std::size_t rowOffset(int j, int k) const
  {
    return (std::size_t(j) + std::size_t(ny_) * std::size_t(k)) * std::size_t(words_per_row_);
  }

  int ny_ = 0;
  int words_per_row_ = 0;
  std::vector<std::uint64_t> bits_;
  std::vector<std::uint64_t> layer_counts_;
  std::uint64_t count_ = 0;
};

/// VisibleCells(grid).forEach(f); @returns the number of calls.
template <typename F>
std::uint64_t forEachVisibleOccupiedCell(const DenseGrid& grid, F&& f)
{
  const VisibleCells visible(grid);
  visible.forEach(f);
  return visible.count();
}

/// The number of calls forEachVisibleOccupiedCell() makes.
inline std::uint64_t countVisibleOccupiedCells(const DenseGrid& grid)
{
  return VisibleCells(grid).count();
}

}  // namespace map_builder::core
