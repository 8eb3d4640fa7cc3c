// Grid to OctoMap, the whole tree: serializeOctomap(), toOcTree(), and assembleOctomap(), which joins
// the tiled build's cubes under the root.
//
// The tree is never built node by node. The cells are read once, row by row, into one occupancy
// bit mask per 2^3 key block (level 1, the mask plane: mask_plane.cpp). Per key-aligned tile of 64^3
// keys, levels 2..6 are reduced from the plane's rows and kept in Morton order (the children of block
// m are blocks 8m..8m+7 of the level below), and the tile's nodes are written depth first straight
// from them and the plane (cube_serialization.cpp, through the byte-format writer of
// internal/node_writer.h): the writes of a tile are sequential and its reads stay in a few small
// arrays. A small tree of the tiles' states joins them under the root (internal/cube_tree.h). The node
// counts are known before anything is written, so each stream is allocated once at its exact size
// (payload_memory.cpp) and every tile writes its own part of it, on any thread. The result is node for
// node what per-cell updateNode(), updateInnerOccupancy() and prune() give (test_octomap_conversion.cpp
// checks that).
//
// Keys need not be consecutive: half a cell off the lattice two cells can share a key and the
// next key stays empty (key_lattice.cpp); the cells of each key are ORed, an empty key is absent
// (unknown).

#include "map_builder/octomap/octomap_conversion.h"

#include <array>
#include <cstdint>
#include <cstring>
#include <istream>
#include <memory>
#include <streambuf>
#include <string>
#include <utility>
#include <vector>

#include "map_builder/util/errors.h"
#include "octomap/internal/cube_tree.h"
#include "octomap/internal/node_writer.h"
#include "octomap/internal/octomap_blocks.h"
#include "octomap/internal/payload_memory.h"

namespace map_builder::core
{
namespace detail
{
OctomapPayload assembleOctomap(const KeyLattice& lattice, unsigned level, std::vector<CubeSubtree>& cubes, bool binary,
                               bool full, const OctomapHeadroom& headroom)
{
  std::array<int, 3> lo, hi;
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = lattice.axis[a].firstKey() >> level;
    hi[a] = lattice.axis[a].lastKey() >> level;
  }
  CubeTree top(level, TREE_DEPTH, lo, hi);
  std::vector<CubeSubtree*> subtree_of(top.childCount(), nullptr);
  for (CubeSubtree& cube : cubes)
  {
    const std::size_t index = top.childIndex(cube.cube);
    top.setChild(index, cube.counts);
    subtree_of[index] = &cube;
  }
  const SubtreeCounts counts = top.build();
  OctomapPayload payload;
  payload.resolution = lattice.resolution;
  payload.node_count = counts.nodes;
  if (binary)
    allocateStream(payload.binary, 2 * counts.inner, headroom.binary);
  if (full)
    allocateStream(payload.full, FULL_NODE_BYTES * counts.nodes, headroom.full);
  const std::vector<std::int8_t> eight_leaves = NodeWriter::eightLeaves(lattice);
  NodeWriter out(lattice, eight_leaves, binary ? payload.binary.data() : nullptr, full ? payload.full.data() : nullptr);
  top.write(out,
            [&](std::size_t index, NodeWriter& at)
            {
              CubeSubtree& subtree = *subtree_of[index];
              if (at.binary())
              {
                std::memcpy(at.binary(), subtree.binary.data(), subtree.binary.size());
                at.binary() += subtree.binary.size();
              }
              if (at.full())
              {
                std::memcpy(at.full(), subtree.full.data(), subtree.full.size());
                at.full() += subtree.full.size();
              }
              subtree.binary.reset();  // given back as soon as it is in place
              subtree.full.reset();
            });
  return payload;
}

}  // namespace detail

namespace
{
/// Validates the grid for `caller`'s error messages.
void checkGrid(const DenseGrid& grid, const char* caller)
{
  const GridSpec& spec = grid.spec();
  spec.validate(spec.cellCount());
  if (grid.cells().size() != spec.cellCount())
    throw GridSpecError(std::string(caller) + ": the grid holds " + std::to_string(grid.cells().size()) +
                        " cells but its spec (" + spec.toString() + ") needs " + std::to_string(spec.cellCount()));
}

OctomapPayload serializeGrid(const DenseGrid& grid, bool binary, bool full, int threads, const char* caller,
                             const OctomapHeadroom& headroom = OctomapHeadroom())
{
  checkGrid(grid, caller);
  const GridSpec& spec = grid.spec();
  const detail::KeyLattice lattice(spec, caller);
  detail::CellBlock cells;
  cells.cells = grid.cells().data();
  cells.end = { spec.nx(), spec.ny(), spec.nz() };
  OctomapPayload payload;
  payload.resolution = lattice.resolution;
  const detail::SubtreeCounts root = detail::serializeCube(
      lattice, cells, detail::TREE_DEPTH, { 0, 0, 0 },
      [&](const detail::SubtreeCounts& counts)
      {
        if (binary)
          detail::allocateStream(payload.binary, 2 * counts.inner, headroom.binary);
        if (full)
          detail::allocateStream(payload.full, detail::FULL_NODE_BYTES * counts.nodes, headroom.full);
        return std::make_pair(binary ? payload.binary.data() : nullptr, full ? payload.full.data() : nullptr);
      },
      threads);
  payload.node_count = root.nodes;
  payload.occupied_cells = root.occupied_cells;
  return payload;
}

/// Reads a byte vector as a stream without copying it.
class VectorBuffer : public std::streambuf
{
public:
  explicit VectorBuffer(PayloadBytes& bytes)
  {
    char* begin = reinterpret_cast<char*>(bytes.data());
    setg(begin, begin, begin + bytes.size());
  }
};
}  // namespace

std::unique_ptr<octomap::OcTree> toOcTree(const DenseGrid& grid)
{
  OctomapPayload payload = serializeGrid(grid, false, true, 1, "toOcTree");
  auto tree = std::make_unique<octomap::OcTree>(grid.spec().grid_size);
  VectorBuffer buffer(payload.full);
  std::istream stream(&buffer);
  tree->readData(stream);
  if (!stream)
    throw MapBuilderError("toOcTree: OctoMap could not read the tree of " + grid.spec().toString());
  return tree;
}

OctomapPayload serializeOctomap(const DenseGrid& grid, bool binary, bool full, int threads,
                                const OctomapHeadroom& headroom)
{
  return serializeGrid(grid, binary, full, threads, "serializeOctomap", headroom);
}

}  // namespace map_builder::core
