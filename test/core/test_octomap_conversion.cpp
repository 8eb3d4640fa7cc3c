#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/util/errors.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
using test::leafwiseTree;
using test::makeSpec;
using test::streamBytes;
using test::updateNodeTree;

/// Calls f(i, j, k) for every cell, x fastest.
template <typename F>
void forEachCell(const GridSpec& spec, F f)
{
  for (int k = 0; k < spec.nz(); ++k)
  {
    for (int j = 0; j < spec.ny(); ++j)
    {
      for (int i = 0; i < spec.nx(); ++i)
      {
        f(i, j, k);
      }
    }
  }
}

/// Node for node: every node (inner ones too) in the same order with the same key, depth and log-odds.
void expectSameTree(const octomap::OcTree& actual, const octomap::OcTree& expected)
{
  ASSERT_EQ(actual.getResolution(), expected.getResolution());
  EXPECT_EQ(actual.size(), expected.size());
  EXPECT_EQ(actual.calcNumNodes(), expected.calcNumNodes());
  EXPECT_EQ(actual.calcNumNodes(), actual.size());
  EXPECT_EQ(actual.getNumLeafNodes(), expected.getNumLeafNodes());
  EXPECT_TRUE(actual == expected);
  auto a = actual.begin_tree(), b = expected.begin_tree();
  std::size_t nodes = 0;
  for (; a != actual.end_tree() && b != expected.end_tree(); ++a, ++b, ++nodes)
  {
    ASSERT_EQ(a.getKey(), b.getKey()) << "node " << nodes;
    ASSERT_EQ(a.getDepth(), b.getDepth()) << "node " << nodes;
    ASSERT_EQ(a.isLeaf(), b.isLeaf()) << "node " << nodes;
    ASSERT_EQ(a->getLogOdds(), b->getLogOdds()) << "node " << nodes;
  }
  EXPECT_TRUE(a == actual.end_tree());
  EXPECT_TRUE(b == expected.end_tree());
  EXPECT_EQ(nodes, expected.size());
}

/// Every cell centre finds a node (by double and by float coordinates) of the cell's occupancy at the
/// clamping bound; the centres one cell beyond each face find none.
void expectCellsMatch(const octomap::OcTree& tree, const DenseGrid& grid)
{
  const GridSpec& spec = grid.spec();
  forEachCell(spec,
              [&](int i, int j, int k)
              {
                const Eigen::Vector3d c = cellCenter(spec, i, j, k);
                const octomap::OcTreeNode* node = tree.search(c.x(), c.y(), c.z());
                ASSERT_NE(node, nullptr) << "cell " << i << " " << j << " " << k;
                EXPECT_EQ(node, tree.search(octomap::point3d(float(c.x()), float(c.y()), float(c.z()))));
                EXPECT_EQ(tree.isNodeOccupied(node), grid.occupied(i, j, k)) << "cell " << i << " " << j << " " << k;
                EXPECT_EQ(node->getLogOdds(),
                          grid.occupied(i, j, k) ? tree.getClampingThresMaxLog() : tree.getClampingThresMinLog());
                // The neighbours one cell beyond the grid along each axis are unknown.
                const int outside[3][2] = { { -1, spec.nx() }, { -1, spec.ny() }, { -1, spec.nz() } };
                const int index[3] = { i, j, k };
                for (int axis = 0; axis < 3; ++axis)
                {
                  for (int beyond : outside[axis])
                  {
                    if (std::abs(beyond - index[axis]) != 1)
                    {
                      continue;
                    }
                    int n[3] = { i, j, k };
                    n[axis] = beyond;
                    const Eigen::Vector3d o = cellCenter(spec, n[0], n[1], n[2]);
                    EXPECT_EQ(tree.search(o.x(), o.y(), o.z()), nullptr)
                        << "outside " << n[0] << " " << n[1] << " " << n[2];
                  }
                }
              });
}

/// Building more inner values or pruning must not change a finished tree.
void expectSettled(const octomap::OcTree& tree)
{
  octomap::OcTree again(tree);
  again.updateInnerOccupancy();
  again.prune();
  expectSameTree(again, tree);
}

DenseGrid randomGrid(const GridSpec& spec, unsigned seed)
{
  // 4-cell blocks of one value give pruning something to do; 5 % flipped cells break some blocks.
  DenseGrid grid(spec);
  std::mt19937 rng(seed);
  std::bernoulli_distribution block_occupied(0.3), flip(0.05);
  const int bx = spec.nx() / 4 + 1, by = spec.ny() / 4 + 1, bz = spec.nz() / 4 + 1;
  std::vector<std::uint8_t> blocks(std::size_t(bx) * by * bz);
  for (auto& b : blocks)
  {
    b = block_occupied(rng) ? 1 : 0;
  }
  forEachCell(spec,
              [&](int i, int j, int k)
              {
                const std::uint8_t v = blocks[std::size_t(i / 4) + bx * (std::size_t(j / 4) + by * std::size_t(k / 4))];
                grid.set(i, j, k, flip(rng) ? 1 - v : v);
              });
  return grid;
}

