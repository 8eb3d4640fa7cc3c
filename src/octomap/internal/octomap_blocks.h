#pragma once

// The OctoMap of doc/contract.md section 4 serialised cube by cube (not installed): shared by
// serializeOctomap() (the whole grid at once) and the tiled build (one key-aligned block of the
// grid at a time, then the blocks' subtrees joined under the root). What it is built on has headers
// of its own: the key lattice, the node states and the memory the streams are written into.

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "map_builder/octomap/octomap_conversion.h"
#include "octomap/internal/key_lattice.h"
#include "octomap/internal/node_states.h"
#include "octomap/internal/payload_memory.h"

namespace map_builder::core
{
namespace detail
{
/// Depth of every OcTree: the root is the cube of level 16, a leaf of resolution g is level 0.
constexpr unsigned TREE_DEPTH = 16;

/// Bytes of one node in writeData()'s stream: the float log-odds, then the child bit mask.
constexpr std::size_t FULL_NODE_BYTES = sizeof(float) + 1;

/**
 * A box of a grid's cells: cells [begin[a], end[a]) along each axis a, stored x fastest from
 * `cells` (which points at cell (begin[0], begin[1], begin[2])); any non-zero byte is occupied.
 */
struct CellBlock
{
  const std::uint8_t* cells = nullptr;
  std::array<int, 3> begin{ { 0, 0, 0 } };
  std::array<int, 3> end{ { 0, 0, 0 } };

  std::size_t rowStride() const { return std::size_t(end[0] - begin[0]); }
  std::size_t layerStride() const { return rowStride() * std::size_t(end[1] - begin[1]); }
  /// Cell (begin[0], j, k).
  const std::uint8_t* row(int j, int k) const
  {
    return cells + std::size_t(j - begin[1]) * rowStride() + std::size_t(k - begin[2]) * layerStride();
  }
};

/**
 * The size of the serialised subtree of one key-aligned cube: what its node and every node below it
 * add to writeBinaryData()'s stream (2 bytes per inner node) and to writeData()'s (FULL_NODE_BYTES
 * per node), in OctoMap's depth-first order. A leaf or absent cube adds nothing itself: its parent
 * writes a leaf's record.
 */
struct SubtreeCounts
{
  std::uint8_t state = ABSENT;
  std::uint64_t nodes = 0;  ///< nodes written (0 unless MIXED)
  std::uint64_t inner = 0;  ///< inner nodes among them
  /// serializeCube() only: the occupied cells it read (every cell whose key lies in the cube).
  std::uint64_t occupied_cells = 0;
};

/// Where serializeCube() writes: called once, with the counts, when the cube is inner; returns the
/// start of the place for its 2 * inner binary and FULL_NODE_BYTES * nodes full bytes (nullptr: that
/// stream is not written).
using SubtreeAllocator = std::function<std::pair<std::int8_t*, std::int8_t*>(const SubtreeCounts&)>;

/**
 * Serialises the subtree of the key cube of `level` (2 <= level <= TREE_DEPTH) at cube coordinates
 * `cube` (its keys are [cube << level, (cube + 1) << level) per axis) from `cells`, which must
 * hold every grid cell whose key lies in that cube. With level TREE_DEPTH and cube 0 it is the whole
 * tree (whose root is inner for any grid: 32767 cells fill no level-15 cube). The bytes never
 * depend on `threads`.
 */
SubtreeCounts serializeCube(const KeyLattice& lattice, const CellBlock& cells, unsigned level,
                            const std::array<int, 3>& cube, const SubtreeAllocator& allocate, int threads);

/// A cube of one level, and its serialised subtree, as the tiled build collects them.
struct CubeSubtree
{
  std::array<int, 3> cube{ { 0, 0, 0 } };
  SubtreeCounts counts;
  ReleasedBytes binary, full;  ///< its bytes, when inner and asked for
};

/**
 * The whole tree's payload from the subtrees of disjoint key cubes of one level (>= 2) that
 * together hold every cell of the grid: the tree above them is built from their states, and
 * each subtree's bytes are copied into place and freed. Byte for byte what serializeOctomap()
 * gives for the same cells, with `headroom` free bytes in front of each payload.
 */
OctomapPayload assembleOctomap(const KeyLattice& lattice, unsigned level, std::vector<CubeSubtree>& cubes, bool binary,
                               bool full, const OctomapHeadroom& headroom);

}  // namespace detail
}  // namespace map_builder::core
