#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/util/errors.h"

namespace map_builder::core
{
/*
 * Reading the tree back from its binary stream (OcTree::writeBinaryData(), OctomapPayload::binary):
 * per inner node, depth first from the root, two bytes of 2-bit child codes (children 0-3, then
 * 4-7; child c has bit 0 of c from x, bit 1 from y, bit 2 from z). The stream describes the tree
 * completely for a tree whose leaves hold only the clamping values, as every OctoMap map_builder
 * makes, so the markers and the full stream are derived from it rather than from the builder (the
 * dense and the tiled builds alike).
 *
 * A node is named by its level (0: a leaf one cell wide, at OctoMap depth 16; OCTREE_ROOT_LEVEL: the
 * root, depth 0) and its block coordinates at that level: it covers the keys
 * [x * 2^level, (x + 1) * 2^level) on x, and likewise on y and z.
 */

constexpr unsigned OCTREE_ROOT_LEVEL = 16;

/// writeBinaryNode()'s 2-bit code of a child.
enum class ChildCode : std::uint8_t
{
  UNKNOWN = 0,
  FREE_LEAF = 1,
  OCCUPIED_LEAF = 2,
  INNER = 3
};

/**
 * The centre coordinate of block `index` at `level` along one axis [m], as OctoMap's
 * keyToCoord(key, depth) computes it for that node (the same double operations; the root's is 0).
 */
inline double octreeBlockCentre(double resolution, unsigned level, int index)
{
  if (level >= OCTREE_ROOT_LEVEL)
    return 0.0;
  return (double(index - (32768 >> level)) + 0.5) * (resolution * double(1u << level));
}

/// OctoMap's key of a coordinate [m] at resolution g, as OcTree::coordToKey() computes it.
inline int octreeKey(double resolution, double coordinate)
{
  return int(std::floor((1.0 / resolution) * coordinate)) + 32768;
}

/// Child c's code in an inner node's two stream bytes (low byte children 0-3, 2 bits each).
inline ChildCode childCode(std::uint16_t codes, unsigned c)
{
  return ChildCode((codes >> (2 * c)) & 3);
}

/// The set bits of a 16-bit word (without the popcnt instruction the build may not target,
/// __builtin_popcount() is a library call).
inline unsigned bitCount16(std::uint16_t v)
{
  unsigned x = v;
  x = x - ((x >> 1) & 0x5555u);
  x = (x & 0x3333u) + ((x >> 2) & 0x3333u);
  x = (x + (x >> 4)) & 0x0F0Fu;
  return (x + (x >> 8)) & 0x1Fu;
}

namespace detail
{
template <class Visitor>
class BinaryStreamWalker
{
public:
  BinaryStreamWalker(const std::int8_t* data, std::size_t size, Visitor& visitor)
    : pos_(reinterpret_cast<const std::uint8_t*>(data)), end_(pos_ + size), visitor_(visitor)
  {
  }

  /// Walks the whole stream; @returns the node count (OcTree::size()).
  std::uint64_t run()
  {
    nodes_ = 1;
    node(OCTREE_ROOT_LEVEL, 0, 0, 0);
    if (pos_ != end_)
      throw MapBuilderError("OctoMap binary stream: " + std::to_string(end_ - pos_) +
                            " bytes left after the last node of the tree");
    return nodes_;
  }

private:
  bool node(unsigned level, int x, int y, int z)
  {
    if (end_ - pos_ < 2)
      throw MapBuilderError("OctoMap binary stream: truncated inside a node at level " + std::to_string(level));
    const std::uint16_t codes = std::uint16_t(pos_[0] | pos_[1] << 8);
    pos_ += 2;
    visitor_.inner(level, x, y, z, codes);
    // Children of a level-1 node are cells: none may be inner (code 3 has both bits set).
    if (level == 1 && (codes & (codes >> 1) & 0x5555))
      throw MapBuilderError("OctoMap binary stream: an inner node below the leaf level");
    if (!visitor_.descend(level))
    {
      const bool below = skipChildren(level, codes);
      visitor_.innerDone(level, x, y, z, below);
      return below;
    }
    bool occupied = false;
    if constexpr (!Visitor::VISITS_LEAVES)
    {
      // Only the inner children need a step: the visitor reads the leaves from `codes`.
      const std::uint16_t low = codes & 0x5555, high = (codes >> 1) & 0x5555;
      occupied = (high & ~low) != 0;
      nodes_ += std::uint64_t(bitCount16(std::uint16_t(low | high)));
      for (std::uint16_t inner = low & high; inner != 0; inner &= std::uint16_t(inner - 1))
      {
        const unsigned c = unsigned(__builtin_ctz(inner)) / 2;
        occupied = node(level - 1, 2 * x + int(c & 1), 2 * y + int((c >> 1) & 1), 2 * z + int(c >> 2)) || occupied;
      }
      visitor_.innerDone(level, x, y, z, occupied);
      return occupied;
    }
    for (unsigned c = 0; c < 8; ++c)
    {
      const ChildCode code = childCode(codes, c);
      if (code == ChildCode::UNKNOWN)
        continue;
      ++nodes_;
      const int cx = 2 * x + int(c & 1), cy = 2 * y + int((c >> 1) & 1), cz = 2 * z + int(c >> 2);
      if (code == ChildCode::INNER)
        occupied = node(level - 1, cx, cy, cz) || occupied;
      else
      {
        const bool leaf_occupied = code == ChildCode::OCCUPIED_LEAF;
        visitor_.leaf(level - 1, cx, cy, cz, leaf_occupied);
        occupied = occupied || leaf_occupied;
      }
    }
    visitor_.innerDone(level, x, y, z, occupied);
    return occupied;
  }

