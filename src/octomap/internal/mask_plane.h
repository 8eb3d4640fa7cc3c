#pragma once

// Level 1 of the tree, read from the grid (not installed): mask_plane.cpp reads the cells of a key
// box once, row by row, into one occupancy bit mask per 2^3 key block; the tile builder reduces the
// levels above from it and the node writer takes the leaves' values from it.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "octomap/internal/key_lattice.h"
#include "octomap/internal/octomap_blocks.h"

namespace map_builder::core
{
namespace detail
{
/// Grids of fewer cells are serialised on one thread: starting one costs more than it saves.
constexpr std::uint64_t PARALLEL_MIN_CELLS = std::uint64_t(1) << 18;

/**
 * Level 1 of a key box: per 2^3 block, bit c set when its child c (a key) holds an occupied cell.
 * Blocks are stored x fastest over the box's block range; a key without cells contributes 0.
 */
struct MaskPlane
{
  int lo[3] = { 0, 0, 0 };                // first block per axis
  int n[3] = { 0, 0, 0 };                 // blocks per axis
  std::unique_ptr<std::uint8_t[]> masks;  // every mask is written, so never zeroed first
  /// Per axis and block (relative to lo): bit 0 when its low key holds cells of the box, bit 1 the high one.
  std::vector<std::uint8_t> sides[3];
  /// Per x block: childPresence() of its x sides alone, and how many of its x keys hold cells.
  std::vector<std::uint8_t> x_presence, x_count;
  /// Occupied cells among those read (every cell of the box's keys).
  std::uint64_t occupied_cells = 0;

  /// The mask of block (bx, by, bz), in absolute block coordinates, inside the box.
  std::size_t index(int bx, int by, int bz) const
  {
    return std::size_t(bx - lo[0]) +
           std::size_t(n[0]) * (std::size_t(by - lo[1]) + std::size_t(n[1]) * std::size_t(bz - lo[2]));
  }
};

/**
 * The mask plane of the key box [key_lo, key_hi] (inclusive) from `cells`, which hold every cell
 * of its keys, on up to `threads` threads (one for a box below PARALLEL_MIN_CELLS cells). The masks
 * never depend on `threads`.
 */
MaskPlane buildMaskPlane(const KeyLattice& lattice, const CellBlock& cells, const int (&key_lo)[3],
                         const int (&key_hi)[3], int threads);

}  // namespace detail
}  // namespace map_builder::core
