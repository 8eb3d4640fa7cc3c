// The tree read back from a binary OctoMap stream, the full stream derived from it, and the marker
// cubes: every expectation comes from an OcTree filled by one updateNode() per cell (OctoMap's own
// leaves, keys and centres) or from the dense grid itself.

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <array>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "map_builder/geometry/dense_grid.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/headroom_array.h"
#include "map_builder/octomap/occupied_cubes.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/octomap/octree_stream.h"
#include "map_builder/util/errors.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
using test::makeSpec;
using test::updateNodeTree;

/// A leaf as (level, x, y, z, occupied), level 0 one cell wide.
using Leaf = std::tuple<unsigned, int, int, int, bool>;

std::vector<Leaf> leavesOf(const octomap::OcTree& tree)
{
  std::vector<Leaf> leaves;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
  {
    const unsigned level = 16 - it.getDepth();
    const octomap::OcTreeKey key = it.getKey();
    leaves.emplace_back(level, key[0] >> level, key[1] >> level, key[2] >> level, tree.isNodeOccupied(*it));
  }
  std::sort(leaves.begin(), leaves.end());
  return leaves;
}

struct LeafCollector
{
  std::vector<Leaf> leaves;
  std::uint64_t inner_nodes = 0;
  void inner(unsigned, int, int, int, std::uint16_t) { ++inner_nodes; }
  void leaf(unsigned level, int x, int y, int z, bool occupied) { leaves.emplace_back(level, x, y, z, occupied); }
  static constexpr bool VISITS_LEAVES = true;
  bool descend(unsigned) const { return true; }
  void innerDone(unsigned, int, int, int, bool) {}
};

/// Grids with uniform blocks of every size, random cells, on and off OctoMap's lattice.
std::vector<DenseGrid> testGrids()
{
  std::vector<DenseGrid> grids;
  // On the lattice: a floor slab 2 cells thick, a wall, a box, scattered cells.
  DenseGrid room(makeSpec(0, 0, 0, 0.1, 37, 29, 12, 2));
  for (int j = 0; j < 29; ++j)
    for (int i = 0; i < 37; ++i)
      for (int k = 0; k < 2; ++k)
        room.set(i, j, k, 1);
  for (int k = 2; k < 14; ++k)
    for (int j = 0; j < 29; ++j)
      room.set(20, j, k, 1);
  for (int k = 3; k < 9; ++k)
    for (int j = 4; j < 12; ++j)
      for (int i = 3; i < 11; ++i)
        room.set(i, j, k, 1);
  room.set(30, 25, 13, 1);
  grids.push_back(room);
  // Off the lattice, negative origin, random cells at three densities.
  std::mt19937 rng(13);
  for (const double density : { 0.05, 0.5, 0.97 })
  {
    DenseGrid random(makeSpec(-1.337 * 0.05, -0.61 * 0.05 - 0.4, 0.23 * 0.05, 0.05, 21, 18, 9, 4));
    std::bernoulli_distribution occupied(density);
    for (std::uint8_t& cell : random.cells())
      cell = occupied(rng) ? 1 : 0;
    grids.push_back(random);
  }
  // Origin half a cell off the lattice: cells share leaves and keys are skipped.
  DenseGrid half(makeSpec(0.5 * 0.2, 0.0, 0.5 * 0.2, 0.2, 9, 7, 5, 1));
  for (int n = 0; n < int(half.cells().size()); n += 3)
    half.cells()[std::size_t(n)] = 1;
  grids.push_back(half);
  // All free, and all occupied.
  grids.emplace_back(makeSpec(0, 0, 0, 0.5, 5, 4, 3, 0));
  DenseGrid full(makeSpec(0, 0, 0, 0.5, 8, 8, 8, 0));
  full.cells().assign(full.cells().size(), 1);
  grids.push_back(full);
  return grids;
}
}  // namespace