/// The first byte where two payloads differ, for a readable failure.
std::string firstDifference(const std::vector<std::int8_t>& actual, const std::vector<std::int8_t>& expected)
{
  const std::size_t n = std::min(actual.size(), expected.size());
  for (std::size_t b = 0; b < n; ++b)
  {
    if (actual[b] != expected[b])
    {
      return "byte " + std::to_string(b) + ": " + std::to_string(int(std::uint8_t(actual[b]))) + " instead of " +
             std::to_string(int(std::uint8_t(expected[b])));
    }
  }
  return actual.size() == expected.size()
             ? "none"
             : "sizes " + std::to_string(actual.size()) + " and " + std::to_string(expected.size());
}

/// serializeOctomap(grid) on 1 and 2 threads is byte for byte what `expected` writes, with its size.
void expectPayloadOf(const DenseGrid& grid, const octomap::OcTree& expected)
{
  const std::vector<std::int8_t> binary = streamBytes(expected, true), full = streamBytes(expected, false);
  ASSERT_FALSE(binary.empty());
  for (int threads : { 1, 2 })
  {
    SCOPED_TRACE(std::to_string(threads) + " threads");
    const OctomapPayload payload = serializeOctomap(grid, true, true, threads);
    EXPECT_EQ(payload.resolution, grid.spec().grid_size);
    EXPECT_EQ(payload.node_count, expected.size());
    EXPECT_EQ(payload.node_count, expected.calcNumNodes());
    // Counted as the grid is read: every cell, also two cells sharing a key at the half-cell shift.
    EXPECT_EQ(payload.occupied_cells, std::uint64_t(std::count_if(grid.cells().begin(), grid.cells().end(),
                                                                  [](std::uint8_t v) { return v != 0; })));
    EXPECT_TRUE(payload.binary == binary) << firstDifference(payload.binary, binary);
    EXPECT_TRUE(payload.full == full) << firstDifference(payload.full, full);
  }
}

}  // namespace

TEST(OctomapConversion, LatticeAlignment)
{
  EXPECT_TRUE(isLatticeAligned(makeSpec(0, 0, 0, 0.05, 1, 1, 1, 0)));
  EXPECT_TRUE(isLatticeAligned(makeSpec(-1.55, 2.05, 0.3, 0.05, 1, 1, 1, 0)));  // -31, 41, 6 cells
  EXPECT_TRUE(isLatticeAligned(makeSpec(3.0 + 1e-12, -2.0, 1.0, 1.0, 1, 1, 1, 0)));
  EXPECT_FALSE(isLatticeAligned(makeSpec(0.074, 0, 0, 0.2, 1, 1, 1, 0)));  // 0.37 g
  EXPECT_FALSE(isLatticeAligned(makeSpec(0, 0.025, 0, 0.05, 1, 1, 1, 0)));
  EXPECT_FALSE(isLatticeAligned(makeSpec(0, 0, -0.01, 0.05, 1, 1, 1, 0)));
  EXPECT_FALSE(isLatticeAligned(makeSpec(3.0 + 1e-6, 0, 0, 1.0, 1, 1, 1, 0)));
}

TEST(OctomapConversion, TwoByTwoByTwoMixed)
{
  DenseGrid grid(makeSpec(0, 0, 0, 1.0, 2, 2, 2, 0));
  grid.set(1, 0, 1, 1);
  const auto tree = toOcTree(grid);
  ASSERT_NE(tree, nullptr);
  EXPECT_EQ(tree->getResolution(), 1.0);
  // Keys 32768..32769 on each axis share one depth-15 parent: the root-to-parent chain is 16 nodes,
  // and the mixed parent keeps its 8 leaves.
  EXPECT_EQ(tree->size(), 24u);
  EXPECT_EQ(tree->calcNumNodes(), 24u);
  EXPECT_EQ(tree->getNumLeafNodes(), 8u);
  forEachCell(grid.spec(),
              [&](int i, int j, int k)
              {
                const octomap::OcTreeNode* node = tree->search(octomap::OcTreeKey(32768 + i, 32768 + j, 32768 + k));
                ASSERT_NE(node, nullptr);
                const bool occupied = i == 1 && j == 0 && k == 1;
                EXPECT_EQ(node->getLogOdds(),
                          occupied ? tree->getClampingThresMaxLog() : tree->getClampingThresMinLog());
              });
  // Inner nodes hold the maximum of their children: all occupied here.
  for (auto it = tree->begin_tree(); it != tree->end_tree(); ++it)
  {
    if (!it.isLeaf())
    {
      EXPECT_EQ(it->getLogOdds(), tree->getClampingThresMaxLog()) << "depth " << it.getDepth();
    }
  }
  double x, y, z;
  tree->getMetricMin(x, y, z);
  EXPECT_DOUBLE_EQ(x, 0.0);
  EXPECT_DOUBLE_EQ(y, 0.0);
  EXPECT_DOUBLE_EQ(z, 0.0);
  tree->getMetricMax(x, y, z);
  EXPECT_DOUBLE_EQ(x, 2.0);
  EXPECT_DOUBLE_EQ(y, 2.0);
  EXPECT_DOUBLE_EQ(z, 2.0);
  expectCellsMatch(*tree, grid);
  expectSameTree(*tree, *updateNodeTree(grid));
  expectSettled(*tree);
}

