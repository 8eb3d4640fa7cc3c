#pragma once

// The writer of OctoMap's two byte formats, node by node (not installed): the binary stream of
// OccupancyOcTreeBase::writeBinaryNode() (`octomap_binary` messages, .bt files) and the full stream of
// OcTreeBaseImpl::writeNodesRecurs() (`octomap_full` messages, .ot files), byte for byte as OctoMap's
// include/octomap/OccupancyOcTreeBase.hxx and OcTreeBaseImpl.hxx write them. The tile builder and the
// cube tree walk the tree and call it. Header only: it runs once per node, inlined into their walks.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "octomap/internal/key_lattice.h"
#include "octomap/internal/node_states.h"
#include "octomap/internal/octomap_blocks.h"

namespace map_builder::core
{
namespace detail
{
/// Bit 0 of each byte of `bits` (the others zero), gathered into bits 0..7 (byte i to bit i).
inline unsigned gatherByteBits(std::uint64_t bits)
{
  return unsigned((bits * 0x0102040810204080ULL) >> 56);
}

/// Bits 0-3 of `bits` moved to bits 0, 2, 4 and 6.
constexpr std::uint8_t spreadNibble(unsigned bits)
{
  return std::uint8_t((bits & 1) | (bits & 2) << 1 | (bits & 4) << 2 | (bits & 8) << 3);
}

/// One node of writeData()'s stream at `out`: the float log-odds at `log_odds` (native byte order, as OctoMap
/// writes it), then the child bit mask (bit c set when child c exists). Returns the byte after the record.
inline std::int8_t* writeFullRecord(std::int8_t* out, const void* log_odds, std::uint8_t child_mask)
{
  std::memcpy(out, log_odds, sizeof(float));
  out[sizeof(float)] = std::int8_t(child_mask);
  return out + FULL_NODE_BYTES;
}

/// Writes nodes into the two streams (either may be absent) as OccupancyOcTreeBase::writeBinaryNode()
/// (two bytes of 2-bit child codes per inner node, children 0-3 then 4-7: 01 free leaf, 10 occupied
/// leaf, 11 inner, 00 none) and OcTreeBaseImpl::writeNodesRecurs() (float log-odds and child mask
/// per node) write them; both in the same depth-first order, so one walk writes both.
class NodeWriter
{
public:
  NodeWriter(const KeyLattice& lattice, const std::vector<std::int8_t>& eight_leaves, std::int8_t* binary,
             std::int8_t* full)
    : binary_(binary), full_(full), eight_leaves_(eight_leaves.data())
  {
    std::memcpy(occupied_value_, &lattice.occupied_log, sizeof(float));
    std::memcpy(free_value_, &lattice.free_log, sizeof(float));
  }

  /// The eight leaf records below a level-1 block inside the grid, for each cell mask.
  static std::vector<std::int8_t> eightLeaves(const KeyLattice& lattice)
  {
    std::vector<std::int8_t> table(256 * 8 * FULL_NODE_BYTES);
    std::int8_t* leaf = table.data();
    for (unsigned mask = 0; mask < 256; ++mask)
      for (unsigned c = 0; c < 8; ++c)
        leaf = writeFullRecord(leaf, ((mask >> c) & 1) ? &lattice.occupied_log : &lattice.free_log, 0);
    return table;
  }

  /// The next byte of each stream (nullptr: not written); moved on past a subtree written elsewhere.
  std::int8_t*& binary() { return binary_; }
  std::int8_t*& full() { return full_; }

  /// A leaf (any present state without MIXED): a record without children.
  void leaf(std::uint8_t state)
  {
    if (full_)
      full_ = record(full_, state, 0);
  }

  /// An inner node of `state` whose eight children have the states `children` (one per byte).
  void inner(std::uint8_t state, std::uint64_t children)
  {
    if (binary_)
    {
      const std::uint64_t high = (children | children >> 1) & BYTE_ONES;  // leaf occupied or inner
      const std::uint64_t none = ~(children | children >> 1 | children >> 2) & BYTE_ONES;
      const std::uint64_t low = ((children >> 1) & BYTE_ONES) | none;  // leaf free or inner
      const unsigned lo = gatherByteBits(low), hi = gatherByteBits(high);
      std::int8_t* binary = binary_;
      binary[0] = std::int8_t(spreadNibble(lo & 0xF) | spreadNibble(hi & 0xF) << 1);
      binary[1] = std::int8_t(spreadNibble(lo >> 4) | spreadNibble(hi >> 4) << 1);
      binary_ = binary + 2;
    }
    if (full_)
      full_ = record(full_, state, std::uint8_t(~gatherByteBits((children >> 2) & BYTE_ONES)));
  }

  /// An inner level-1 block: its present cells and the occupied ones among them are its children.
  void cells(std::uint8_t state, std::uint8_t present, std::uint8_t mask)
  {
    if (binary_)
    {
      // Code 01 + occupied for a present cell, 00 for a missing one; the 2-bit fields cannot carry.
      std::int8_t* binary = binary_;
      binary[0] = std::int8_t(spreadNibble(present & 0xF) + spreadNibble(mask & 0xF));
      binary[1] = std::int8_t(spreadNibble(present >> 4) + spreadNibble(mask >> 4));
      binary_ = binary + 2;
    }
    if (full_)
    {
      std::int8_t* full = record(full_, state, present);
      const std::int8_t* leaves = eight_leaves_ + std::size_t(mask) * 8 * FULL_NODE_BYTES;
      if (present == 0xFF)
      {
        std::memcpy(full, leaves, 8 * FULL_NODE_BYTES);
        full += 8 * FULL_NODE_BYTES;
      }
      else
        for (unsigned left = present; left != 0; left &= left - 1)
        {
          std::memcpy(full, leaves + FULL_NODE_BYTES * unsigned(__builtin_ctz(left)), FULL_NODE_BYTES);
          full += FULL_NODE_BYTES;
        }
      full_ = full;
    }
  }

private:
  std::int8_t* record(std::int8_t* full, std::uint8_t state, std::uint8_t child_mask) const
  {
    return writeFullRecord(full, (state & OCCUPIED) ? occupied_value_ : free_value_, child_mask);
  }

  std::int8_t* binary_;  // nullptr: not written
  std::int8_t* full_;    // nullptr: not written
  const std::int8_t* eight_leaves_;
  std::int8_t occupied_value_[sizeof(float)];
  std::int8_t free_value_[sizeof(float)];
};

}  // namespace detail
}  // namespace map_builder::core