TEST(OctreeStream, LeavesAreTheUpdateNodeTreesLeaves)
{
  for (const DenseGrid& grid : testGrids())
  {
    SCOPED_TRACE(grid.spec().toString());
    const auto tree = updateNodeTree(grid);
    const OctomapPayload payload = serializeOctomap(grid, true, false, 1);
    LeafCollector collector;
    EXPECT_EQ(walkBinaryStream(payload.binary, collector), tree->size());
    std::sort(collector.leaves.begin(), collector.leaves.end());
    EXPECT_EQ(collector.leaves, leavesOf(*tree));
    EXPECT_EQ(2 * collector.inner_nodes, payload.binary.size());
  }
}

TEST(OctreeStream, KeysAreOctomapsKeys)
{
  for (const double resolution : { 0.02, 0.05, 0.1, 0.3 })
  {
    const octomap::OcTree tree(resolution);
    for (const double c : { -655.0, -3.7, -0.01, 0.0, 0.004, 0.05, 2.5, 17.3, 655.0 })
      EXPECT_EQ(octreeKey(resolution, c), int(tree.coordToKey(c))) << resolution << " " << c;
  }
}

TEST(OctreeStream, BlockCentresAreOctomapsNodeCentres)
{
  for (const double resolution : { 0.05, 0.1, 0.3 })
  {
    octomap::OcTree tree(resolution);
    // Leaves of every size, at negative and positive coordinates.
    for (const double x : { -7.31, -0.01, 0.0, 0.02, 3.9, 40.0 })
      tree.updateNode(octomap::point3d(float(x), float(-x), float(x / 2)), true);
    for (auto it = tree.begin_tree(), end = tree.end_tree(); it != end; ++it)
    {
      if (it.getDepth() == 0)
        continue;
      const unsigned level = 16 - it.getDepth();
      const octomap::OcTreeKey key = it.getKey();
      EXPECT_EQ(octreeBlockCentre(resolution, level, key[0] >> level), it.getX()) << level;
      EXPECT_EQ(octreeBlockCentre(resolution, level, key[1] >> level), it.getY()) << level;
      EXPECT_EQ(octreeBlockCentre(resolution, level, key[2] >> level), it.getZ()) << level;
    }
  }
  // The root's cube is centred on the origin, as OctoMap's keyToCoord(key, 0).
  EXPECT_EQ(octreeBlockCentre(0.1, OCTREE_ROOT_LEVEL, 0), 0.0);
}

TEST(OctreeStream, FullStreamFromTheBinaryOneIsWriteData)
{
  for (const DenseGrid& grid : testGrids())
  {
    SCOPED_TRACE(grid.spec().toString());
    const auto tree = updateNodeTree(grid);
    const std::vector<std::int8_t> expected = test::streamBytes(*tree, false);
    const OctomapPayload payload = serializeOctomap(grid, true, false, 1);
    // Piece sizes smaller than, equal to and not a multiple of a node's 5 bytes, and the default.
    for (const std::size_t chunk : { std::size_t(1), std::size_t(5), std::size_t(37), std::size_t(1) << 20 })
    {
      std::vector<std::int8_t> written;
      std::size_t largest = 0;
      const std::uint64_t bytes = expandFullStream(
          payload,
          [&](const std::int8_t* data, std::size_t size)
          {
            written.insert(written.end(), data, data + size);
            largest = std::max(largest, size);
          },
          chunk);
      EXPECT_EQ(bytes, expected.size());
      EXPECT_TRUE(written == expected) << "chunk " << chunk;
      EXPECT_LE(largest, std::max<std::size_t>(chunk, 5));
    }
  }
}