TEST(OctomapConversion, TwoByTwoByTwoUniformIsOneLeaf)
{
  for (std::uint8_t value : { 0, 1 })
  {
    DenseGrid grid(makeSpec(0, 0, 0, 1.0, 2, 2, 2, 0));
    std::fill(grid.cells().begin(), grid.cells().end(), value);
    const auto tree = toOcTree(grid);
    EXPECT_EQ(tree->size(), 16u);  // depths 0..15, the depth-15 node pruned to a leaf
    EXPECT_EQ(tree->calcNumNodes(), 16u);
    ASSERT_EQ(tree->getNumLeafNodes(), 1u);
    const auto leaf = tree->begin_leafs();
    EXPECT_EQ(leaf.getDepth(), 15u);
    EXPECT_DOUBLE_EQ(leaf.getSize(), 2.0);
    EXPECT_DOUBLE_EQ(leaf.getX(), 1.0);
    EXPECT_DOUBLE_EQ(leaf.getY(), 1.0);
    EXPECT_DOUBLE_EQ(leaf.getZ(), 1.0);
    EXPECT_EQ(leaf->getLogOdds(), value ? tree->getClampingThresMaxLog() : tree->getClampingThresMinLog());
    expectCellsMatch(*tree, grid);
    expectSameTree(*tree, *updateNodeTree(grid));
  }
}

TEST(OctomapConversion, NegativeOriginWithLowerLayers)
{
  // 3 x 5 x (1 above + 1 below), g = 0.5, origin (-1, -2.5, 0.5): centre (i,j,k) is
  // (-0.75 + 0.5 i, -2.25 + 0.5 j, 0.25 + 0.5 k), i.e. keys (32766 + i, 32763 + j, 32768 + k).
  const GridSpec spec = makeSpec(-1.0, -2.5, 0.5, 0.5, 3, 5, 1, 1);
  DenseGrid grid(spec);
  grid.set(0, 0, 0, 1);
  grid.set(2, 4, 1, 1);
  grid.set(1, 2, 0, 1);
  grid.set(1, 2, 1, 1);
  const auto tree = toOcTree(grid);
  forEachCell(spec,
              [&](int i, int j, int k)
              {
                const octomap::OcTreeKey key(32766 + i, 32763 + j, 32768 + k);
                const octomap::OcTreeNode* node = tree->search(key);
                ASSERT_NE(node, nullptr);
                EXPECT_EQ(tree->isNodeOccupied(node), grid.occupied(i, j, k));
                const octomap::point3d leaf_centre = tree->keyToCoord(key);
                EXPECT_NEAR(leaf_centre.x(), -0.75 + 0.5 * i, 1e-6);
                EXPECT_NEAR(leaf_centre.y(), -2.25 + 0.5 * j, 1e-6);
                EXPECT_NEAR(leaf_centre.z(), 0.25 + 0.5 * k, 1e-6);
              });
  double x, y, z;
  tree->getMetricMin(x, y, z);
  EXPECT_DOUBLE_EQ(x, -1.0);
  EXPECT_DOUBLE_EQ(y, -2.5);
  EXPECT_DOUBLE_EQ(z, 0.0);
  tree->getMetricMax(x, y, z);
  EXPECT_DOUBLE_EQ(x, 0.5);
  EXPECT_DOUBLE_EQ(y, 0.0);
  EXPECT_DOUBLE_EQ(z, 1.0);
  // Only the grid's cells are known.
  EXPECT_EQ(tree->getNumLeafNodes() > 0, true);
  std::size_t covered_cells = 0;
  for (auto it = tree->begin_leafs(); it != tree->end_leafs(); ++it)
  {
    covered_cells += std::size_t(1) << (3 * (16 - it.getDepth()));
  }
  EXPECT_EQ(covered_cells, 30u);
  expectCellsMatch(*tree, grid);
  expectSameTree(*tree, *updateNodeTree(grid));
  expectSettled(*tree);
}

