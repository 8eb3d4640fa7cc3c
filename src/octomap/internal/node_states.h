#pragma once

// The state of a key-aligned cube, and the arithmetic on eight of them at once (one per byte of a
// word, in OctoMap's child order: bit 0 of the child index from x, bit 1 from y, bit 2 from z), as the
// mask plane, the tile builder, the cube tree and the node writer share it (not installed). Inline:
// it runs once per node, inside their loops.

#include <cstdint>
#include <cstring>

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the child-state arithmetic reads 8 states as one word");

namespace map_builder::core
{
namespace detail
{
/// The state of a key-aligned cube. Without MIXED or ABSENT it is a cube fully covered by cells of
/// one value (0 free, 1 occupied), i.e. a pruned leaf. ABSENT never combines with another bit.
constexpr std::uint8_t OCCUPIED = 1;  // some cell below is occupied (inner nodes hold the max)
constexpr std::uint8_t MIXED = 2;     // mixed values or partly outside the grid: an inner node
constexpr std::uint8_t ABSENT = 4;    // no cell below: no node

/// 1 in every byte: multiplies a state into all eight bytes, masks bit 0 of each.
constexpr std::uint64_t BYTE_ONES = 0x0101010101010101ULL;

/// The eight states at `states` as one word, child 0 in the low byte.
inline std::uint64_t loadStates(const std::uint8_t* states)
{
  std::uint64_t v;
  std::memcpy(&v, states, sizeof(v));
  return v;
}

/// The state of a parent from its eight children's states `v` (one per byte, child order):
/// absent if all are, a leaf if all are that leaf, else inner, occupied if any child is.
inline std::uint8_t parentState(std::uint64_t v)
{
  if (v == ABSENT * BYTE_ONES)
    return ABSENT;
  if (v == 0)
    return 0;
  if (v == BYTE_ONES)
    return OCCUPIED;
  return std::uint8_t(MIXED | ((v & BYTE_ONES) != 0 ? OCCUPIED : 0));
}

/// How many of the eight children `v` are present (not ABSENT, the only state with bit 2).
inline unsigned presentChildren(std::uint64_t v)
{
  return 8u - unsigned((((v >> 2) & BYTE_ONES) * BYTE_ONES) >> 56);  // the sum of the 0/1 bytes
}

/// Bit c set for each OctoMap child c (bit 0 from x, bit 1 from y, bit 2 from z) of a block whose
/// children lie inside the grid on the given sides: per axis bit 0 for the low child, bit 1 for the
/// high one.
inline std::uint8_t childPresence(unsigned x_sides, unsigned y_sides, unsigned z_sides)
{
  static constexpr std::uint8_t X[4] = { 0x00, 0x55, 0xAA, 0xFF }, Y[4] = { 0x00, 0x33, 0xCC, 0xFF },
                                Z[4] = { 0x00, 0x0F, 0xF0, 0xFF };
  return std::uint8_t(X[x_sides] & Y[y_sides] & Z[z_sides]);
}

/// How many of a block's two keys along an axis are present, by its sides.
inline constexpr std::uint8_t SIDE_COUNT[4] = { 0, 1, 1, 2 };

/// A level-1 block's state from its present cells and the occupied ones: only eight alike cells make a leaf.
inline std::uint8_t cellsState(std::uint8_t present, std::uint8_t mask)
{
  if (present == 0)
    return ABSENT;
  return present == 0xFF && (mask == 0 || mask == 0xFF) ? std::uint8_t(mask & 1) : std::uint8_t(MIXED | (mask != 0));
}

}  // namespace detail
}  // namespace map_builder::core
