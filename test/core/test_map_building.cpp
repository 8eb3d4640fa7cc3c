#include <gtest/gtest.h>

#include "map_builder/build/map_building.h"
#include "map_builder/io/map_files.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"
#include "test_helpers.h"
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace map_builder::core
{
namespace
{
using test::makeSpec;
using test::readBytes;
using test::streamBytes;
using test::TempDir;
using test::updateNodeTree;

/// The closed box [lo, hi] as 12 triangles.
void addBox(TriangleMesh& mesh, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi)
{
  const auto corner = [&](int c)
  { return Eigen::Vector3d((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), (c & 4) ? hi.z() : lo.z()); };
  const int faces[6][4] = {
    { 0, 1, 3, 2 }, { 4, 5, 7, 6 }, { 0, 1, 5, 4 }, { 2, 3, 7, 6 }, { 0, 2, 6, 4 }, { 1, 3, 7, 5 },
  };
  for (const auto& f : faces)
  {
    mesh.triangles.push_back({ corner(f[0]), corner(f[1]), corner(f[2]) });
    mesh.triangles.push_back({ corner(f[0]), corner(f[2]), corner(f[3]) });
  }
}

/// Boxes and loose triangles at fixed pseudo-random places inside [0, 3] x [0, 2.5] x [-0.5, 1].
TriangleMesh scatteredMesh()
{
  TriangleMesh mesh;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> x(0.0, 3.0), y(0.0, 2.5), z(-0.5, 1.0), size(0.05, 0.6);
  for (int b = 0; b < 12; ++b)
  {
    const Eigen::Vector3d lo(x(rng), y(rng), z(rng));
    addBox(mesh, lo, lo + Eigen::Vector3d(size(rng), size(rng), size(rng)));
  }
  for (int t = 0; t < 20; ++t)
  {
    mesh.triangles.push_back({ Eigen::Vector3d(x(rng), y(rng), z(rng)), Eigen::Vector3d(x(rng), y(rng), z(rng)),
                               Eigen::Vector3d(x(rng), y(rng), z(rng)) });
  }
  return mesh;
}

void expectPayloadOfTree(const OctomapPayload& payload, const octomap::OcTree& tree)
{
  EXPECT_EQ(payload.resolution, tree.getResolution());
  EXPECT_EQ(payload.node_count, tree.size());
  EXPECT_TRUE(payload.binary == streamBytes(tree, true));
  EXPECT_TRUE(payload.full == streamBytes(tree, false));
}

BuildOptions withThreads(int threads)
{
  BuildOptions options;
  options.voxelize.threads = threads;
  return options;
}

}  // namespace

TEST(MapBuilding, SquareByHand)
{
  // A square at z = 1.5 over x, y in [0.5, 1.5]; g = 1 at the origin, 3 x 3 x 2 cells. It meets the
  // closed cells i, j in {0, 1} (x = 1 is their shared face) of layer k = 1 only.
  TriangleMesh mesh;
  const Eigen::Vector3d a(0.5, 0.5, 1.5), b(1.5, 0.5, 1.5), c(1.5, 1.5, 1.5), d(0.5, 1.5, 1.5);
  mesh.triangles = { { a, b, c }, { a, c, d } };
  const GridSpec spec = makeSpec(0, 0, 0, 1.0, 3, 3, 2, 0);
  for (int threads : { 1, 2 })
  {
    SCOPED_TRACE(std::to_string(threads) + " threads");
    const BuiltMaps maps = buildMaps(mesh, spec, withThreads(threads));
    ASSERT_EQ(maps.grid.spec(), spec);
    EXPECT_EQ(maps.occupied_3d, 4u);
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i)
          EXPECT_EQ(maps.grid.at(i, j, k), (k == 1 && i < 2 && j < 2) ? 1 : 0) << i << " " << j << " " << k;
    EXPECT_EQ(maps.occupied_2d, 4u);
    EXPECT_EQ(maps.map2d, (std::vector<std::uint8_t>{ 1, 1, 0, 1, 1, 0, 0, 0, 0 }));
    expectPayloadOfTree(maps.octomap, *updateNodeTree(maps.grid));
    EXPECT_GE(maps.voxelize_seconds, 0.0);
    EXPECT_GE(maps.project_seconds, 0.0);
    EXPECT_GE(maps.octomap_seconds, 0.0);
  }
}

