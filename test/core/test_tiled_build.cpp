#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "map_builder/build/map_building.h"
#include "map_builder/build/tiled_build.h"
#include "map_builder/io/map_files.h"
#include "map_builder/octomap/occupied_cubes.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/octomap/octree_stream.h"
#include "map_builder/util/errors.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
using test::boxMesh;
using test::leafwiseTree;
using test::makeSpec;
using test::readBytes;
using test::streamBytes;
using test::TempDir;

/// Boxes, slanted and thin triangles, and a tilted slab across the whole scene, so that tiles cut
/// through geometry everywhere; inside [0, 3.2] x [0, 2.6] x [-0.5, 1.2].
TriangleMesh tileScene()
{
  TriangleMesh mesh;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> x(0.0, 3.0), y(0.0, 2.4), z(-0.5, 1.0), size(0.05, 0.7);
  for (int b = 0; b < 14; ++b)
  {
    const Eigen::Vector3d lo(x(rng), y(rng), z(rng));
    mesh.append(boxMesh(lo, lo + Eigen::Vector3d(size(rng), size(rng), size(rng))));
  }
  for (int t = 0; t < 25; ++t)
    mesh.triangles.push_back({ Eigen::Vector3d(x(rng), y(rng), z(rng)), Eigen::Vector3d(x(rng), y(rng), z(rng)),
                               Eigen::Vector3d(x(rng), y(rng), z(rng)) });
  // A gently sloped ground over everything: two triangles that every column of tiles meets.
  const Eigen::Vector3d a(-0.2, -0.2, -0.3), b(3.4, -0.2, -0.1), c(3.4, 2.8, 0.1), d(-0.2, 2.8, -0.1);
  mesh.triangles.push_back({ a, b, c });
  mesh.triangles.push_back({ a, c, d });
  return mesh;
}

BuildOptions withThreads(int threads, std::uint64_t max_dense_cells = DEFAULT_MAX_DENSE_CELLS)
{
  BuildOptions options;
  options.voxelize.threads = threads;
  options.max_dense_cells = max_dense_cells;
  return options;
}

/// The tiled build's maps are the dense build's, byte for byte.
void expectSameMaps(const BuiltMaps& tiled, const BuiltMaps& dense)
{
  ASSERT_TRUE(tiled.tiled);
  ASSERT_FALSE(dense.tiled);
  EXPECT_EQ(tiled.gridSpec(), dense.gridSpec());
  EXPECT_TRUE(tiled.grid.cells().empty());
  EXPECT_EQ(tiled.occupied_3d, dense.occupied_3d);
  EXPECT_EQ(tiled.occupied_2d, dense.occupied_2d);
  EXPECT_TRUE(tiled.map2d == dense.map2d);
  EXPECT_EQ(tiled.octomap.resolution, dense.octomap.resolution);
  EXPECT_EQ(tiled.octomap.node_count, dense.octomap.node_count);
  EXPECT_TRUE(tiled.octomap.binary == dense.octomap.binary);
  EXPECT_TRUE(tiled.octomap.full == dense.octomap.full);
}

/// Grids over tileScene(): on and off the lattice, half a cell off it (cells sharing keys),
/// layers below origin_z, odd sizes, negative origins.
std::vector<GridSpec> tileSpecs()
{
  const double g = 0.05;
  return {
    makeSpec(-0.3, -0.3, 0.0, g, 72, 62, 26, 12),                             // on the lattice
    makeSpec(-0.3 + 0.37 * g, -0.3 + 0.61 * g, 0.23 * g, g, 71, 61, 25, 13),  // generic position
    makeSpec(-0.3 + 0.5 * g, -0.3 - 0.5 * g, 0.5 * g, g, 67, 59, 24, 11),     // half a cell off
    makeSpec(-0.33, -0.29, -0.51, 0.07, 51, 41, 27, 0),                       // odd sizes, below 0
  };
}
}  // namespace