TEST(OctreeStream, MalformedStreamsAreRefused)
{
  DenseGrid grid(makeSpec(0, 0, 0, 1.0, 3, 3, 3, 0));
  grid.set(1, 1, 1, 1);
  const OctomapPayload good = serializeOctomap(grid, true, false, 1);
  const auto ignore = [](const std::int8_t*, std::size_t) {};
  ASSERT_NO_THROW(expandFullStream(good, ignore));

  OctomapPayload truncated = good;
  truncated.binary.pop_back();
  truncated.binary.pop_back();
  EXPECT_THROW(expandFullStream(truncated, ignore), MapBuilderError);
  OctomapPayload odd = good;
  odd.binary.pop_back();
  EXPECT_THROW(expandFullStream(odd, ignore), MapBuilderError);
  std::vector<std::int8_t> longer(good.binary.begin(), good.binary.end());
  longer.push_back(0);
  longer.push_back(0);
  OctomapPayload trailing = good;
  trailing.binary = PayloadBytes(longer);
  EXPECT_THROW(expandFullStream(trailing, ignore), MapBuilderError);
  OctomapPayload miscounted = good;
  miscounted.node_count += 1;
  EXPECT_THROW(expandFullStream(miscounted, ignore), MapBuilderError);
  // Every child of every node "inner": the tree runs below the leaf level.
  OctomapPayload deep = good;
  deep.binary = PayloadBytes(std::vector<std::int8_t>(40, std::int8_t(0xFF)));
  EXPECT_THROW(expandFullStream(deep, ignore), MapBuilderError);
  EXPECT_THROW(OccupiedCubes(deep, 10), MapBuilderError);
  EXPECT_THROW(OccupiedCubes(good, 0), MapBuilderError);
}

namespace
{
/// The cubes OccupiedCubes gives, sorted, as (level, x, y, z).
std::vector<std::array<int, 4>> cubesOf(const OccupiedCubes& cubes)
{
  std::vector<std::array<int, 4>> out;
  cubes.forEach([&](unsigned level, int x, int y, int z) { out.push_back({ int(level), x, y, z }); });
  std::sort(out.begin(), out.end());
  return out;
}

/// The cubes for merging at `level` from the updateNode tree: occupied leaves of that level or
/// above as they are, smaller ones as their distinct level-`level` ancestors.
std::vector<std::array<int, 4>> expectedCubes(const octomap::OcTree& tree, unsigned level)
{
  std::set<std::array<int, 4>> cubes;
  for (const Leaf& leaf : leavesOf(tree))
  {
    if (!std::get<4>(leaf))
      continue;
    const unsigned l = std::get<0>(leaf);
    const unsigned shift = l >= level ? 0 : level - l;
    cubes.insert({ int(std::max(l, level)), std::get<1>(leaf) >> shift, std::get<2>(leaf) >> shift,
                   std::get<3>(leaf) >> shift });
  }
  return std::vector<std::array<int, 4>>(cubes.begin(), cubes.end());
}

/// How many cubes contain each cell's centre (OctoMap's key of the centre inside the cube's keys).
std::vector<int> coverage(const DenseGrid& grid, const std::vector<std::array<int, 4>>& cubes)
{
  const GridSpec& spec = grid.spec();
  const octomap::OcTree lattice(spec.grid_size);
  std::vector<int> covered(grid.cells().size(), 0);
  for (int k = 0; k < spec.nz(); ++k)
    for (int j = 0; j < spec.ny(); ++j)
      for (int i = 0; i < spec.nx(); ++i)
      {
        const Eigen::Vector3d c = cellCenter(spec, i, j, k);
        const octomap::OcTreeKey key = lattice.coordToKey(c.x(), c.y(), c.z());
        for (const auto& cube : cubes)
        {
          const unsigned level = unsigned(cube[0]);
          if ((key[0] >> level) == cube[1] && (key[1] >> level) == cube[2] && (key[2] >> level) == cube[3])
            ++covered[cellIndex(spec, i, j, k)];
        }
      }
  return covered;
}
}  // namespace