TEST(OctomapConversion, OffLatticeOriginShiftsLeaves)
{
  // g = 0.2, origin 0.37 g = 0.074 past the lattice: centre x = 0.174 + 0.2 i (key 32768 + i),
  // y = -0.426 + 0.2 j (key 32765 + j), z = -0.426 + 0.2 k (key 32765 + k); each leaf's centre lies
  // 0.074 below the cell centre on every axis.
  const double g = 0.2, shift = 0.37 * g;
  const GridSpec spec = makeSpec(shift, -3 * g + shift, -2 * g + shift, g, 4, 3, 2, 1);
  ASSERT_FALSE(isLatticeAligned(spec));
  DenseGrid grid(spec);
  grid.set(3, 2, 2, 1);
  grid.set(0, 1, 0, 1);
  grid.set(1, 1, 1, 1);
  const auto tree = toOcTree(grid);
  forEachCell(spec,
              [&](int i, int j, int k)
              {
                const octomap::OcTreeKey key(32768 + i, 32765 + j, 32765 + k);
                const Eigen::Vector3d c = cellCenter(spec, i, j, k);
                const octomap::OcTreeNode* node = tree->search(key);
                ASSERT_NE(node, nullptr);
                EXPECT_EQ(node, tree->search(c.x(), c.y(), c.z()));
                EXPECT_EQ(tree->isNodeOccupied(node), grid.occupied(i, j, k));
                const octomap::point3d leaf_centre = tree->keyToCoord(key);
                EXPECT_NEAR(leaf_centre.x(), 0.174 + 0.2 * i - shift, 1e-6);
                EXPECT_NEAR(leaf_centre.y(), -0.426 + 0.2 * j - shift, 1e-6);
                EXPECT_NEAR(leaf_centre.z(), -0.426 + 0.2 * k - shift, 1e-6);
              });
  expectCellsMatch(*tree, grid);
  expectSameTree(*tree, *updateNodeTree(grid));
  expectSettled(*tree);
}

TEST(OctomapConversion, UniformCubeAcrossTheRootPrunesToEightLeaves)
{
  // 16^3 cells spanning [-0.8, 0.8]^3 (8 layers below origin_z = 0), g = 0.1: keys 32760..32775
  // straddle the root's split at 32768, so each root octant holds one uniform 8^3 cube: a chain of
  // depths 1..13 under the root, 8 times.
  for (std::uint8_t value : { 0, 1 })
  {
    DenseGrid grid(makeSpec(-0.8, -0.8, 0.0, 0.1, 16, 16, 8, 8));
    std::fill(grid.cells().begin(), grid.cells().end(), value);
    const auto tree = toOcTree(grid);
    EXPECT_EQ(tree->size(), 1u + 8u * 13u);
    EXPECT_EQ(tree->calcNumNodes(), 1u + 8u * 13u);
    EXPECT_EQ(tree->getNumLeafNodes(), 8u);
    for (auto it = tree->begin_leafs(); it != tree->end_leafs(); ++it)
    {
      EXPECT_EQ(it.getDepth(), 13u);
      EXPECT_NEAR(it.getSize(), 0.8, 1e-9);
      EXPECT_NEAR(std::abs(it.getX()), 0.4, 1e-6);
      EXPECT_EQ(it->getLogOdds(), value ? tree->getClampingThresMaxLog() : tree->getClampingThresMinLog());
    }
    expectCellsMatch(*tree, grid);
    expectSameTree(*tree, *updateNodeTree(grid));
  }
}

TEST(OctomapConversion, AlignedUniformCubeIsOneLeaf)
{
  DenseGrid grid(makeSpec(0, 0, 0, 0.1, 16, 16, 16, 0));
  const auto tree = toOcTree(grid);
  EXPECT_EQ(tree->size(), 13u);  // depths 0..12; the 16^3 cube is one depth-12 leaf
  ASSERT_EQ(tree->getNumLeafNodes(), 1u);
  EXPECT_EQ(tree->begin_leafs().getDepth(), 12u);
  EXPECT_FALSE(tree->isNodeOccupied(*tree->begin_leafs()));
  expectSameTree(*tree, *updateNodeTree(grid));
}

TEST(OctomapConversion, RandomGridEqualsPerCellReference)
{
  for (const GridSpec& spec :
       { makeSpec(-1.55, 2.05, 0.3, 0.05, 64, 48, 15, 5),
         makeSpec(-1.55 + 0.37 * 0.05, 2.05 - 0.37 * 0.05, 0.3 + 0.11 * 0.05, 0.05, 64, 48, 15, 5),
         makeSpec(0.0, 0.0, 0.0, 0.3, 33, 31, 1, 0) })
  {
    for (unsigned seed : { 1u, 2u })
    {
      SCOPED_TRACE(spec.toString() + " seed " + std::to_string(seed));
      const DenseGrid grid = randomGrid(spec, seed);
      const auto tree = toOcTree(grid);
      expectCellsMatch(*tree, grid);
      expectSameTree(*tree, *updateNodeTree(grid));
      expectSettled(*tree);
    }
  }
}