TEST(TilePlan, TilesAreKeyCubesByHand)
{
  // g = 1, origin 0: cell centres i + 0.5 have keys 32768 + i. Level-4 tiles (16 keys) along x:
  // cubes 2048..2054 cover keys 32768..32867, so tiles start at cells 0, 16, ..., 96 and the last
  // holds 4 cells; y (20 cells) gives 16 + 4, z (3 cells) one tile of 3.
  const TilePlan plan = planTiles(makeSpec(0, 0, 0, 1.0, 100, 20, 3, 0), 16 * 16 * 3);
  EXPECT_EQ(plan.level, 4u);
  EXPECT_EQ(plan.first_cube, (std::array<int, 3>{ 2048, 2048, 2048 }));
  EXPECT_EQ(plan.cell_begin[0], (std::vector<int>{ 0, 16, 32, 48, 64, 80, 96, 100 }));
  EXPECT_EQ(plan.cell_begin[1], (std::vector<int>{ 0, 16, 20 }));
  EXPECT_EQ(plan.cell_begin[2], (std::vector<int>{ 0, 3 }));
  EXPECT_EQ(plan.tileCount(), 14u);
  EXPECT_EQ(plan.largestTileCells(), 16u * 16u * 3u);

  // Origin 0.37 g - 3 g: centres (i - 2.13) g, keys 32765 + i. Level-3 cubes (8 keys): cube 4095
  // holds keys 32765..32767 (cells 0-2), cube 4096 keys 32768..32775 (cells 3-10), and so on.
  const TilePlan shifted = planTiles(makeSpec(-2.63, 0, 0, 1.0, 20, 8, 8, 0), 8 * 8 * 8);
  EXPECT_EQ(shifted.level, 3u);
  EXPECT_EQ(shifted.first_cube[0], 4095);
  EXPECT_EQ(shifted.cell_begin[0], (std::vector<int>{ 0, 3, 11, 19, 20 }));
  EXPECT_EQ(shifted.cell_begin[1], (std::vector<int>{ 0, 8 }));
}

TEST(TilePlan, TilesHoldTheirKeysAndFitTheBudget)
{
  for (const GridSpec& spec : tileSpecs())
  {
    for (const std::uint64_t budget :
         { std::uint64_t(64), std::uint64_t(700), std::uint64_t(5000), std::uint64_t(40000) })
    {
      SCOPED_TRACE(spec.toString() + ", budget " + std::to_string(budget));
      const TilePlan plan = planTiles(spec, budget);
      // Half a cell off the lattice a 4-key cube can hold 5 cells: the smallest tiles then exceed 64.
      if (plan.level > 2)
        EXPECT_LE(plan.largestTileCells(), budget);
      else
        EXPECT_LE(plan.largestTileCells(), 5u * 5u * 5u);
      const octomap::OcTree lattice(spec.grid_size);
      const int counts[3] = { spec.nx(), spec.ny(), spec.nz() };
      for (int a = 0; a < 3; ++a)
      {
        const std::vector<int>& begin = plan.cell_begin[std::size_t(a)];
        ASSERT_GE(begin.size(), 2u);
        EXPECT_EQ(begin.front(), 0);
        EXPECT_EQ(begin.back(), counts[a]);
        for (int t = 0; t < plan.tiles(a); ++t)
        {
          EXPECT_LT(begin[std::size_t(t)], begin[std::size_t(t) + 1]);
          for (int c = begin[std::size_t(t)]; c < begin[std::size_t(t) + 1]; ++c)
          {
            // Every cell's key lies in its tile's cube.
            const Eigen::Vector3d centre = cellCenter(spec, a == 0 ? c : 0, a == 1 ? c : 0, a == 2 ? c : 0);
            EXPECT_EQ(int(lattice.coordToKey(centre[a])) >> plan.level, plan.first_cube[std::size_t(a)] + t)
                << "axis " << a << " cell " << c;
          }
        }
      }
    }
  }
}

TEST(TilePlan, TilesInFlightStayWithinMaxDenseCells)
{
  // One tile per thread is in flight: together at most max_dense_cells cells, and never one over
  // MAX_TILE_CELLS.
  EXPECT_EQ(tileCellBudget(DEFAULT_MAX_DENSE_CELLS, 2), MAX_TILE_CELLS);
  EXPECT_EQ(tileCellBudget(30000, 2), 15000u);
  EXPECT_EQ(tileCellBudget(30000, 3), 10000u);
  EXPECT_EQ(tileCellBudget(30000, 0), 30000u);
  // The terrain of 3000 x 3000 x 300 cells at 0.1 m: tiles of 256 keys a side, 16.7M cells.
  const TilePlan terrain =
      planTiles(makeSpec(-150.03, -150.07, 0.01, 0.1, 3000, 3000, 280, 20), tileCellBudget(DEFAULT_MAX_DENSE_CELLS, 2));
  EXPECT_EQ(terrain.level, 8u);
  EXPECT_LE(terrain.largestTileCells(), MAX_TILE_CELLS);
  for (const GridSpec& spec : tileSpecs())
    for (const std::uint64_t max_dense : { std::uint64_t(2000), std::uint64_t(30000) })
      for (const int threads : { 1, 2, 3 })
      {
        const TilePlan plan = planTiles(spec, tileCellBudget(max_dense, threads));
        EXPECT_LE(plan.largestTileCells() * std::uint64_t(threads), max_dense) << spec.toString();
      }
}