TEST(MapBuilding, EveryMapIsTheStagesOwnAndIndependentOfThreads)
{
  const TriangleMesh mesh = scatteredMesh();
  const double g = 0.05;
  const GridSpec spec = makeSpec(-0.1 + 0.37 * g, -0.1 + 0.61 * g, 0.23 * g, g, 66, 56, 22, 12);
  for (bool fill : { false, true })
  {
    SCOPED_TRACE(fill ? "interior fill" : "surface");
    BuildOptions options = withThreads(1);
    options.voxelize.fill_interior = fill;
    const BuiltMaps one = buildMaps(mesh, spec, options);

    VoxelizeOptions voxelize;
    voxelize.fill_interior = fill;
    voxelize.threads = 1;
    const DenseGrid grid = FastVoxelizer().voxelize(mesh, spec, voxelize);
    EXPECT_TRUE(one.grid == grid);
    EXPECT_EQ(one.occupied_3d, grid.occupiedCount());
    EXPECT_GT(one.occupied_3d, 1000u);
    EXPECT_EQ(one.map2d, project2d(mesh, grid, ProjectionOptions(), fill, 1));
    expectPayloadOfTree(one.octomap, *updateNodeTree(grid));

    options.voxelize.threads = 2;
    const BuiltMaps two = buildMaps(mesh, spec, options);
    EXPECT_TRUE(two.grid == one.grid);
    EXPECT_EQ(two.map2d, one.map2d);
    EXPECT_EQ(two.occupied_2d, one.occupied_2d);
    EXPECT_EQ(two.octomap.node_count, one.octomap.node_count);
    EXPECT_TRUE(two.octomap.binary == one.octomap.binary);
    EXPECT_TRUE(two.octomap.full == one.octomap.full);
  }
}

TEST(MapBuilding, GridConsumersSeeTheFinishedGridOnce)
{
  const TriangleMesh mesh = scatteredMesh();
  const GridSpec spec = makeSpec(0.37 * 0.05, 0.61 * 0.05, 0.0, 0.05, 66, 56, 20, 10);
  for (int threads : { 1, 2, 3 })
  {
    for (bool fill : { false, true })
    {
      SCOPED_TRACE(std::to_string(threads) + " threads" + (fill ? ", interior fill" : ""));
      BuildOptions options = withThreads(threads);
      options.voxelize.fill_interior = fill;
      int calls[3] = { 0, 0, 0 };
      DenseGrid seen[3];
      for (int c = 0; c < 3; ++c)
      {
        options.grid_consumers.push_back(
            [&, c](const DenseGrid& grid)
            {
              ++calls[c];
              seen[c] = grid;
            });
      }
      const BuiltMaps maps = buildMaps(mesh, spec, options);
      for (int c = 0; c < 3; ++c)
      {
        EXPECT_EQ(calls[c], 1) << "consumer " << c;
        EXPECT_TRUE(seen[c] == maps.grid) << "consumer " << c;
      }
      expectPayloadOfTree(maps.octomap, *updateNodeTree(maps.grid));
    }
    BuildOptions failing = withThreads(threads);
    failing.grid_consumers = {
      [](const DenseGrid&) {},
      [](const DenseGrid&) { throw ParameterError("consumer failed"); },
    };
    EXPECT_THROW(buildMaps(mesh, spec, failing), ParameterError);
  }
}

TEST(MapBuilding, RefusesAnInvalidSpec)
{
  const TriangleMesh mesh = scatteredMesh();
  EXPECT_THROW(buildMaps(mesh, makeSpec(0, 0, 0, 0.0, 4, 4, 4, 0), BuildOptions()), GridSpecError);
  BuildOptions small;
  small.max_cells = 63;
  EXPECT_THROW(buildMaps(mesh, makeSpec(0, 0, 0, 0.1, 4, 4, 4, 0), small), GridSpecError);
}

TEST(MapBuilding, RefusesACellEdgeNoFloat32MapCanCarry)
{
  // set_grid with grid_size 1e300 passed every check (|centre| < 32768 * 1e300 = inf) and gave a
  // 2D map of resolution inf; 1e-300 one of resolution 0.
  for (const double g : { 1e300, 1e-300, std::nextafter(MAX_GRID_SIZE_M, 2e9), std::nextafter(MIN_GRID_SIZE_M, 0.0) })
  {
    try
    {
      makeSpec(0, 0, 0, g, 4, 4, 1, 0).validate();
      ADD_FAILURE() << "grid_size " << g << " accepted";
    }
    catch (const GridSpecError& e)
    {
      EXPECT_EQ(std::string(e.what()).rfind(
                    "invalid grid: grid_size = " + formatFullPrecision(g) + ": must be from 1e-9 to 1e9 m", 0),
                0u)
          << e.what();
    }
  }
  // The borders are valid grids, every border finite.
  for (const double g : { MIN_GRID_SIZE_M, MAX_GRID_SIZE_M })
  {
    const GridSpec spec = makeSpec(-2 * g, -2 * g, 0, g, 32767, 32767, 1, 1);
    EXPECT_NO_THROW(spec.validate(std::uint64_t(1) << 32)) << g;
    EXPECT_TRUE(gridMax(spec).allFinite() && gridMin(spec).allFinite()) << g;
    EXPECT_TRUE(std::isfinite(float(g)) && float(g) > 0.0f) << g;
  }
}