TEST(OccupiedCubes, UnmergedCubesAreTheOccupiedLeaves)
{
  for (const DenseGrid& grid : testGrids())
  {
    SCOPED_TRACE(grid.spec().toString());
    const auto tree = updateNodeTree(grid);
    const OctomapPayload payload = serializeOctomap(grid, true, false, 1);
    const OccupiedCubes cubes(payload, 1u << 30);
    const std::vector<std::array<int, 4>> expected = expectedCubes(*tree, 0);
    // Bounded by the grid's lowest and highest layer keys the cubes are the same.
    const GridSpec& g = grid.spec();
    const OccupiedCubes bounded(payload, 1u << 30,
                                { octreeKey(g.grid_size, cellCenter(g, 0, 0, 0).z()),
                                  octreeKey(g.grid_size, cellCenter(g, 0, 0, g.nz() - 1).z()) });
    EXPECT_EQ(cubesOf(bounded), cubesOf(cubes));
    if (grid.occupiedCount() > 0)
    {
      // A range that leaves out the top layer's key is refused, not silently cut.
      const int top = octreeKey(g.grid_size, cellCenter(g, 0, 0, g.nz() - 1).z());
      bool top_occupied = false;
      for (const auto& cube : expected)
        top_occupied = top_occupied || (cube[0] == 0 && cube[3] == top);
      if (top_occupied)
        EXPECT_THROW(OccupiedCubes(payload, 1u << 30, { 0, top - 1 }), MapBuilderError);
    }
    EXPECT_FALSE(cubes.merged());
    EXPECT_EQ(cubes.count(), expected.size());
    EXPECT_EQ(cubes.leafCount(), expected.size());
    const std::vector<std::array<int, 4>> got = cubesOf(cubes);
    EXPECT_EQ(got, expected);
    // Each cell's centre lies in one cube exactly when the updateNode tree's leaf holding it is
    // occupied: every occupied cell, and no free one unless it shares its leaf with an occupied cell
    // (the half-shifted grid).
    const std::vector<int> covered = coverage(grid, got);
    const GridSpec& spec = grid.spec();
    for (int k = 0; k < spec.nz(); ++k)
      for (int j = 0; j < spec.ny(); ++j)
        for (int i = 0; i < spec.nx(); ++i)
        {
          const Eigen::Vector3d c = cellCenter(spec, i, j, k);
          const octomap::OcTreeNode* leaf = tree->search(c.x(), c.y(), c.z());
          ASSERT_NE(leaf, nullptr);
          const std::size_t n = cellIndex(spec, i, j, k);
          EXPECT_EQ(covered[n], tree->isNodeOccupied(leaf) ? 1 : 0) << "cell " << i << " " << j << " " << k;
          if (grid.cells()[n])
            EXPECT_EQ(covered[n], 1) << "occupied cell " << i << " " << j << " " << k;
        }
  }
}

TEST(OccupiedCubes, MergingFitsTheLimitAndCoversEveryOccupiedCell)
{
  for (const DenseGrid& grid : testGrids())
  {
    SCOPED_TRACE(grid.spec().toString());
    const auto tree = updateNodeTree(grid);
    const OctomapPayload payload = serializeOctomap(grid, true, false, 1);
    const std::uint64_t leaves = expectedCubes(*tree, 0).size();
    for (const std::uint64_t max_cubes : { leaves, leaves / 2, leaves / 7, std::uint64_t(3), std::uint64_t(1) })
    {
      if (max_cubes == 0)
        continue;
      SCOPED_TRACE("max_cubes " + std::to_string(max_cubes));
      const OccupiedCubes cubes(payload, max_cubes);
      EXPECT_LE(cubes.count(), max_cubes);
      // The smallest level that fits, with the cubes that level gives.
      unsigned level = 0;
      while (expectedCubes(*tree, level).size() > max_cubes)
        ++level;
      EXPECT_EQ(cubes.minLevel(), level);
      EXPECT_EQ(cubes.merged(), level > 0);
      const std::vector<std::array<int, 4>> got = cubesOf(cubes);
      EXPECT_EQ(got, expectedCubes(*tree, level));
      EXPECT_EQ(cubes.count(), got.size());
      EXPECT_EQ(cubes.leafCount(), leaves);
      const std::vector<int> covered = coverage(grid, got);
      for (std::size_t c = 0; c < covered.size(); ++c)
        if (grid.cells()[c])
          EXPECT_EQ(covered[c], 1) << "occupied cell " << c;
      // The slabs add up to the cubes of each level and z.
      std::map<std::pair<int, int>, std::uint64_t> per_slab;
      for (const auto& cube : got)
        ++per_slab[{ cube[0], cube[3] }];
      std::map<std::pair<int, int>, std::uint64_t> slabs;
      for (const OccupiedCubes::Slab& slab : cubes.slabs())
        slabs[{ int(slab.level), slab.z }] = slab.count;
      EXPECT_EQ(slabs, per_slab);
    }
  }
}