  /// Steps over the subtrees below a node without visiting them (only inner nodes take bytes);
  /// @returns whether a leaf below is occupied.
  bool skipChildren(unsigned level, std::uint16_t codes)
  {
    const std::uint16_t low = codes & 0x5555, high = (codes >> 1) & 0x5555;
    bool occupied = (high & ~low) != 0;  // a code 2 child
    nodes_ += std::uint64_t(bitCount16(std::uint16_t(low | high)));
    for (std::uint16_t inner = low & high; inner != 0; inner &= std::uint16_t(inner - 1))
    {
      if (end_ - pos_ < 2)
        throw MapBuilderError("OctoMap binary stream: truncated inside a node at level " + std::to_string(level - 1));
      const std::uint16_t child = std::uint16_t(pos_[0] | pos_[1] << 8);
      pos_ += 2;
      if (level == 2 && (child & (child >> 1) & 0x5555))
        throw MapBuilderError("OctoMap binary stream: an inner node below the leaf level");
      occupied = skipChildren(level - 1, child) || occupied;
    }
    return occupied;
  }

  const std::uint8_t* pos_;
  const std::uint8_t* end_;
  Visitor& visitor_;
  std::uint64_t nodes_ = 0;
};
}  // namespace detail

/**
 * Walks the tree of a binary stream depth first, in the stream's order, calling
 * `visitor.inner(level, x, y, z, std::uint16_t codes)` on entering an inner node (its two bytes,
 * childCode() reads them),
 * `visitor.leaf(level, x, y, z, bool occupied)` for each leaf and
 * `visitor.innerDone(level, x, y, z, bool occupied)` on leaving an inner node (occupied: a leaf
 * below it is, so its log-odds are the clamping maximum, as updateInnerOccupancy() sets them).
 * `visitor.descend(level)` false for an inner node steps over everything below it unvisited;
 * a visitor whose `VISITS_LEAVES` is false gets no leaf() calls (it reads leaves from `codes`).
 * @returns the node count (OcTree::size()).
 * @throws MapBuilderError for a truncated stream, bytes after the tree or an inner node below level 1.
 */
template <class Visitor>
std::uint64_t walkBinaryStream(const PayloadBytes& binary, Visitor& visitor)
{
  return detail::BinaryStreamWalker<Visitor>(binary.data(), binary.size(), visitor).run();
}

/// Receives a stream in pieces (expandFullStream()).
using StreamSink = std::function<void(const std::int8_t* data, std::size_t size)>;

/**
 * Writes the full stream (OcTree::writeData(): per node depth first its float log-odds, native
 * byte order, and its child bit mask) of the tree `payload.binary` describes: leaves at the
 * clamping maximum (occupied) or minimum (free) of an OcTree of `payload.resolution`, inner nodes
 * at the maximum of their children. Byte for byte OctomapPayload::full, handed to `sink` in pieces
 * of at most `chunk_bytes`, so the full stream is never held whole.
 * @returns the bytes written (5 per node).
 * @throws MapBuilderError for a malformed binary stream or one of other than payload.node_count nodes;
 *         what `sink` throws.
 */
std::uint64_t expandFullStream(const OctomapPayload& payload, const StreamSink& sink,
                               std::size_t chunk_bytes = std::size_t(1) << 20);

}  // namespace map_builder::core