TEST(OctomapConversion, HalfCellShiftMergesCellsSharingALeaf)
{
  // Origins half a cell off the lattice put every centre on a leaf border, where coordToKey's floor
  // rounding sends some neighbours to one leaf and skips the next. The tree must still hold, for each
  // centre, the leaf coordToKey names: occupied if any cell rounding to it is occupied.
  const GridSpec spec = makeSpec(-19.975, -19.925, 0.025, 0.05, 60, 40, 6, 4);
  const DenseGrid grid = randomGrid(spec, 3);
  const auto tree = toOcTree(grid);

  octomap::OcTree lattice(spec.grid_size);
  std::unordered_map<octomap::OcTreeKey, bool, octomap::OcTreeKey::KeyHash> leaf_occupied;
  std::size_t cells = 0;
  forEachCell(spec,
              [&](int i, int j, int k)
              {
                const Eigen::Vector3d c = cellCenter(spec, i, j, k);
                const octomap::OcTreeKey key = lattice.coordToKey(c.x(), c.y(), c.z());
                leaf_occupied[key] = leaf_occupied[key] || grid.occupied(i, j, k);
                ++cells;
              });
  ASSERT_LT(leaf_occupied.size(), cells) << "no two centres share a leaf: the test lost its purpose";

  forEachCell(spec,
              [&](int i, int j, int k)
              {
                const Eigen::Vector3d c = cellCenter(spec, i, j, k);
                const octomap::OcTreeNode* node = tree->search(c.x(), c.y(), c.z());
                ASSERT_NE(node, nullptr) << "cell " << i << " " << j << " " << k;
                EXPECT_EQ(tree->isNodeOccupied(node), leaf_occupied.at(lattice.coordToKey(c.x(), c.y(), c.z())));
              });
  std::size_t covered_leaves = 0;
  for (auto it = tree->begin_leafs(); it != tree->end_leafs(); ++it)
  {
    covered_leaves += std::size_t(1) << (3 * (16 - it.getDepth()));
  }
  EXPECT_EQ(covered_leaves, leaf_occupied.size());  // skipped keys stay unknown

  expectSameTree(*tree, *leafwiseTree(grid));
  expectSettled(*tree);
}

TEST(OctomapConversion, NonBinaryCellValuesCountAsOccupied)
{
  DenseGrid grid(makeSpec(0, 0, 0, 1.0, 2, 2, 2, 0));
  std::fill(grid.cells().begin(), grid.cells().end(), 7);
  const auto tree = toOcTree(grid);
  EXPECT_EQ(tree->size(), 16u);
  EXPECT_TRUE(tree->isNodeOccupied(*tree->begin_leafs()));
}

TEST(OctomapConversion, StreamRoundTrips)
{
  const DenseGrid grid = randomGrid(makeSpec(-1.55, 2.05, 0.3, 0.05, 64, 48, 15, 5), 7);
  const auto tree = toOcTree(grid);
  {
    std::stringstream stream;
    ASSERT_TRUE(tree->writeBinaryConst(stream));
    octomap::OcTree read(0.05);
    ASSERT_TRUE(read.readBinary(stream));
    expectSameTree(read, *tree);
  }
  {
    // writeBinary() converts to maximum likelihood and prunes first: values already at the clamping
    // bounds and a pruned tree stay unchanged.
    octomap::OcTree copy(*tree);
    std::stringstream stream;
    ASSERT_TRUE(copy.writeBinary(stream));
    expectSameTree(copy, *tree);
    octomap::OcTree read(0.05);
    ASSERT_TRUE(read.readBinary(stream));
    expectSameTree(read, *tree);
  }
  {
    std::stringstream stream;
    ASSERT_TRUE(tree->write(stream));
    std::unique_ptr<octomap::AbstractOcTree> read(octomap::AbstractOcTree::read(stream));
    ASSERT_NE(read, nullptr);
    const auto* read_tree = dynamic_cast<const octomap::OcTree*>(read.get());
    ASSERT_NE(read_tree, nullptr);
    expectSameTree(*read_tree, *tree);
  }
}

TEST(OctomapConversion, RejectsBadGrids)
{
  DenseGrid grid(makeSpec(0, 0, 0, 1.0, 2, 2, 2, 0));
  grid.cells().pop_back();
  EXPECT_THROW(toOcTree(grid), GridSpecError);
  // Cell centre x = 4.05 m is beyond OctoMap's range of 32768 * 1e-4 m.
  EXPECT_THROW(toOcTree(DenseGrid(makeSpec(4.0, 0, 0, 1e-4, 1, 1, 1, 0))), GridSpecError);
}

// ------------------------------------------------------------------ serializeOctomap