TEST(HeadroomArray, KeepsItsHeadroomForOneCallerAndCopiesDeeply)
{
  CellArray cells(10, 6);
  EXPECT_EQ(cells.size(), 10u);
  EXPECT_EQ(cells.headroom(), 6u);
  EXPECT_TRUE(std::all_of(cells.begin(), cells.end(), [](std::uint8_t c) { return c == 0; }));
  std::uint8_t* room = cells.takeHeadroom();
  ASSERT_NE(room, nullptr);
  EXPECT_EQ(room + 6, cells.data());
  EXPECT_EQ(cells.takeHeadroom(), nullptr);  // the first caller's header stays

  cells[3] = 7;
  CellArray copy = cells;
  EXPECT_TRUE(copy == cells);
  EXPECT_NE(copy.data(), cells.data());
  EXPECT_NE(copy.takeHeadroom(), nullptr);  // a copy's headroom is its own
  copy[3] = 1;
  EXPECT_EQ(cells[3], 7);

  const std::shared_ptr<const void> owner = cells.allocation();
  const std::uint8_t* data = cells.data();
  CellArray moved = std::move(cells);
  EXPECT_EQ(moved.data(), data);
  EXPECT_TRUE(cells.empty());
  moved.clear();
  EXPECT_EQ(data[3], 7);  // still alive through `owner`
  EXPECT_EQ(CellArray().takeHeadroom(), nullptr);
  EXPECT_EQ(CellArray(4).takeHeadroom(), nullptr);

  PayloadBytes bytes(std::vector<std::int8_t>{ 1, -2, 3 });
  bytes.resize(5);
  EXPECT_TRUE(bytes == (std::vector<std::int8_t>{ 1, -2, 3, 0, 0 }));
  bytes.assign(2, -1);
  EXPECT_EQ(std::vector<std::int8_t>(bytes), (std::vector<std::int8_t>{ -1, -1 }));
}

TEST(HeadroomArray, GridAndPayloadsKeepTheHeadroomAskedFor)
{
  const GridSpec spec = makeSpec(0, 0, 0, 0.25, 6, 5, 3, 1);
  DenseGrid grid(spec, 40);
  EXPECT_EQ(grid.cells().headroom(), 40u);
  EXPECT_EQ(grid.cells().size(), spec.cellCount());
  grid.set(1, 2, 3, 1);
  OctomapHeadroom headroom;
  headroom.binary = 17;
  headroom.full = 23;
  const OctomapPayload with = serializeOctomap(grid, true, true, 2, headroom);
  const OctomapPayload without = serializeOctomap(grid, true, true, 2);
  EXPECT_EQ(with.binary.headroom(), 17u);
  EXPECT_EQ(with.full.headroom(), 23u);
  EXPECT_TRUE(with.binary == without.binary);
  EXPECT_TRUE(with.full == without.full);
}

}  // namespace map_builder::core
