#pragma once

// The tree above a box of key cubes whose subtrees are built elsewhere (not installed): the tiles of
// one cube in serializeCube(), the tiled build's cubes under the root in assembleOctomap(). Their
// states go in; the levels between are reduced from them as OcTree::updateInnerOccupancy() and
// prune() would leave them, and the nodes above the cubes are written in OctoMap's depth-first order.

#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "octomap/internal/node_states.h"
#include "octomap/internal/node_writer.h"
#include "octomap/internal/octomap_blocks.h"

namespace map_builder::core
{
namespace detail
{
/**
 * The tree between a cube (the root, of level `root_level`) and the cubes of `child_level` below
 * it that lie in a box: their states and counts go in, the levels between are reduced from them,
 * and write() writes the nodes above the children and hands each inner child its place in the
 * streams. Levels are stored x fastest over the box's range, which is small: one entry per tile
 * or per block of the tiled build.
 */
class CubeTree
{
public:
  /// The tree from the root cube of `root_level` down to the cubes of `child_level` in [lo, hi]
  /// (cube coordinates of that level, inclusive), which are all ABSENT until set.
  CubeTree(unsigned child_level, unsigned root_level, const std::array<int, 3>& lo, const std::array<int, 3>& hi)
    : child_level_(child_level), root_level_(root_level)
  {
    Box box;
    for (int a = 0; a < 3; ++a)
    {
      box.lo[a] = lo[a];
      box.n[a] = hi[a] - lo[a] + 1;
    }
    box.state.assign(box.size(), ABSENT);
    levels_.push_back(std::move(box));
    children_.resize(levels_[0].size());
  }

  /// The children: every cube of child_level in the box, numbered x fastest.
  std::size_t childCount() const { return children_.size(); }
  /// The number of the child at cube coordinates `cube` (inside the box).
  std::size_t childIndex(const std::array<int, 3>& cube) const { return levels_[0].index(cube[0], cube[1], cube[2]); }
  /// The cube coordinates of child `index`.
  std::array<int, 3> childCube(std::size_t index) const
  {
    const Box& box = levels_[0];
    const int x = int(index % std::size_t(box.n[0])), rest = int(index / std::size_t(box.n[0]));
    return { box.lo[0] + x, box.lo[1] + rest % box.n[1], box.lo[2] + rest / box.n[1] };
  }
  /// Sets child `index`'s subtree counts (ABSENT until set); build() reads them.
  void setChild(std::size_t index, const SubtreeCounts& counts)
  {
    children_[index] = counts;
    levels_[0].state[index] = counts.state;
  }
  const SubtreeCounts& child(std::size_t index) const { return children_[index]; }

  /// Reduces the levels above the children; returns the root's subtree counts.
  SubtreeCounts build()
  {
    std::uint64_t nodes = 0, inner = 0;
    for (unsigned level = child_level_ + 1; level <= root_level_; ++level)
    {
      const Box& below = levels_.back();
      Box box;
      for (int a = 0; a < 3; ++a)
      {
        box.lo[a] = below.lo[a] >> 1;
        box.n[a] = ((below.lo[a] + below.n[a] - 1) >> 1) - box.lo[a] + 1;
      }
      box.state.resize(box.size());
      for (int z = box.lo[2]; z < box.lo[2] + box.n[2]; ++z)
        for (int y = box.lo[1]; y < box.lo[1] + box.n[1]; ++y)
          for (int x = box.lo[0]; x < box.lo[0] + box.n[0]; ++x)
          {
            // prune() never collapses the root; no grid could make it a leaf anyway, as a side of
            // 32767 cells fills no level-15 cube.
            const std::uint64_t v = childStates(below, x, y, z);
            const std::uint8_t state = parentState(v);
            box.state[box.index(x, y, z)] = state;
            if (state & MIXED)
            {
              ++inner;
              nodes += presentChildren(v);
            }
          }
      levels_.push_back(std::move(box));
    }
    SubtreeCounts root;
    root.state = levels_.back().state[0];
    if (root.state & MIXED)
    {
      root.nodes = 1 + nodes;
      root.inner = inner;
      for (const SubtreeCounts& child : children_)
        if (child.state & MIXED)
        {
          root.nodes += child.nodes - 1;
          root.inner += child.inner;
        }
    }
    return root;
  }

  /// Writes the nodes above the children; `child(index, out)` writes inner child `index` at out's
  /// pointers and must advance them by exactly its counts.
  template <class WriteChild>
  void write(NodeWriter& out, WriteChild&& child) const
  {
    const Box& root = levels_.back();
    if (root.state[0] & MIXED)
      node(root_level_, root.lo[0], root.lo[1], root.lo[2], root.state[0], out, child);
  }

private:
  struct Box
  {
    int lo[3] = { 0, 0, 0 };
    int n[3] = { 0, 0, 0 };
    std::vector<std::uint8_t> state;
    std::size_t size() const { return std::size_t(n[0]) * std::size_t(n[1]) * std::size_t(n[2]); }
    std::size_t index(int x, int y, int z) const
    {
      return std::size_t(x - lo[0]) +
             std::size_t(n[0]) * (std::size_t(y - lo[1]) + std::size_t(n[1]) * std::size_t(z - lo[2]));
    }
    std::uint8_t at(int x, int y, int z) const
    {
      const bool inside = unsigned(x - lo[0]) < unsigned(n[0]) && unsigned(y - lo[1]) < unsigned(n[1]) &&
                          unsigned(z - lo[2]) < unsigned(n[2]);
      return inside ? state[index(x, y, z)] : ABSENT;
    }
  };

  /// The eight children of parent (x, y, z) in the box below, one state per byte, in child order.
  static std::uint64_t childStates(const Box& below, int x, int y, int z)
  {
    std::uint64_t v = 0;
    for (unsigned c = 0; c < 8; ++c)
      v |= std::uint64_t(below.at(2 * x + int(c & 1), 2 * y + int((c >> 1) & 1), 2 * z + int(c >> 2))) << (8 * c);
    return v;
  }

  template <class WriteChild>
  void node(unsigned level, int x, int y, int z, std::uint8_t state, NodeWriter& out, WriteChild& child) const
  {
    const Box& below = levels_[level - 1 - child_level_];
    const std::uint64_t v = childStates(below, x, y, z);
    out.inner(state, v);
    for (unsigned c = 0; c < 8; ++c)
    {
      const std::uint8_t s = std::uint8_t(v >> (8 * c));
      const int cx = 2 * x + int(c & 1), cy = 2 * y + int((c >> 1) & 1), cz = 2 * z + int(c >> 2);
      if (!(s & MIXED))
      {
        if (s != ABSENT)
          out.leaf(s);
      }
      else if (level - 1 == child_level_)
        child(below.index(cx, cy, cz), out);
      else
        node(level - 1, cx, cy, cz, s, out, child);
    }
  }

  unsigned child_level_, root_level_;
  std::vector<Box> levels_;  // child_level_ .. root_level_
  std::vector<SubtreeCounts> children_;
};

}  // namespace detail
}  // namespace map_builder::core
