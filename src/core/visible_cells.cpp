#include "map_builder/core/visible_cells.h"

#include <cstring>

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "VisibleCells packs eight cells per load in little-endian byte order"
#endif

namespace map_builder::core
{
namespace
{
/// Bit b set where byte b of `bytes` is not zero, for the eight bytes of one load.
inline std::uint64_t packNonZeroBytes(std::uint64_t bytes)
{
  constexpr std::uint64_t LOW7 = 0x7F7F7F7F7F7F7F7FULL;
  const std::uint64_t high = (((bytes & LOW7) + LOW7) | bytes) & ~LOW7;  // bit 7 of each non-zero byte
  // Moves bit 8b + 7 to bit 56 + b; the partial products never overlap, so nothing carries.
  return ((high >> 7) * 0x0102040810204080ULL) >> 56;
}

/// Row `cells` (nx bytes) as bits: `words` must hold (nx + 63) / 64 zeroed words.
void packRow(const std::uint8_t* cells, int nx, std::uint64_t* words)
{
  int i = 0;
  for (; i + 8 <= nx; i += 8)
  {
    std::uint64_t bytes;
    std::memcpy(&bytes, cells + i, sizeof(bytes));
    if (bytes != 0)
      words[i >> 6] |= packNonZeroBytes(bytes) << (i & 63);
  }
  for (; i < nx; ++i)
  {
    if (cells[i] != 0)
      words[i >> 6] |= std::uint64_t(1) << (i & 63);
  }
}
}  // namespace

VisibleCells::VisibleCells(const DenseGrid& grid)
{
  const GridSpec& spec = grid.spec();
  if (grid.cells().size() != spec.cellCount() || grid.cells().empty())
    return;
  const int nx = spec.nx(), nz = spec.nz();
  ny_ = spec.ny();
  words_per_row_ = (nx + 63) / 64;
  layer_counts_.assign(std::size_t(nz), 0);

  std::vector<std::uint64_t> occupied(std::size_t(ny_) * std::size_t(nz) * std::size_t(words_per_row_), 0);
  const std::uint8_t* cells = grid.cells().data();
  for (int k = 0; k < nz; ++k)
  {
    for (int j = 0; j < ny_; ++j)
      packRow(cells + (std::size_t(j) + std::size_t(ny_) * std::size_t(k)) * std::size_t(nx), nx,
              occupied.data() + rowOffset(j, k));
  }

  bits_.assign(occupied.size(), 0);
  const std::ptrdiff_t stride_y = words_per_row_, stride_z = std::ptrdiff_t(ny_) * stride_y;
  for (int k = 0; k < nz; ++k)
  {
    std::uint64_t layer = 0;
    for (int j = 0; j < ny_; ++j)
    {
      const std::size_t row = rowOffset(j, k);
      const std::uint64_t* c = occupied.data() + row;
      std::uint64_t* out = bits_.data() + row;
      // On the grid's faces every occupied cell shows.
      const bool inner_row = j > 0 && j + 1 < ny_ && k > 0 && k + 1 < nz;
      for (std::ptrdiff_t w = 0; w < words_per_row_; ++w)
      {
        std::uint64_t shown = c[w];
        if (shown != 0 && inner_row)
        {
          // Bit b of `left` is the cell before cell 64 w + b, of `right` the one after; beyond the
          // row's ends they are 0 (the padding bits past nx are 0 too), so end cells show.
          const std::uint64_t left = (c[w] << 1) | (w > 0 ? c[w - 1] >> 63 : 0);
          const std::uint64_t right = (c[w] >> 1) | (w + 1 < words_per_row_ ? c[w + 1] << 63 : 0);
          const std::uint64_t buried =
              left & right & c[w - stride_y] & c[w + stride_y] & c[w - stride_z] & c[w + stride_z];
          shown &= ~buried;
        }
        out[w] = shown;
        layer += std::uint64_t(__builtin_popcountll(shown));
      }
    }
    layer_counts_[std::size_t(k)] = layer;
    count_ += layer;
  }
}

}  // namespace map_builder::core
