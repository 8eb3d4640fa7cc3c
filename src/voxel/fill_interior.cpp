#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "map_builder/voxel/voxelizer.h"

namespace map_builder::core
{
namespace
{
// Cell states during the fill, kept in the grid's own bytes: no visited set is needed.
constexpr std::uint8_t EMPTY = 0;
constexpr std::uint8_t OCCUPIED = 1;
constexpr std::uint8_t REACHED = 2;  // empty, connected to the boundary, its run is on the stack or done
constexpr std::uint8_t PENDING = 3;  // empty, connected to the boundary, not yet expanded (the stack was full)

/// A run of REACHED cells [lo, hi] in one x row (row = j + NY * k); NX <= 32767 fits 16 bits.
struct Span
{
  std::uint32_t row;
  std::uint16_t lo, hi;
};

/// The first index in [from, to] whose byte is not EMPTY, or to + 1: eight bytes at a time over long free runs.
int endOfEmptyRun(const std::uint8_t* r, int from, int to)
{
  int i = from;
  for (; i + 8 <= to + 1; i += 8)
  {
    std::uint64_t word;
    std::memcpy(&word, r + i, 8);
    if (word != 0)
      break;
  }
  while (i <= to && r[i] == EMPTY)
    ++i;
  return i;
}

/// The last index in [to, from] (scanning down from `from`) whose byte is not EMPTY, or to - 1.
int startOfEmptyRun(const std::uint8_t* r, int from, int to)
{
  int i = from;
  for (; i - 8 >= to - 1; i -= 8)
  {
    std::uint64_t word;
    std::memcpy(&word, r + i - 7, 8);
    if (word != 0)
      break;
  }
  while (i >= to && r[i] == EMPTY)
    --i;
  return i;
}

/**
 * Scanline flood fill over x runs. The stack is capped at about half a byte per cell; runs found while it is full
 * are marked PENDING in the grid and picked up by rescans, so memory stays bounded on any geometry.
 */
class BoundaryFill
{
public:
  explicit BoundaryFill(DenseGrid& grid)
    : nx_(grid.spec().nx())
    , ny_(grid.spec().ny())
    , nz_(grid.spec().nz())
    , cells_(grid.cells().data())
    , capacity_(std::max<std::size_t>(4096, grid.cells().size() / 16))
  {
  }

  void run()
  {
    const std::uint32_t rows = std::uint32_t(ny_) * std::uint32_t(nz_);
    for (std::uint32_t row = 0; row < rows; ++row)
    {
      const int j = int(row % std::uint32_t(ny_)), k = int(row / std::uint32_t(ny_));
      std::uint8_t* r = rowCells(row);
      if (j == 0 || j == ny_ - 1 || k == 0 || k == nz_ - 1)
      {
        claimAll(row, 0, nx_ - 1);
      }
      else
      {
        if (r[0] == EMPTY)
          claim(row, 0);
        if (r[nx_ - 1] == EMPTY)
          claim(row, nx_ - 1);
      }
      drainIfFull();
    }
    for (;;)
    {
      drain();
      if (!overflowed_)
        break;
      overflowed_ = false;  // set again if this pass runs out of stack once more
      for (std::uint32_t row = 0; row < rows; ++row)
      {
        std::uint8_t* r = rowCells(row);
        for (int i = 0; i < nx_;)
        {
          const void* found = std::memchr(r + i, PENDING, std::size_t(nx_ - i));
          if (!found)
            break;
          const int lo = int(static_cast<const std::uint8_t*>(found) - r);
          int hi = lo;
          while (hi + 1 < nx_ && r[hi + 1] == PENDING)
            ++hi;
          std::memset(r + lo, REACHED, std::size_t(hi - lo + 1));
          stack_.push_back({ row, std::uint16_t(lo), std::uint16_t(hi) });
          drainIfFull();
          i = hi + 1;
        }
      }
    }
  }

private:
  std::uint8_t* rowCells(std::uint32_t row) const { return cells_ + std::size_t(row) * std::size_t(nx_); }

  /// Takes the maximal EMPTY run through cell i of `row`; returns its last index.
  int claim(std::uint32_t row, int i)
  {
    std::uint8_t* r = rowCells(row);
    const int lo = startOfEmptyRun(r, i, 0) + 1;
    const int hi = endOfEmptyRun(r, i, nx_ - 1) - 1;
    const bool room = stack_.size() < capacity_;
    std::memset(r + lo, room ? REACHED : PENDING, std::size_t(hi - lo + 1));
    if (room)
      stack_.push_back({ row, std::uint16_t(lo), std::uint16_t(hi) });
    else
      overflowed_ = true;
    return hi;
  }

  /// Claims every EMPTY run meeting [lo, hi] of `row`.
  void claimAll(std::uint32_t row, int lo, int hi)
  {
    const std::uint8_t* r = rowCells(row);
    for (int i = lo; i <= hi;)
    {
      const void* empty = std::memchr(r + i, EMPTY, std::size_t(hi - i + 1));
      if (!empty)
        return;
      i = claim(row, int(static_cast<const std::uint8_t*>(empty) - r)) + 1;
    }
  }

  void drainIfFull()
  {
    if (stack_.size() >= capacity_)
      drain();
  }

  void drain()
  {
    while (!stack_.empty())
    {
      const Span span = stack_.back();
      stack_.pop_back();
      const int j = int(span.row % std::uint32_t(ny_)), k = int(span.row / std::uint32_t(ny_));
      const int nj[4] = { j - 1, j + 1, j, j };
      const int nk[4] = { k, k, k - 1, k + 1 };
      for (int n = 0; n < 4; ++n)
      {
        if (nj[n] < 0 || nj[n] >= ny_ || nk[n] < 0 || nk[n] >= nz_)
          continue;
        claimAll(std::uint32_t(nj[n]) + std::uint32_t(ny_) * std::uint32_t(nk[n]), span.lo, span.hi);
      }
    }
  }

  int nx_, ny_, nz_;
  std::uint8_t* cells_;
  std::size_t capacity_;
  std::vector<Span> stack_;
  bool overflowed_ = false;  // some run was left PENDING
};
}  // namespace

void fillInterior(DenseGrid& grid)
{
  CellArray& cells = grid.cells();
  if (cells.empty())
    return;
  for (std::uint8_t& cell : cells)
    cell = cell != EMPTY ? OCCUPIED : EMPTY;
  BoundaryFill(grid).run();
  // EMPTY cells were never reached from the boundary: they are enclosed.
  for (std::uint8_t& cell : cells)
    cell = cell == REACHED ? EMPTY : OCCUPIED;
}

}  // namespace map_builder::core