namespace
{
/// 5 bytes of writeData(): the float log-odds in native order, then the child mask.
void appendFullNode(std::vector<std::int8_t>& out, float log_odds, std::uint8_t mask)
{
  std::int8_t bytes[sizeof(float)];
  std::memcpy(bytes, &log_odds, sizeof(float));
  out.insert(out.end(), bytes, bytes + sizeof(float));
  out.push_back(std::int8_t(mask));
}
}  // namespace

TEST(SerializeOctomap, TwoByTwoByTwoMixedByHand)
{
  // g = 1 at the origin: cells have keys 32768 + (i, j, k). Below the root (whose child 7 holds keys
  // >= 32768 on every axis) the chain runs through child 0 at depths 1..14 to the depth-15 node of
  // the 8 cells; cell (1, 0, 1) is child 1 + 4 = 5. Binary, 2 bits per child (01 free, 10 occupied,
  // 11 inner): root 00 C0, 14 x 03 00, then 55 (children 0-3 free) and 59 (4, 6, 7 free, 5 occupied).
  DenseGrid grid(makeSpec(0, 0, 0, 1.0, 2, 2, 2, 0));
  grid.set(1, 0, 1, 1);
  std::vector<std::int8_t> binary = { 0x00, std::int8_t(0xC0) };
  for (int depth = 1; depth <= 14; ++depth)
  {
    binary.insert(binary.end(), { 0x03, 0x00 });
  }
  binary.insert(binary.end(), { 0x55, 0x59 });

  const octomap::OcTree defaults(1.0);
  const float occupied = defaults.getClampingThresMaxLog(), free = defaults.getClampingThresMinLog();
  std::vector<std::int8_t> full;
  appendFullNode(full, occupied, 0x80);  // inner nodes hold the maximum of their children
  for (int depth = 1; depth <= 14; ++depth)
  {
    appendFullNode(full, occupied, 0x01);
  }
  appendFullNode(full, occupied, 0xFF);
  for (unsigned child = 0; child < 8; ++child)
  {
    appendFullNode(full, child == 5 ? occupied : free, 0x00);
  }

  const OctomapPayload payload = serializeOctomap(grid);
  EXPECT_EQ(payload.resolution, 1.0);
  EXPECT_EQ(payload.node_count, 24u);
  EXPECT_TRUE(payload.binary == binary) << firstDifference(payload.binary, binary);
  EXPECT_TRUE(payload.full == full) << firstDifference(payload.full, full);
  expectPayloadOf(grid, *updateNodeTree(grid));
}

TEST(SerializeOctomap, UniformTwoByTwoByTwoByHand)
{
  // The 8 alike cells are one depth-15 leaf: child 0 of the depth-14 node; 15 inner nodes, 16 nodes.
  for (std::uint8_t value : { 0, 1 })
  {
    DenseGrid grid(makeSpec(0, 0, 0, 1.0, 2, 2, 2, 0));
    std::fill(grid.cells().begin(), grid.cells().end(), value);
    std::vector<std::int8_t> binary = { 0x00, std::int8_t(0xC0) };
    for (int depth = 1; depth <= 13; ++depth)
    {
      binary.insert(binary.end(), { 0x03, 0x00 });
    }
    binary.insert(binary.end(), { std::int8_t(value ? 0x02 : 0x01), 0x00 });

    const octomap::OcTree defaults(1.0);
    const float leaf = value ? defaults.getClampingThresMaxLog() : defaults.getClampingThresMinLog();
    std::vector<std::int8_t> full;
    appendFullNode(full, leaf, 0x80);
    for (int depth = 1; depth <= 14; ++depth)
    {
      appendFullNode(full, leaf, 0x01);
    }
    appendFullNode(full, leaf, 0x00);

    const OctomapPayload payload = serializeOctomap(grid, true, true, 1);
    EXPECT_EQ(payload.node_count, 16u);
    EXPECT_TRUE(payload.binary == binary) << firstDifference(payload.binary, binary);
    EXPECT_TRUE(payload.full == full) << firstDifference(payload.full, full);
  }
}

TEST(SerializeOctomap, RandomGridsEqualThePerCellTreesBytes)
{
  // Odd and even first keys per axis, on and off the lattice, layers below origin_z, thin slabs.
  const double g = 0.05;
  for (const GridSpec& spec :
       { makeSpec(-1.55, 2.05, 0.3, g, 64, 48, 15, 5), makeSpec(0.0, 0.0, 0.0, g, 37, 29, 9, 0),
         makeSpec(-1.55 + 0.37 * g, 2.05 - 0.61 * g, 0.3 + 0.23 * g, g, 64, 48, 15, 5),
         makeSpec(0.37 * g, -0.61 * g, 0.77 * g, g, 50, 3, 1, 2), makeSpec(-0.8, -0.8, 0.0, 0.1, 16, 16, 8, 8),
         makeSpec(0.0, 0.0, 0.0, 0.3, 33, 31, 1, 0), makeSpec(5.0, -7.0, -1.0, 1.0, 1, 1, 1, 0) })
  {
    for (unsigned seed : { 1u, 2u, 3u })
    {
      SCOPED_TRACE(spec.toString() + " seed " + std::to_string(seed));
      const DenseGrid grid = randomGrid(spec, seed);
      expectPayloadOf(grid, *updateNodeTree(grid));
    }
  }
}