TEST(TiledBuild, EqualsTheDenseBuildByteForByte)
{
  const TriangleMesh mesh = tileScene();
  for (const GridSpec& spec : tileSpecs())
  {
    const BuiltMaps dense = buildMaps(mesh, spec, withThreads(2));
    ASSERT_FALSE(dense.tiled);
    ASSERT_GT(dense.occupied_3d, 2000u);
    for (const std::uint64_t max_dense : { std::uint64_t(3000), std::uint64_t(40000), spec.cellCount() - 1 })
    {
      for (const int threads : { 1, 2, 3 })
      {
        SCOPED_TRACE(spec.toString() + ", max_dense_cells " + std::to_string(max_dense) + ", " +
                     std::to_string(threads) + " threads");
        const BuiltMaps tiled = buildMaps(mesh, spec, withThreads(threads, max_dense));
        expectSameMaps(tiled, dense);
      }
    }
  }
}

TEST(TiledBuild, EqualsThePerCellTree)
{
  // The independent definition, not only the dense build: updateNode() per cell of the dense grid.
  const TriangleMesh mesh = tileScene();
  for (const GridSpec& spec : { tileSpecs()[1], tileSpecs()[2] })
  {
    SCOPED_TRACE(spec.toString());
    const BuiltMaps dense = buildMaps(mesh, spec, withThreads(1));
    const BuiltMaps tiled = buildMaps(mesh, spec, withThreads(2, 5000));
    ASSERT_TRUE(tiled.tiled);
    const auto tree = leafwiseTree(dense.grid);
    EXPECT_EQ(tiled.octomap.node_count, tree->size());
    EXPECT_TRUE(tiled.octomap.binary == streamBytes(*tree, true));
    EXPECT_TRUE(tiled.octomap.full == streamBytes(*tree, false));
    // The 2D map: any occupied cell at or above origin_z, from the dense grid.
    const GridSpec& s = dense.grid.spec();
    std::vector<std::uint8_t> expected(std::size_t(s.layerCellCount()), 0);
    for (int k = s.grid_number_z_lo; k < s.nz(); ++k)
      for (int j = 0; j < s.ny(); ++j)
        for (int i = 0; i < s.nx(); ++i)
          expected[std::size_t(i + s.nx() * j)] |= dense.grid.at(i, j, k);
    EXPECT_TRUE(tiled.map2d == expected);
  }
}

TEST(TiledBuild, ProjectionOptionsAcrossTiles)
{
  const TriangleMesh mesh = tileScene();
  const GridSpec spec = tileSpecs()[1];
  struct Heights
  {
    double clearance, max_height;
  };
  // A clearance that drops the sloped ground in part, a max height below the top, both, and a
  // clearance above the top (an empty prism).
  for (const Heights& h : { Heights{ 0.12, 0.0 }, Heights{ 0.0, 0.61 }, Heights{ 0.07, 0.45 }, Heights{ 5.0, 0.0 } })
  {
    SCOPED_TRACE("clearance " + std::to_string(h.clearance) + ", max height " + std::to_string(h.max_height));
    BuildOptions dense_options = withThreads(2);
    dense_options.projection.ground_clearance_m = h.clearance;
    dense_options.projection.max_height_m = h.max_height;
    const BuiltMaps dense = buildMaps(mesh, spec, dense_options);
    BuildOptions tiled_options = dense_options;
    tiled_options.max_dense_cells = 4000;
    const BuiltMaps tiled = buildMaps(mesh, spec, tiled_options);
    expectSameMaps(tiled, dense);
    if (h.clearance < 1.0)
      EXPECT_GT(dense.occupied_2d, 100u);
    else
      EXPECT_EQ(dense.occupied_2d, 0u);
  }
}

TEST(TiledBuild, RefusesInteriorFill)
{
  const TriangleMesh mesh = tileScene();
  const GridSpec spec = tileSpecs()[0];
  BuildOptions options = withThreads(2, 10000);
  options.voxelize.fill_interior = true;
  try
  {
    buildMaps(mesh, spec, options);
    FAIL() << "no exception";
  }
  catch (const GridSpecError& e)
  {
    const std::string message = e.what();
    EXPECT_NE(message.find(std::to_string(spec.cellCount())), std::string::npos) << message;
    EXPECT_NE(message.find("max_dense_cells = 10000"), std::string::npos) << message;
    EXPECT_NE(message.find("fill_interior"), std::string::npos) << message;
  }
  EXPECT_THROW(checkBuild(spec, options), GridSpecError);
  // Exactly max_dense_cells is built dense, interior fill included.
  options.max_dense_cells = spec.cellCount();
  EXPECT_NO_THROW(checkBuild(spec, options));
  EXPECT_FALSE(buildsInTiles(spec, spec.cellCount()));
  EXPECT_TRUE(buildsInTiles(spec, spec.cellCount() - 1));
  const BuiltMaps filled = buildMaps(mesh, spec, options);
  EXPECT_FALSE(filled.tiled);
  // max_cells still comes first.
  options.max_cells = spec.cellCount() - 1;
  options.max_dense_cells = 100;
  EXPECT_THROW(checkBuild(spec, options), GridSpecError);
}

