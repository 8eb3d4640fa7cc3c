// Model loader tests. Every expected count and bound is worked out by hand from the fixture's
// geometry (stated in each fixture's header comment and repeated here), not taken from a load.

#include "map_builder/util/errors.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/voxel/voxelizer.h"

#include "test_helpers.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <limits>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace map_builder::core
{
namespace
{
const double PI = 3.14159265358979323846;
// Coin and assimp store coordinates as float: a few ulp at 10 m.
const double FLOAT_TOL = 1e-5;

std::string dataFile(const std::string& name)
{
  return std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/" + name;
}

std::string modelFile(const std::string& name)
{
  return std::string(MAP_BUILDER_SOURCE_DIR) + "/models/" + name;
}

void expectBox(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& min, const Eigen::Vector3d& max,
               double tol = FLOAT_TOL)
{
  ASSERT_FALSE(box.isEmpty());
  for (int axis = 0; axis < 3; ++axis)
  {
    EXPECT_NEAR(box.min()[axis], min[axis], tol) << "min, axis " << axis;
    EXPECT_NEAR(box.max()[axis], max[axis], tol) << "max, axis " << axis;
  }
}

/// Loads `path` expecting a ModelLoadError whose message names the file and contains every
/// fragment (the reason).
void expectLoadError(const std::string& path, std::initializer_list<const char*> fragments,
                     const ModelPlacement& placement = ModelPlacement())
{
  try
  {
    loadModel(path, placement);
    ADD_FAILURE() << "no ModelLoadError for " << path;
  }
  catch (const ModelLoadError& e)
  {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    for (const char* fragment : fragments)
    {
      EXPECT_NE(message.find(fragment), std::string::npos) << "'" << fragment << "' not in: " << message;
    }
    EXPECT_EQ(message.find('\n'), std::string::npos) << "multi-line message: " << message;
  }
}

/// The triangles of `mesh` that `keep` selects (by their centroid).
TriangleMesh select(const TriangleMesh& mesh, const std::function<bool(const Eigen::Vector3d&)>& keep)
{
  TriangleMesh part;
  for (const Triangle& t : mesh.triangles)
  {
    if (keep((t[0] + t[1] + t[2]) / 3.0))
    {
      part.triangles.push_back(t);
    }
  }
  return part;
}

/// The triangles lying wholly inside the box (with a float tolerance).
TriangleMesh inside(const TriangleMesh& mesh, const Eigen::Vector3d& min, const Eigen::Vector3d& max)
{
  const Eigen::AlignedBox3d box(min - Eigen::Vector3d::Constant(FLOAT_TOL), max + Eigen::Vector3d::Constant(FLOAT_TOL));
  TriangleMesh part;
  for (const Triangle& t : mesh.triangles)
  {
    if (box.contains(t[0]) && box.contains(t[1]) && box.contains(t[2]))
    {
      part.triangles.push_back(t);
    }
  }
  return part;
}

/// Writes a ZIP archive of uncompressed ("stored") entries, as a ZAE is: local headers, data, central directory.
void writeStoredZip(const std::string& path, const std::vector<std::pair<std::string, std::string>>& entries)
{
  std::string zip, central;
  auto u16 = [](std::string& out, unsigned v) { out += char(v & 0xff); out += char((v >> 8) & 0xff); };
  auto u32 = [&u16](std::string& out, unsigned long v) { u16(out, unsigned(v & 0xffff)); u16(out, unsigned(v >> 16)); };
  for (const auto& [name, data] : entries)
  {
    const unsigned long crc = crc32(0L, reinterpret_cast<const Bytef*>(data.data()), uInt(data.size()));
    const unsigned long offset = zip.size();
    for (std::string* header : { &zip, &central })
    {
      const bool is_central = header == &central;
      u32(*header, is_central ? 0x02014b50 : 0x04034b50);
      if (is_central)
        u16(*header, 20);  // version made by
      u16(*header, 20);    // version needed
      u16(*header, 0);     // flags
      u16(*header, 0);     // method: stored
      u16(*header, 0);     // time
      u16(*header, 0x21);  // date: 1980-01-01
      u32(*header, crc);
      u32(*header, data.size());
      u32(*header, data.size());
      u16(*header, unsigned(name.size()));
      u16(*header, 0);  // extra length
      if (is_central)
      {
        u16(*header, 0);  // comment length
        u16(*header, 0);  // disk
        u16(*header, 0);  // internal attributes
        u32(*header, 0);  // external attributes
        u32(*header, offset);
      }
      *header += name;
    }
    zip += data;
  }
  const unsigned long central_offset = zip.size();
  zip += central;
  u32(zip, 0x06054b50);
  u16(zip, 0);
  u16(zip, 0);
  u16(zip, unsigned(entries.size()));
  u16(zip, unsigned(entries.size()));
  u32(zip, central.size());
  u32(zip, central_offset);
  u16(zip, 0);
  std::ofstream(path, std::ios::binary) << zip;
}

// ------------------------------------------------------------------------------------- assimp

TEST(ModelLoaderAssimp, ObjQuadCubeIsTriangulated)
{
  // Unit cube x [1, 2], y [-1, 0], z [0, 1] as six quads: two triangles each.
  const LoadedModel model = loadModel(dataFile("cube_quads.obj"));
  EXPECT_EQ(model.mesh.size(), 12u);
  EXPECT_EQ(model.degenerate_triangles, 0u);
  expectBox(model.mesh.bounds(), {1, -1, 0}, {2, 0, 1}, 0.0);
  EXPECT_EQ(model.name, "cube_quads");
  EXPECT_EQ(model.path, dataFile("cube_quads.obj"));
  EXPECT_EQ(model.format.rfind("assimp: ", 0), 0u) << model.format;
}

TEST(ModelLoaderAssimp, MillimetreStlScaledToMetres)
{
  // 100 x 200 x 50 mm box with its low corner at (1000, 0, 0) mm, loaded with scale 0.001:
  // x [1.0, 1.1], y [0, 0.2], z [0, 0.05] m.
  ModelPlacement placement;
  placement.scale = 0.001;
  const LoadedModel model = loadModel(dataFile("box_mm.stl"), placement);
  EXPECT_EQ(model.mesh.size(), 12u);
  expectBox(model.mesh.bounds(), {1.0, 0.0, 0.0}, {1.1, 0.2, 0.05}, 1e-9);
}

TEST(ModelLoaderAssimp, ColladaUpAxisIsIgnoredAsGazeboAndRvizDo)
{
  // wall_y_up_cm.dae declares Y_UP but is Z-up, in cm, and its node turns it 90 deg about z and
  // moves it by (100, 50, 0) cm: x [0.8, 1.0], y [0.5, 4.5], z [0, 2.5] m (its header works it out).
  const LoadedModel model = loadModel(dataFile("wall_y_up_cm.dae"));
  EXPECT_EQ(model.mesh.size(), 12u);
  EXPECT_EQ(model.degenerate_triangles, 0u);
  expectBox(model.mesh.bounds(), {0.8, 0.5, 0}, {1.0, 4.5, 2.5});
  EXPECT_NE(model.format.find("Collada"), std::string::npos) << model.format;
}

TEST(ModelLoaderAssimp, ColladaLandsTheSameWhateverUpAxisItDeclares)
{
  // Z_UP, X_UP, no <up_axis> at all, and the same file zipped as ZAE: every vertex exactly as the Y_UP file's.
  const test::TempDir dir;
  const std::string y_up = test::readBytes(dataFile("wall_y_up_cm.dae"));
  const LoadedModel reference = loadModel(dataFile("wall_y_up_cm.dae"));
  auto replaced = [&y_up](const std::string& with) {
    std::string text = y_up;
    const std::string tag = "<up_axis>Y_UP</up_axis>";
    text.replace(text.find(tag), tag.size(), with);
    return text;
  };
  std::vector<std::string> files;
  for (const auto& [name, up] : std::vector<std::pair<std::string, std::string>>{
           { "z_up.dae", "<up_axis>Z_UP</up_axis>" }, { "x_up.dae", "<up_axis>X_UP</up_axis>" }, { "none.dae", "" } })
  {
    std::ofstream(dir.file(name), std::ios::binary) << replaced(up);
    files.push_back(dir.file(name));
  }
  files.push_back(dir.file("wall.zae"));
  writeStoredZip(files.back(), { { "manifest.xml", "<?xml version=\"1.0\"?><dae_root>./wall.dae</dae_root>" },
                                 { "wall.dae", y_up } });
  for (const std::string& file : files)
  {
    const LoadedModel model = loadModel(file);
    ASSERT_EQ(model.mesh.size(), reference.mesh.size()) << file;
    for (std::size_t t = 0; t < model.mesh.size(); ++t)
      EXPECT_EQ(model.mesh.triangles[t], reference.mesh.triangles[t]) << file << " triangle " << t;
  }
}

TEST(ModelLoaderAssimp, YUpDeclaredColladaWallStandsInTheGrid)
{
  // The wall x [0.8, 1.0], y [0.5, 4.5], z [0, 2.5] on a 0.1 m grid whose cell planes
  // (0.05 + 0.1 i in x and y, -0.05 + 0.1 k in z) meet none of its faces. A cell is occupied
  // exactly when it overlaps the box without lying strictly between two opposite faces, i.e.
  // it touches the surface: along x cells 7..9 overlap, only cell 8 lies strictly inside; along y
  // cells 4..44 (5..43 inside); along z layers 0..25 (1..24 inside).
  // 3 * 41 * 26 - 1 * 39 * 24 = 3198 - 936 = 2262 cells; the 2D map: the 3 x 41 columns.
  const LoadedModel model = loadModel(dataFile("wall_y_up_cm.dae"));
  const GridSpec spec = test::makeSpec(0.05, 0.05, -0.05, 0.1, 12, 47, 28, 0);
  const DenseGrid grid = FastVoxelizer().voxelize(model.mesh, spec);
  std::size_t occupied = 0;
  for (int k = 0; k < spec.nz(); ++k)
    for (int j = 0; j < spec.ny(); ++j)
      for (int i = 0; i < spec.nx(); ++i)
      {
        const bool overlaps = i >= 7 && i <= 9 && j >= 4 && j <= 44 && k <= 25;
        const bool inside = i == 8 && j >= 5 && j <= 43 && k >= 1 && k <= 24;
        EXPECT_EQ(grid.occupied(i, j, k), overlaps && !inside) << i << " " << j << " " << k;
        occupied += grid.occupied(i, j, k);
      }
  EXPECT_EQ(occupied, 2262u);
}

TEST(ModelLoaderAssimp, YUpGltfLandsZUp)
{
  // glTF is Y-up by specification: the authored triangle (0,0,0) (1,0,0) (0,2,-3) becomes
  // (0,0,0) (1,0,0) (0,3,2) under (x, y, z) -> (x, -z, y).
  const LoadedModel model = loadModel(dataFile("triangle_y_up.gltf"));
  ASSERT_EQ(model.mesh.size(), 1u);
  const Triangle& t = model.mesh.triangles[0];
  EXPECT_EQ(t[0], Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(t[1], Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(t[2], Eigen::Vector3d(0, 3, 2));
  EXPECT_NE(model.format.find("glTF2"), std::string::npos) << model.format;
}

TEST(ModelLoaderAssimp, ZeroAreaTrianglesAreKeptAndCounted)
{
  // One proper triangle, one with two coincident vertices, one collinear, one a point.
  const LoadedModel model = loadModel(dataFile("degenerate.obj"));
  EXPECT_EQ(model.mesh.size(), 4u);
  EXPECT_EQ(model.degenerate_triangles, 3u);
  expectBox(model.mesh.bounds(), {0, 0, 2}, {3, 1, 2}, 0.0);
}

// --------------------------------------------------------------------------------------- VRML

TEST(ModelLoaderVrml, NestedTransformWithCenterScaleAndRotation)
{
  // Box [-1, 1]^3; inner Transform: center (1, 0, 0), scale (1, 2, 3), +90 deg about z,
  // translation (10, 0, 0); outer translation (0, 0, 1) => x [9, 13], y [-2, 0], z [-2, 4].
  const LoadedModel model = loadModel(dataFile("transformed.wrl"));
  EXPECT_EQ(model.mesh.size(), 12u);
  expectBox(model.mesh.bounds(), {9, -2, -2}, {13, 0, 4});
  EXPECT_EQ(model.format, "VRML97 (Coin3D)");
}

TEST(ModelLoaderVrml, PrimitivesAreTessellated)
{
  const LoadedModel model = loadModel(dataFile("primitives.wrl"));
  EXPECT_EQ(model.mesh.size(), 12u + 76u + 390u + 38u + 4u + 12u);
  EXPECT_EQ(model.degenerate_triangles, 0u);
  expectBox(model.mesh.bounds(), {-0.5, -1, -1.5}, {10.5, 1, 1.5});

  // The primitives sit apart along x, so a triangle's centroid tells which one it belongs to.
  auto in_x = [&](double lo, double hi) {
    return select(model.mesh, [lo, hi](const Eigen::Vector3d& c) { return c.x() > lo && c.x() < hi; });
  };
  const TriangleMesh box = in_x(-1, 1);
  EXPECT_EQ(box.size(), 12u);
  expectBox(box.bounds(), {-0.5, -1, -1.5}, {0.5, 1, 1.5});

  // Cylinder r 0.5, h 2 along y: a 20-gon (vertices on the +-x and +-z axes among them),
  // 2 x 20 side triangles and 2 x 18 cap triangles.
  const TriangleMesh cylinder = in_x(1, 3);
  EXPECT_EQ(cylinder.size(), 76u);
  expectBox(cylinder.bounds(), {1.5, -1, -0.5}, {2.5, 1, 0.5});

  // Sphere r 0.5, poles on y, 15 slices of 24 deg starting at -z, rings every 180/14 deg: the
  // equator ring reaches 0.5 sin(96 deg) in x and 0.5 cos(168 deg) at most in z.
  const TriangleMesh sphere = in_x(3, 5);
  EXPECT_EQ(sphere.size(), 2u * 15u * 13u);
  const double sx = 0.5 * std::sin(96.0 * PI / 180.0);
  expectBox(sphere.bounds(), {4 - sx, -0.5, -0.5}, {4 + sx, 0.5, -0.5 * std::cos(168.0 * PI / 180.0)});

  // Cone r 0.5, h 1: 20 side triangles and an 18-triangle fan for the bottom.
  const TriangleMesh cone = in_x(5, 7);
  EXPECT_EQ(cone.size(), 38u);
  expectBox(cone.bounds(), {5.5, -0.5, -0.5}, {6.5, 0.5, 0.5});

  // ElevationGrid 3 x 2 posts, spacing 0.5 x 1, heights up to 0.5: 2 quads.
  const TriangleMesh grid = in_x(7.9, 9.2);
  EXPECT_EQ(grid.size(), 4u);
  expectBox(grid.bounds(), {8, 0, 0}, {9, 0.5, 1});

  // Extrusion of the unit square along a 1 m spine in y: 4 side quads and 2 square caps.
  const TriangleMesh extrusion = in_x(9.2, 11);
  EXPECT_EQ(extrusion.size(), 12u);
  expectBox(extrusion.bounds(), {9.5, 0, -0.5}, {10.5, 1, 0.5});
}

TEST(ModelLoaderVrml, RelativeInlinesAndDefUse)
{
  // Two instances (DEF at x = 5, USE at x = 0) of a 1 m box with a 0.2 m box on top, the latter
  // Inline'd by the Inline'd file relative to its own folder.
  const LoadedModel model = loadModel(dataFile("inline_parent.wrl"));
  EXPECT_EQ(model.mesh.size(), 48u);
  expectBox(model.mesh.bounds(), {-0.5, -0.5, 0}, {5.5, 0.5, 1.2});
  EXPECT_EQ(inside(model.mesh, {-0.1, -0.1, 1.0}, {0.1, 0.1, 1.2}).size(), 12u);
  EXPECT_EQ(inside(model.mesh, {4.9, -0.1, 1.0}, {5.1, 0.1, 1.2}).size(), 12u);
}

TEST(ModelLoaderVrml, RelativeInlineWorksFromAnyWorkingDirectory)
{
  // Same file given by a relative path while the working directory is elsewhere.
  const std::filesystem::path old_cwd = std::filesystem::current_path();
  std::filesystem::current_path(std::string(MAP_BUILDER_SOURCE_DIR) + "/test");
  std::size_t triangles = 0;
  try
  {
    triangles = loadModel("data/inline_parent.wrl").mesh.size();
  }
  catch (...)
  {
    std::filesystem::current_path(old_cwd);
    throw;
  }
  std::filesystem::current_path(old_cwd);
  EXPECT_EQ(triangles, 48u);
}

TEST(ModelLoaderVrml, GzippedVrml)
{
  const LoadedModel model = loadModel(dataFile("box.wrl.gz"));
  EXPECT_EQ(model.mesh.size(), 12u);
  expectBox(model.mesh.bounds(), {-0.5, -1, -1.5}, {0.5, 1, 1.5});
  EXPECT_EQ(model.name, "box");
}

TEST(ModelLoaderVrml, ConcurrentLoadsAreSafe)
{
  std::vector<std::size_t> counts(4, 0);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < counts.size(); ++i)
  {
    threads.emplace_back([&counts, i] {
      try
      {
        counts[i] = loadModel(dataFile(i % 2 ? "primitives.wrl" : "inline_parent.wrl")).mesh.size();
      }
      catch (...)
      {
        counts[i] = 0;
      }
    });
  }
  for (std::thread& t : threads)
  {
    t.join();
  }
  for (std::size_t i = 0; i < counts.size(); ++i)
  {
    EXPECT_EQ(counts[i], i % 2 ? 532u : 48u) << "thread " << i;
  }
}

// ---------------------------------------------------------------------------------- placement

TEST(ModelLoaderPlacement, ScaleThenPose)
{
  // Cube x [1, 2], y [-1, 0], z [0, 1]; scale 2: x [2, 4], y [-2, 0], z [0, 2]; yaw +90 deg,
  // (x, y) -> (-y, x): x [0, 2], y [2, 4]; then translate (10, 0, 0.5): x [10, 12], z [0.5, 2.5].
  ModelPlacement placement;
  placement.scale = 2.0;
  placement.pose[0] = 10.0;
  placement.pose[2] = 0.5;
  placement.pose[5] = PI / 2;
  const LoadedModel model = loadModel(dataFile("cube_quads.obj"), placement);
  EXPECT_EQ(model.mesh.size(), 12u);
  expectBox(model.mesh.bounds(), {10, 2, 0.5}, {12, 4, 2.5}, 1e-12);
}

TEST(ModelLoaderPlacement, RollTurnsYIntoZ)
{
  // roll +90 deg about x: (x, y, z) -> (x, -z, y). Cube: x [1, 2], y [-1, 0], z [-1, 0].
  ModelPlacement placement;
  placement.pose[3] = PI / 2;
  const LoadedModel model = loadModel(dataFile("cube_quads.obj"), placement);
  expectBox(model.mesh.bounds(), {1, -1, -1}, {2, 0, 0}, 1e-12);
}

TEST(ModelLoaderPlacement, InvalidScaleOrPoseIsRefused)
{
  const std::string path = dataFile("cube_quads.obj");
  for (double scale : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()})
  {
    ModelPlacement placement;
    placement.scale = scale;
    expectLoadError(path, {"model_scale"}, placement);
  }
  ModelPlacement placement;
  placement.pose[4] = std::numeric_limits<double>::quiet_NaN();
  expectLoadError(path, {"model_pose", "pitch"}, placement);
}

TEST(ModelLoaderPlacement, CoordinatesBeyondAGigametreAreRefused)
{
  // The cube reaches x = 2: scaled by 1e9 that is 2e9 m.
  ModelPlacement placement;
  placement.scale = 1e9;
  expectLoadError(dataFile("cube_quads.obj"), {"beyond", "1e9"}, placement);
  // 1e300 overflows nothing yet (2e300) but is refused the same way.
  placement.scale = 1e300;
  expectLoadError(dataFile("cube_quads.obj"), {"beyond"}, placement);
}

// ----------------------------------------------------------------------------------- failures

TEST(ModelLoaderErrors, MissingFile)
{
  expectLoadError(dataFile("no_such_model.wrl"), {"does not exist"});
  expectLoadError(dataFile("no_such_model.obj"), {"does not exist"});
}

TEST(ModelLoaderErrors, Directory)
{
  expectLoadError(dataFile("inline"), {"directory"});
}

TEST(ModelLoaderErrors, EmptyFile)
{
  expectLoadError(dataFile("empty.wrl"), {"empty"});
}

TEST(ModelLoaderErrors, TruncatedVrml)
{
  // Coin's own reason and the line it stopped at are passed on.
  expectLoadError(dataFile("truncated.wrl"), {"cannot parse", "line 6"});
}

TEST(ModelLoaderErrors, GarbledVrml)
{
  expectLoadError(dataFile("garbled.wrl"), {"cannot parse", "line 3"});
}

TEST(ModelLoaderErrors, BinaryGarbageWithMeshExtension)
{
  expectLoadError(dataFile("garbage.stl"), {"assimp cannot read"});
}

TEST(ModelLoaderErrors, VrmlWithoutSurfaces)
{
  // Points and a line only.
  expectLoadError(dataFile("no_geometry.wrl"), {"no geometry"});
}

TEST(ModelLoaderErrors, MissingInline)
{
  expectLoadError(dataFile("inline_missing.wrl"), {"Inline", "no_such_part.wrl"});
}

TEST(ModelLoaderErrors, HugeCoordinate)
{
  expectLoadError(dataFile("huge_coordinate.obj"), {"triangle 0", "beyond"});
}

TEST(ModelLoaderErrors, NanCoordinate)
{
  expectLoadError(dataFile("nan_coordinate.obj"), {"triangle 0", "non-finite"});
}

// ------------------------------------------------------------------------------- names, summary

TEST(ModelLoaderNames, StemOfThePath)
{
  EXPECT_EQ(modelNameFromPath("a/b/EnvSample.wrl"), "EnvSample");
  EXPECT_EQ(modelNameFromPath("/abs/dir.v2/model.obj"), "model");
  EXPECT_EQ(modelNameFromPath("world.wrl.gz"), "world");
  EXPECT_EQ(modelNameFromPath("noextension"), "noextension");
  EXPECT_EQ(modelNameFromPath("two.dots.stl"), "two.dots");
}

TEST(ModelLoaderNames, SummaryNamesFileFormatCountsAndBounds)
{
  const LoadedModel model = loadModel(dataFile("degenerate.obj"));
  const std::string summary = model.summary();
  EXPECT_NE(summary.find(dataFile("degenerate.obj")), std::string::npos) << summary;
  EXPECT_NE(summary.find("assimp"), std::string::npos) << summary;
  EXPECT_NE(summary.find("4 triangles"), std::string::npos) << summary;
  EXPECT_NE(summary.find("3 degenerate"), std::string::npos) << summary;
  EXPECT_NE(summary.find("x [0, 3]"), std::string::npos) << summary;
  EXPECT_EQ(summary.find('\n'), std::string::npos) << summary;
}

// ------------------------------------------------------------------------------ sample world

TEST(ModelLoaderSampleWorld, CountsAndBounds)
{
  const auto start = std::chrono::steady_clock::now();
  const LoadedModel model = loadModel(modelFile("EnvSampleWithBumpAndObstacle.wrl"));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // 13 boxes (floor, 4 walls, bump, 2 obstacles, table top, 4 legs) and a 20-sided cylinder.
  EXPECT_EQ(model.mesh.size(), 13u * 12u + 76u);
  EXPECT_EQ(model.degenerate_triangles, 0u);
  expectBox(model.mesh.bounds(), {0, 0, -0.1}, {8, 6, 1.2});
  EXPECT_EQ(model.name, "EnvSampleWithBumpAndObstacle");
  EXPECT_LT(seconds, 1.0);
}

TEST(ModelLoaderSampleWorld, PartsWhereTheHeaderSays)
{
  const TriangleMesh mesh = loadModel(modelFile("EnvSampleWithBumpAndObstacle.wrl")).mesh;

  // The floor's top is exactly z = 0 and nothing but the slab is below it.
  double top_below_or_at_zero = -1.0;
  for (const Triangle& t : mesh.triangles)
  {
    for (const Eigen::Vector3d& v : t)
    {
      if (v.z() < -FLOAT_TOL)
      {
        EXPECT_NEAR(v.z(), -0.1, FLOAT_TOL);
      }
      if (v.z() <= 0.0)
      {
        top_below_or_at_zero = std::max(top_below_or_at_zero, v.z());
      }
    }
  }
  EXPECT_EQ(top_below_or_at_zero, 0.0);
  EXPECT_EQ(inside(mesh, {0, 0, -0.1}, {8, 6, 0}).size(), 12u + 11u * 2u + 18u)
      << "the floor slab (12), the bottom faces of the 11 boxes standing on it (2 each: walls, bump, "
         "obstacles, legs) and the pillar's bottom cap (18)";

  EXPECT_EQ(inside(mesh, {2.0, 1.0, 0}, {2.1, 3.0, 0.03}).size(), 12u) << "bump";
  EXPECT_EQ(inside(mesh, {5.2, 1.3, 0}, {5.8, 1.7, 0.5}).size(), 12u) << "box A";
  const double h = 0.5 / std::sqrt(2.0);
  const TriangleMesh box_b = inside(mesh, {1.5 - h, 4.5 - h, 0}, {1.5 + h, 4.5 + h, 0.5});
  EXPECT_EQ(box_b.size(), 12u) << "box B";
  expectBox(box_b.bounds(), {1.5 - h, 4.5 - h, 0}, {1.5 + h, 4.5 + h, 0.5});
  const TriangleMesh pillar = inside(mesh, {3.3, 3.8, 0}, {3.7, 4.2, 0.8});
  EXPECT_EQ(pillar.size(), 76u) << "pillar";
  expectBox(pillar.bounds(), {3.3, 3.8, 0}, {3.7, 4.2, 0.8});

  // The Inline'd table: 60 triangles, top at z [0.68, 0.72], nothing else over its footprint
  // between the floor and the underside of the top except the four legs.
  const TriangleMesh table = inside(mesh, {5.4, 3.6, 0}, {6.6, 4.4, 0.72});
  EXPECT_EQ(table.size(), 60u) << "table";
  expectBox(table.bounds(), {5.4, 3.6, 0}, {6.6, 4.4, 0.72});
  EXPECT_EQ(inside(mesh, {5.4, 3.6, 0.68}, {6.6, 4.4, 0.72}).size(), 12u + 4u * 2u)
      << "table top and the legs' top faces";
  for (double x : {5.45, 6.55})
  {
    for (double y : {3.65, 4.35})
    {
      EXPECT_EQ(inside(mesh, {x - 0.025, y - 0.025, 0}, {x + 0.025, y + 0.025, 0.68}).size(), 12u)
          << "leg at " << x << ", " << y;
    }
  }
}

TEST(ModelLoaderSampleWorld, InlinedTableFileAlone)
{
  const LoadedModel model = loadModel(modelFile("EnvSampleTable.wrl"));
  EXPECT_EQ(model.mesh.size(), 60u);
  expectBox(model.mesh.bounds(), {-0.6, -0.4, 0}, {0.6, 0.4, 0.72});
}

// --------------------------------------------------------------------------- OpenHRP3 models

std::string openhrpDir()
{
  return test::openHrpModelsDir() + "/";
}

TEST(ModelLoaderOpenHrp, EveryModelLoadsWithPlausibleBounds)
{
  if (!std::filesystem::is_directory(openhrpDir()))
  {
    GTEST_SKIP() << openhrpDir() << " is absent";
  }
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(openhrpDir()))
  {
    if (entry.path().extension() != ".wrl")
    {
      continue;
    }
    ++files;
    SCOPED_TRACE(entry.path().string());
    LoadedModel model;
    ASSERT_NO_THROW(model = loadModel(entry.path().string()));
    EXPECT_FALSE(model.mesh.empty());
    const Eigen::AlignedBox3d box = model.mesh.bounds();
    // Floors and furniture: metres, within a few metres of the origin, a real footprint.
    EXPECT_TRUE(box.min().allFinite() && box.max().allFinite());
    EXPECT_LT(box.max().cwiseAbs().maxCoeff(), 50.0);
    EXPECT_LT(box.min().cwiseAbs().maxCoeff(), 50.0);
    EXPECT_GT(box.sizes().x(), 0.1);
    EXPECT_GT(box.sizes().y(), 0.1);
    EXPECT_LT(box.sizes().z(), 5.0);
  }
  EXPECT_GE(files, 8u);
}

TEST(ModelLoaderOpenHrp, KnownFloors)
{
  if (!std::filesystem::is_directory(openhrpDir()))
  {
    GTEST_SKIP() << openhrpDir() << " is absent";
  }
  // longfloor.wrl: one 12-triangle IndexedFaceSet box x [-2, 5], y [-2, 2], z [-0.1, 0.1] under a
  // Joint at z = -0.1.
  const LoadedModel longfloor = loadModel(openhrpDir() + "longfloor.wrl");
  EXPECT_EQ(longfloor.mesh.size(), 12u);
  expectBox(longfloor.mesh.bounds(), {-2, -2, -0.2}, {5, 2, 0});
  // env.wrl, under a Joint at z = -0.1: Box 4 x 4 x 0.2 at 0 (12), an Extrusion of a closed
  // 3-corner section (x [-0.2, 0.2], z [0.1, 0.15]) along y [-2, 2] (3 side quads + 2 caps = 8), a
  // Box 0.2 x 4 x 0.02 at z 0.11 (12) => 32 triangles, z [-0.2, 0.05].
  const LoadedModel env = loadModel(openhrpDir() + "env.wrl");
  EXPECT_EQ(env.mesh.size(), 32u);
  expectBox(env.mesh.bounds(), {-2, -2, -0.2}, {2, 2, 0.05});
}

TEST(ModelLoaderOpenHrp, FurnitureInlinesDesk)
{
  if (!std::filesystem::is_directory(openhrpDir()))
  {
    GTEST_SKIP() << openhrpDir() << " is absent";
  }
  // furniture.wrl holds nothing but an identity Transform around Inline "desk.wrl".
  const LoadedModel desk = loadModel(openhrpDir() + "desk.wrl");
  const LoadedModel furniture = loadModel(openhrpDir() + "furniture.wrl");
  EXPECT_GT(desk.mesh.size(), 0u);
  EXPECT_EQ(furniture.mesh.size(), desk.mesh.size());
  expectBox(furniture.mesh.bounds(), desk.mesh.bounds().min(), desk.mesh.bounds().max(), 0.0);
}

}  // namespace
}  // namespace map_builder::core