TEST(SerializeOctomap, UniformAndPatternedGrids)
{
  const std::vector<GridSpec> specs = {
    makeSpec(0, 0, 0, 0.1, 16, 16, 16, 0),              // one aligned 16^3 leaf
    makeSpec(-0.8, -0.8, 0.0, 0.1, 16, 16, 8, 8),       // across the root's split
    makeSpec(0.037, 0.061, -0.077, 0.1, 21, 18, 5, 6),  // off the lattice
    makeSpec(0.1, 0.0, 0.0, 0.1, 1, 1, 40, 0),          // one column
  };
  for (const GridSpec& spec : specs)
  {
    for (int pattern = 0; pattern < 4; ++pattern)
    {
      SCOPED_TRACE(spec.toString() + " pattern " + std::to_string(pattern));
      DenseGrid grid(spec);
      forEachCell(spec,
                  [&](int i, int j, int k)
                  {
                    // All free, all occupied, a checkerboard (no two neighbours alike: every block is mixed), and
                    // occupied layers alternating in pairs.
                    const int values[4] = { 0, 1, (i + j + k) % 2, (k / 2) % 2 };
                    grid.set(i, j, k, std::uint8_t(values[pattern]));
                  });
      expectPayloadOf(grid, *updateNodeTree(grid));
    }
  }
}

TEST(SerializeOctomap, AnyNonZeroCellIsOccupied)
{
  DenseGrid grid = randomGrid(makeSpec(-1.55, 2.05, 0.3, 0.05, 64, 48, 15, 5), 6);
  DenseGrid binary = grid;
  std::mt19937 rng(8);
  std::uniform_int_distribution<int> value(1, 255);
  for (std::uint8_t& cell : grid.cells())
  {
    cell = cell ? std::uint8_t(value(rng)) : 0;
  }
  expectPayloadOf(grid, *updateNodeTree(binary));
}

TEST(SerializeOctomap, LargeGridOnBothThreads)
{
  // Large enough for the threaded pyramid levels and concurrent payloads (600k cells).
  const double g = 0.05;
  const DenseGrid grid = randomGrid(makeSpec(-2.0 + 0.37 * g, 1.0 + 0.61 * g, 0.23 * g, g, 100, 100, 50, 10), 11);
  const auto tree = updateNodeTree(grid);
  ASSERT_GT(tree->size(), 100000u);
  expectPayloadOf(grid, *tree);
}

TEST(SerializeOctomap, GridsAcrossTilesOnAnyThreadCount)
{
  // The tree is reduced and written per tile of 64^3 keys: grids of several tiles along each axis,
  // ending part-way into a tile and starting on an odd key, on and off the lattice and half a cell
  // off it, on 1, 2 and 3 threads (expectPayloadOf checks 1 and 2).
  const double g = 0.05;
  const GridSpec specs[] = {
    makeSpec(-3.2 + 0.37 * g, 0.61 * g, 0.23 * g, g, 131, 70, 9, 0),  // three tiles along x
    makeSpec(0.05, -3.25, -3.0, g, 9, 66, 70, 60),                    // odd first keys, tiles along y and z
    makeSpec(-3.2 + 0.5 * g, 0.5 * g, -0.5 * g, g, 140, 5, 35, 35),   // half a cell off: shared and skipped keys
  };
  for (const GridSpec& spec : specs)
  {
    SCOPED_TRACE(spec.toString());
    const DenseGrid grid = randomGrid(spec, 21);
    const auto expected = leafwiseTree(grid);  // the per-cell tree, with shared keys occupied if any cell is
    expectPayloadOf(grid, *expected);
    const OctomapPayload three = serializeOctomap(grid, true, true, 3);
    EXPECT_TRUE(three.binary == streamBytes(*expected, true));
    EXPECT_TRUE(three.full == streamBytes(*expected, false));
  }
}

TEST(SerializeOctomap, UniformTilesPruneAboveTheTileLevel)
{
  // 128 x 64 x 64 cells on the lattice: keys from 32768, two tiles of 64^3 keys side by side under
  // one depth-9 node (its other six children outside the grid), a chain of 8 nodes up to the root:
  // 1 + 8 + 1 + 2 = 12 nodes when the cells are alike. With cell (100, 40, 5) alone occupied, its
  // ancestors at depths 11..15 each hold 8 children and the depth-15 one its 8 cells: 48 more.
  DenseGrid grid(makeSpec(0, 0, 0, 0.1, 128, 64, 64, 0));
  grid.set(100, 40, 5, 1);
  const auto expected = updateNodeTree(grid);
  EXPECT_EQ(expected->size(), 60u);
  expectPayloadOf(grid, *expected);
  for (const std::uint8_t value : { 0, 1 })
  {
    std::fill(grid.cells().begin(), grid.cells().end(), value);
    const auto uniform = updateNodeTree(grid);
    EXPECT_EQ(uniform->size(), 12u);
    expectPayloadOf(grid, *uniform);
  }
}