TEST(TiledBuild, ReportsProgressAndCallsOnlyTheOctomapConsumer)
{
  const TriangleMesh mesh = tileScene();
  BuildOptions options = withThreads(2, 3000);
  std::vector<double> seen;
  options.voxelize.progress = [&](double fraction) { seen.push_back(fraction); };
  int grid_calls = 0, octomap_calls = 0;
  OctomapPayload consumed;
  options.grid_consumers.push_back([&](const DenseGrid&) { ++grid_calls; });
  options.octomap_consumer = [&](const OctomapPayload& payload)
  {
    ++octomap_calls;
    consumed = payload;
  };
  const BuiltMaps maps = buildMaps(mesh, tileSpecs()[0], options);
  ASSERT_TRUE(maps.tiled);
  EXPECT_EQ(grid_calls, 0);
  EXPECT_EQ(octomap_calls, 1);
  EXPECT_TRUE(consumed.full == maps.octomap.full);
  EXPECT_TRUE(consumed.binary == maps.octomap.binary);
  ASSERT_GE(seen.size(), 2u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_GT(seen.front(), 0.0);
  EXPECT_EQ(seen.back(), 1.0);
}

TEST(TiledBuild, MapFilesEqualTheDenseOnesWithoutBinvox)
{
  const TriangleMesh mesh = tileScene();
  const GridSpec spec = tileSpecs()[1];
  const BuiltMaps dense = buildMaps(mesh, spec, withThreads(2));
  const BuiltMaps tiled = buildMaps(mesh, spec, withThreads(2, 8000));
  TempDir dir;
  const std::vector<std::string> dense_files = writeAllMapFiles(dir.file("dense"), "scene", dense);
  const std::vector<std::string> tiled_files = writeAllMapFiles(dir.file("tiled"), "scene", tiled);
  ASSERT_EQ(dense_files.size(), 6u);
  ASSERT_EQ(tiled_files.size(), 5u);
  EXPECT_FALSE(std::filesystem::exists(dir.file("tiled/scene.binvox")));
  for (const std::string name : { "scene.pgm", "scene.yaml", "scene.bt", "scene.ot", "scene.png" })
  {
    EXPECT_EQ(std::count(tiled_files.begin(), tiled_files.end(), dir.file("tiled/") + name), 1) << name;
    EXPECT_EQ(readBytes(dir.file("tiled/") + name), readBytes(dir.file("dense/") + name)) << name;
  }
  // OctoMap reads the tiled .bt back as the per-cell tree.
  octomap::OcTree read(0.1);
  ASSERT_TRUE(read.readBinary(dir.file("tiled/scene.bt")));
  EXPECT_TRUE(read == *leafwiseTree(dense.grid));
}

TEST(TiledBuild, BinaryOnlyWithHeadroomAsTheCliAndTheNodeAskForIt)
{
  // The CLI asks for no full payload (it expands the .ot from the binary one), the node for
  // headroom in front of both (its messages are written around them): a tiled build must honour
  // both, and its binary payload must still give the dense build's full stream and markers.
  const TriangleMesh mesh = tileScene();
  const GridSpec spec = tileSpecs()[0];
  const BuiltMaps dense = buildMaps(mesh, spec, withThreads(2));
  BuildOptions options = withThreads(2, 3000);
  options.octomap_full = false;
  options.octomap_headroom.binary = 37;
  const BuiltMaps tiled = buildMaps(mesh, spec, options);
  ASSERT_TRUE(tiled.tiled);
  EXPECT_TRUE(tiled.octomap.full.empty());
  EXPECT_EQ(tiled.octomap.binary.headroom(), 37u);
  EXPECT_TRUE(tiled.octomap.binary == dense.octomap.binary);
  std::vector<std::int8_t> expanded;
  expandFullStream(tiled.octomap, [&](const std::int8_t* data, std::size_t size)
                   { expanded.insert(expanded.end(), data, data + size); });
  EXPECT_TRUE(expanded == dense.octomap.full);

  // Markers merged to a small limit, from either payload: the same cubes.
  const OccupiedCubes from_tiles(tiled.octomap, 500), from_dense(dense.octomap, 500);
  ASSERT_TRUE(from_tiles.merged());
  EXPECT_EQ(from_tiles.count(), from_dense.count());
  EXPECT_LE(from_tiles.count(), 500u);
  std::vector<std::array<int, 4>> a, b;
  from_tiles.forEach([&](unsigned level, int x, int y, int z) { a.push_back({ int(level), x, y, z }); });
  from_dense.forEach([&](unsigned level, int x, int y, int z) { b.push_back({ int(level), x, y, z }); });
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.size(), from_tiles.count());
}

}  // namespace map_builder::core