TEST(MapBuilding, OctomapFilesFromThePayloadEqualTheTreeRoute)
{
  const TriangleMesh mesh = scatteredMesh();
  const GridSpec spec = makeSpec(-0.1 + 0.37 * 0.05, -0.1, 0.0, 0.05, 66, 56, 20, 10);
  const BuiltMaps maps = buildMaps(mesh, spec, BuildOptions());
  TempDir dir;
  const std::vector<std::string> written = writeAllMapFiles(dir.path(), "scene", maps);
  ASSERT_EQ(written.size(), 6u);

  const auto tree = updateNodeTree(maps.grid);
  writeOctomapFile(dir.file("tree.bt"), *tree, true);
  writeOctomapFile(dir.file("tree.ot"), *tree, false);
  const std::string bt = readBytes(dir.file("scene.bt")), ot = readBytes(dir.file("scene.ot"));
  EXPECT_EQ(bt, readBytes(dir.file("tree.bt")));
  EXPECT_EQ(ot, readBytes(dir.file("tree.ot")));
  const std::string size_line = "\nsize " + std::to_string(tree->size()) + "\nres 0.05\ndata\n";
  EXPECT_EQ(bt.rfind("# Octomap OcTree binary file\n", 0), 0u);
  EXPECT_NE(bt.find("\nid OcTree" + size_line), std::string::npos);
  EXPECT_EQ(ot.rfind("# Octomap OcTree file\n", 0), 0u);
  EXPECT_NE(ot.find("\nid OcTree" + size_line), std::string::npos);

  // OctoMap's own readers take them back.
  octomap::OcTree from_bt(0.1);
  ASSERT_TRUE(from_bt.readBinary(dir.file("scene.bt")));
  EXPECT_TRUE(from_bt == *tree);
  std::unique_ptr<octomap::AbstractOcTree> from_ot(octomap::AbstractOcTree::read(dir.file("scene.ot")));
  ASSERT_NE(from_ot, nullptr);
  const auto* from_ot_tree = dynamic_cast<const octomap::OcTree*>(from_ot.get());
  ASSERT_NE(from_ot_tree, nullptr);
  EXPECT_TRUE(*from_ot_tree == *tree);

  // Without the full payload the .ot is written from the binary one, byte for byte the same.
  OctomapPayload binary_only = maps.octomap;
  binary_only.full.clear();
  writeOctomapFile(dir.file("from_binary.ot"), binary_only, false);
  EXPECT_EQ(readBytes(dir.file("from_binary.ot")), ot);
}

TEST(MapBuilding, OctomapFileRefusesAnInconsistentPayload)
{
  DenseGrid grid(makeSpec(0, 0, 0, 1.0, 2, 2, 2, 0));
  OctomapPayload payload = serializeOctomap(grid);
  payload.full.pop_back();
  TempDir dir;
  try
  {
    writeOctomapFile(dir.file("bad.ot"), payload, false);
    FAIL() << "no exception";
  }
  catch (const MapBuilderError& e)
  {
    EXPECT_NE(std::string(e.what()).find(dir.file("bad.ot")), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("79 bytes of full data for 16 nodes"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("bad.ot")));
  payload = OctomapPayload();
  EXPECT_THROW(writeOctomapFile(dir.file("empty.bt"), payload, true), MapBuilderError);
}

/// The process's resident size [bytes], from /proc/self/statm.
double residentBytes()
{
  std::ifstream statm("/proc/self/statm");
  double pages_total = 0.0, pages_resident = 0.0;
  statm >> pages_total >> pages_resident;
  return pages_resident * double(sysconf(_SC_PAGESIZE));
}

TEST(MapBuilding, FreedBuffersStayForReuse)
{
#if !defined(__GLIBC__) || defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the policy applies to glibc's allocator only";
#else
  ASSERT_TRUE(keepFreedMemoryForReuse());
  // A freed 30 MiB buffer stays resident for the next build (by default glibc would unmap it).
  malloc_trim(0);
  const double before = residentBytes();
  {
    std::vector<char> buffer(std::size_t(30) << 20, 1);
    ASSERT_EQ(buffer.back(), 1);
  }
  EXPECT_GT(residentBytes() - before, 25.0 * 1024 * 1024);
  malloc_trim(0);
#endif
}

}  // namespace map_builder::core