TEST(SerializeOctomap, FreeSpaceAndSolidSlabsAcrossTiles)
{
  // Rows of level-2 blocks over uniform free or occupied cells take a shortcut when the tile lies
  // inside the grid along x: grids several tiles long, mostly free, with a solid slab spanning
  // whole tiles, a wall across it and single cells, cut part-way through tiles in y and z; on
  // the lattice, off it and half a cell off it.
  const double g = 0.05;
  const GridSpec specs[] = {
    makeSpec(-3.2, 0.0, 0.0, g, 192, 70, 40, 0),
    makeSpec(-3.2 + 0.37 * g, 0.61 * g, 0.23 * g, g, 150, 70, 36, 5),
    makeSpec(-3.2 + 0.5 * g, 0.5 * g, -0.5 * g, g, 150, 40, 20, 20),
  };
  for (const GridSpec& spec : specs)
  {
    SCOPED_TRACE(spec.toString());
    DenseGrid grid(spec);
    forEachCell(spec,
                [&](int i, int j, int k)
                {
                  const bool slab = k >= 2 && k < 12 && j >= 3;  // solid, across every tile along x
                  const bool wall = i == 70 && k >= 12;          // a one-cell wall standing on it
                  const bool speck = (i * 7 + j * 13 + k * 29) % 997 == 0;
                  grid.set(i, j, k, std::uint8_t(slab || wall || speck));
                });
    expectPayloadOf(grid, *leafwiseTree(grid));
  }
}

TEST(SerializeOctomap, HalfCellShiftEqualsTheLeafwiseTree)
{
  const GridSpec spec = makeSpec(-19.975, -19.925, 0.025, 0.05, 60, 40, 6, 4);
  for (unsigned seed : { 3u, 4u })
  {
    const DenseGrid grid = randomGrid(spec, seed);
    expectPayloadOf(grid, *leafwiseTree(grid));
  }
}

TEST(SerializeOctomap, EitherPayloadAlone)
{
  const DenseGrid grid = randomGrid(makeSpec(-1.55, 2.05, 0.3, 0.05, 64, 48, 15, 5), 5);
  const auto tree = updateNodeTree(grid);
  const OctomapPayload binary_only = serializeOctomap(grid, true, false, 2);
  EXPECT_EQ(binary_only.node_count, tree->size());
  EXPECT_TRUE(binary_only.binary == streamBytes(*tree, true));
  EXPECT_TRUE(binary_only.full.empty());
  const OctomapPayload full_only = serializeOctomap(grid, false, true, 2);
  EXPECT_EQ(full_only.node_count, tree->size());
  EXPECT_TRUE(full_only.binary.empty());
  EXPECT_TRUE(full_only.full == streamBytes(*tree, false));
}

TEST(SerializeOctomap, PayloadsReadBackAsTheTree)
{
  // The bytes are what OctoMap reads: readBinaryData() and readData() on a tree of the same resolution.
  const DenseGrid grid = randomGrid(makeSpec(-1.55 + 0.37 * 0.05, 2.05, 0.3, 0.05, 64, 48, 15, 5), 9);
  const OctomapPayload payload = serializeOctomap(grid);
  const auto expected = updateNodeTree(grid);
  {
    std::stringstream stream(std::string(payload.binary.begin(), payload.binary.end()));
    octomap::OcTree read(0.05);
    ASSERT_TRUE(read.readBinaryData(stream));
    expectSameTree(read, *expected);
  }
  {
    std::stringstream stream(std::string(payload.full.begin(), payload.full.end()));
    octomap::OcTree read(0.05);
    read.readData(stream);
    ASSERT_TRUE(stream.good());
    expectSameTree(read, *expected);
  }
}

TEST(SerializeOctomap, RejectsBadGrids)
{
  DenseGrid grid(makeSpec(0, 0, 0, 1.0, 2, 2, 2, 0));
  grid.cells().pop_back();
  EXPECT_THROW(serializeOctomap(grid), GridSpecError);
  try
  {
    serializeOctomap(DenseGrid(makeSpec(4.0, 0, 0, 1e-4, 1, 1, 1, 0)));
    FAIL() << "no exception";
  }
  catch (const GridSpecError& e)
  {
    EXPECT_NE(std::string(e.what()).find("origin_x = 4"), std::string::npos) << e.what();
  }
}

}  // namespace map_builder::core
