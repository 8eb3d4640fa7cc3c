// Model loader tests. Every expected count and bound is worked out by hand from the fixture's
// geometry (stated in each fixture's header comment and repeated here), not taken from a load.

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
#include <tuple>
#include <utility>
#include <vector>

#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "map_builder/voxel/voxelizer.h"
#include "test_helpers.h"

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
  auto u16 = [](std::string& out, unsigned v)
  {
    out += char(v & 0xff);
    out += char((v >> 8) & 0xff);
  };
  auto u32 = [&u16](std::string& out, unsigned long v)
  {
    u16(out, unsigned(v & 0xffff));
    u16(out, unsigned(v >> 16));
  };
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
  expectBox(model.mesh.bounds(), { 1, -1, 0 }, { 2, 0, 1 }, 0.0);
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
  expectBox(model.mesh.bounds(), { 1.0, 0.0, 0.0 }, { 1.1, 0.2, 0.05 }, 1e-9);
}

TEST(ModelLoaderAssimp, ColladaUpAxisIsIgnoredAsGazeboAndRvizDo)
{
  // wall_y_up_cm.dae declares Y_UP but is Z-up, in cm, and its node turns it 90 deg about z and
  // moves it by (100, 50, 0) cm: x [0.8, 1.0], y [0.5, 4.5], z [0, 2.5] m (its header works it out).
  const LoadedModel model = loadModel(dataFile("wall_y_up_cm.dae"));
  EXPECT_EQ(model.mesh.size(), 12u);
  EXPECT_EQ(model.degenerate_triangles, 0u);
  expectBox(model.mesh.bounds(), { 0.8, 0.5, 0 }, { 1.0, 4.5, 2.5 });
  EXPECT_NE(model.format.find("Collada"), std::string::npos) << model.format;
}

TEST(ModelLoaderAssimp, ColladaLandsTheSameWhateverUpAxisItDeclares)
{
  // Z_UP, X_UP, no <up_axis> at all, and the same file zipped as ZAE: every vertex exactly as the Y_UP file's.
  const test::TempDir dir;
  const std::string y_up = test::readBytes(dataFile("wall_y_up_cm.dae"));
  const LoadedModel reference = loadModel(dataFile("wall_y_up_cm.dae"));
  auto replaced = [&y_up](const std::string& with)
  {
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
  expectBox(model.mesh.bounds(), { 0, 0, 2 }, { 3, 1, 2 }, 0.0);
}

// --------------------------------------------------------------------------------------- VRML

TEST(ModelLoaderVrml, NestedTransformWithCenterScaleAndRotation)
{
  // Box [-1, 1]^3; inner Transform: center (1, 0, 0), scale (1, 2, 3), +90 deg about z,
  // translation (10, 0, 0); outer translation (0, 0, 1) => x [9, 13], y [-2, 0], z [-2, 4].
  const LoadedModel model = loadModel(dataFile("transformed.wrl"));
  EXPECT_EQ(model.mesh.size(), 12u);
  expectBox(model.mesh.bounds(), { 9, -2, -2 }, { 13, 0, 4 });
  EXPECT_EQ(model.format, "VRML97 (Coin3D)");
}

TEST(ModelLoaderVrml, PrimitivesAreTessellated)
{
  const LoadedModel model = loadModel(dataFile("primitives.wrl"));
  EXPECT_EQ(model.mesh.size(), 12u + 76u + 390u + 38u + 4u + 12u);
  EXPECT_EQ(model.degenerate_triangles, 0u);
  expectBox(model.mesh.bounds(), { -0.5, -1, -1.5 }, { 10.5, 1, 1.5 });

  // The primitives sit apart along x, so a triangle's centroid tells which one it belongs to.
  auto in_x = [&](double lo, double hi)
  { return select(model.mesh, [lo, hi](const Eigen::Vector3d& c) { return c.x() > lo && c.x() < hi; }); };
  const TriangleMesh box = in_x(-1, 1);
  EXPECT_EQ(box.size(), 12u);
  expectBox(box.bounds(), { -0.5, -1, -1.5 }, { 0.5, 1, 1.5 });

  // Cylinder r 0.5, h 2 along y: a 20-gon (vertices on the +-x and +-z axes among them),
  // 2 x 20 side triangles and 2 x 18 cap triangles.
  const TriangleMesh cylinder = in_x(1, 3);
  EXPECT_EQ(cylinder.size(), 76u);
  expectBox(cylinder.bounds(), { 1.5, -1, -0.5 }, { 2.5, 1, 0.5 });

  // Sphere r 0.5, poles on y, 15 slices of 24 deg starting at -z, rings every 180/14 deg: the
  // equator ring reaches 0.5 sin(96 deg) in x and 0.5 cos(168 deg) at most in z.
  const TriangleMesh sphere = in_x(3, 5);
  EXPECT_EQ(sphere.size(), 2u * 15u * 13u);
  const double sx = 0.5 * std::sin(96.0 * PI / 180.0);
  expectBox(sphere.bounds(), { 4 - sx, -0.5, -0.5 }, { 4 + sx, 0.5, -0.5 * std::cos(168.0 * PI / 180.0) });

  // Cone r 0.5, h 1: 20 side triangles and an 18-triangle fan for the bottom.
  const TriangleMesh cone = in_x(5, 7);
  EXPECT_EQ(cone.size(), 38u);
  expectBox(cone.bounds(), { 5.5, -0.5, -0.5 }, { 6.5, 0.5, 0.5 });

  // ElevationGrid 3 x 2 posts, spacing 0.5 x 1, heights up to 0.5: 2 quads.
  const TriangleMesh grid = in_x(7.9, 9.2);
  EXPECT_EQ(grid.size(), 4u);
  expectBox(grid.bounds(), { 8, 0, 0 }, { 9, 0.5, 1 });

  // Extrusion of the unit square along a 1 m spine in y: 4 side quads and 2 square caps.
  const TriangleMesh extrusion = in_x(9.2, 11);
  EXPECT_EQ(extrusion.size(), 12u);
  expectBox(extrusion.bounds(), { 9.5, 0, -0.5 }, { 10.5, 1, 0.5 });
}

TEST(ModelLoaderVrml, RelativeInlinesAndDefUse)
{
  // Two instances (DEF at x = 5, USE at x = 0) of a 1 m box with a 0.2 m box on top, the latter
  // Inline'd by the Inline'd file relative to its own folder.
  const LoadedModel model = loadModel(dataFile("inline_parent.wrl"));
  EXPECT_EQ(model.mesh.size(), 48u);
  expectBox(model.mesh.bounds(), { -0.5, -0.5, 0 }, { 5.5, 0.5, 1.2 });
  EXPECT_EQ(inside(model.mesh, { -0.1, -0.1, 1.0 }, { 0.1, 0.1, 1.2 }).size(), 12u);
  EXPECT_EQ(inside(model.mesh, { 4.9, -0.1, 1.0 }, { 5.1, 0.1, 1.2 }).size(), 12u);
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
  expectBox(model.mesh.bounds(), { -0.5, -1, -1.5 }, { 0.5, 1, 1.5 });
  EXPECT_EQ(model.name, "box");
}

TEST(ModelLoaderVrml, ConcurrentLoadsAreSafe)
{
  std::vector<std::size_t> counts(4, 0);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < counts.size(); ++i)
  {
    threads.emplace_back(
        [&counts, i]
        {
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
  expectBox(model.mesh.bounds(), { 10, 2, 0.5 }, { 12, 4, 2.5 }, 1e-12);
}

TEST(ModelLoaderPlacement, RollTurnsYIntoZ)
{
  // roll +90 deg about x: (x, y, z) -> (x, -z, y). Cube: x [1, 2], y [-1, 0], z [-1, 0].
  ModelPlacement placement;
  placement.pose[3] = PI / 2;
  const LoadedModel model = loadModel(dataFile("cube_quads.obj"), placement);
  expectBox(model.mesh.bounds(), { 1, -1, -1 }, { 2, 0, 0 }, 1e-12);
}

TEST(ModelLoaderPlacement, InvalidScaleOrPoseIsRefused)
{
  const std::string path = dataFile("cube_quads.obj");
  for (double scale : { 0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity() })
  {
    ModelPlacement placement;
    placement.scale = scale;
    expectLoadError(path, { "model_scale" }, placement);
  }
  ModelPlacement placement;
  placement.pose[4] = std::numeric_limits<double>::quiet_NaN();
  expectLoadError(path, { "model_pose", "pitch" }, placement);
}

TEST(ModelLoaderPlacement, CoordinatesBeyondAGigametreAreRefused)
{
  // The cube reaches x = 2: scaled by 1e9 that is 2e9 m.
  ModelPlacement placement;
  placement.scale = 1e9;
  expectLoadError(dataFile("cube_quads.obj"), { "beyond", "1e9" }, placement);
  // 1e300 overflows nothing yet (2e300) but is refused the same way.
  placement.scale = 1e300;
  expectLoadError(dataFile("cube_quads.obj"), { "beyond" }, placement);
}

// ----------------------------------------------------------------------------------- failures

TEST(ModelLoaderErrors, MissingFile)
{
  expectLoadError(dataFile("no_such_model.wrl"), { "does not exist" });
  expectLoadError(dataFile("no_such_model.obj"), { "does not exist" });
}

TEST(ModelLoaderErrors, Directory)
{
  expectLoadError(dataFile("inline"), { "directory" });
}

TEST(ModelLoaderErrors, EmptyFile)
{
  expectLoadError(dataFile("empty.wrl"), { "empty" });
}

TEST(ModelLoaderErrors, TruncatedVrml)
{
  // Coin's own reason and the line it stopped at are passed on.
  expectLoadError(dataFile("truncated.wrl"), { "cannot parse", "line 6" });
}

TEST(ModelLoaderErrors, GarbledVrml)
{
  expectLoadError(dataFile("garbled.wrl"), { "cannot parse", "line 3" });
}

TEST(ModelLoaderErrors, BinaryGarbageWithMeshExtension)
{
  // Not ASCII, so binary: its random facet count needs far more bytes than the file has.
  expectLoadError(dataFile("garbage.stl"), { "its binary STL header declares", "but the file has 256 bytes" });
}

TEST(ModelLoaderErrors, VrmlWithoutSurfaces)
{
  // Points and a line only.
  expectLoadError(dataFile("no_geometry.wrl"), { "no geometry" });
}

TEST(ModelLoaderErrors, MissingInline)
{
  expectLoadError(dataFile("inline_missing.wrl"), { "Inline", "no_such_part.wrl" });
}

TEST(ModelLoaderErrors, HugeCoordinate)
{
  expectLoadError(dataFile("huge_coordinate.obj"), { "triangle 0", "beyond" });
}

TEST(ModelLoaderErrors, NanCoordinate)
{
  expectLoadError(dataFile("nan_coordinate.obj"), { "triangle 0", "non-finite" });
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
  expectBox(model.mesh.bounds(), { 0, 0, -0.1 }, { 8, 6, 1.2 });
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
  EXPECT_EQ(inside(mesh, { 0, 0, -0.1 }, { 8, 6, 0 }).size(), 12u + 11u * 2u + 18u)
      << "the floor slab (12), the bottom faces of the 11 boxes standing on it (2 each: walls, bump, "
         "obstacles, legs) and the pillar's bottom cap (18)";

  EXPECT_EQ(inside(mesh, { 2.0, 1.0, 0 }, { 2.1, 3.0, 0.03 }).size(), 12u) << "bump";
  EXPECT_EQ(inside(mesh, { 5.2, 1.3, 0 }, { 5.8, 1.7, 0.5 }).size(), 12u) << "box A";
  const double h = 0.5 / std::sqrt(2.0);
  const TriangleMesh box_b = inside(mesh, { 1.5 - h, 4.5 - h, 0 }, { 1.5 + h, 4.5 + h, 0.5 });
  EXPECT_EQ(box_b.size(), 12u) << "box B";
  expectBox(box_b.bounds(), { 1.5 - h, 4.5 - h, 0 }, { 1.5 + h, 4.5 + h, 0.5 });
  const TriangleMesh pillar = inside(mesh, { 3.3, 3.8, 0 }, { 3.7, 4.2, 0.8 });
  EXPECT_EQ(pillar.size(), 76u) << "pillar";
  expectBox(pillar.bounds(), { 3.3, 3.8, 0 }, { 3.7, 4.2, 0.8 });

  // The Inline'd table: 60 triangles, top at z [0.68, 0.72], nothing else over its footprint
  // between the floor and the underside of the top except the four legs.
  const TriangleMesh table = inside(mesh, { 5.4, 3.6, 0 }, { 6.6, 4.4, 0.72 });
  EXPECT_EQ(table.size(), 60u) << "table";
  expectBox(table.bounds(), { 5.4, 3.6, 0 }, { 6.6, 4.4, 0.72 });
  EXPECT_EQ(inside(mesh, { 5.4, 3.6, 0.68 }, { 6.6, 4.4, 0.72 }).size(), 12u + 4u * 2u)
      << "table top and the legs' top faces";
  for (double x : { 5.45, 6.55 })
  {
    for (double y : { 3.65, 4.35 })
    {
      EXPECT_EQ(inside(mesh, { x - 0.025, y - 0.025, 0 }, { x + 0.025, y + 0.025, 0.68 }).size(), 12u)
          << "leg at " << x << ", " << y;
    }
  }
}

TEST(ModelLoaderSampleWorld, InlinedTableFileAlone)
{
  const LoadedModel model = loadModel(modelFile("EnvSampleTable.wrl"));
  EXPECT_EQ(model.mesh.size(), 60u);
  expectBox(model.mesh.bounds(), { -0.6, -0.4, 0 }, { 0.6, 0.4, 0.72 });
}

// -------------------------------------------------------------------- OpenHRP-style fixtures
// test/data/openhrp/ holds models written the way OpenHRP3's own are: the Humanoid/Joint/Segment
// PROTOs each model declares, floors of PROTO'd segments, the quads OpenHRP's scripts generate,
// a modeller's Y-up export Inline'd by a room. Each test works out by hand what the OpenHRP3
// models' tests (below) check, so a checkout without those models loses no coverage.

std::string openhrpFixture(const std::string& name)
{
  return dataFile("openhrp/" + name);
}

/// Twice the area of triangle t.
double doubleArea(const Triangle& t)
{
  return (t[1] - t[0]).cross(t[2] - t[0]).norm();
}

/// Whether the point (x, y) lies inside or on triangle t seen from above.
bool coversXy(const Triangle& t, double x, double y)
{
  auto side = [x, y](const Eigen::Vector3d& a, const Eigen::Vector3d& b)
  { return (b.x() - a.x()) * (y - a.y()) - (b.y() - a.y()) * (x - a.x()); };
  const double s0 = side(t[0], t[1]), s1 = side(t[1], t[2]), s2 = side(t[2], t[0]);
  return (s0 >= 0 && s1 >= 0 && s2 >= 0) || (s0 <= 0 && s1 <= 0 && s2 <= 0);
}

TEST(ModelLoaderOpenHrpStyle, FloorOfProtoSegments)
{
  // floor_segments.wrl: Joint WAIST at (0.5, 0, -0.1) holds an IndexedFaceSet slab (12), an
  // Extrusion (ccw FALSE) of a closed 3-corner section (3 side quads + 2 caps = 8) and a Box (12);
  // joints and segments USE WAIST and BODY again, which must not draw them a second time. The
  // viewer's nodes and the PROTOs declared but never instanced (sensors with a ROUTE, a
  // geometry PROTO) add nothing.
  const LoadedModel model = loadModel(openhrpFixture("floor_segments.wrl"));
  EXPECT_EQ(model.mesh.size(), 32u);
  EXPECT_EQ(model.degenerate_triangles, 0u);
  expectBox(model.mesh.bounds(), { -1.5, -1.5, -0.2 }, { 4.5, 1.5, 0.1 });
  EXPECT_EQ(inside(model.mesh, { -1.5, -1.5, -0.2 }, { 4.5, 1.5, 0 }).size(), 12u + 2u + 2u)
      << "the slab, and the bottom faces of the ridge and the strip on its top z = 0";
  const TriangleMesh ridge = inside(model.mesh, { 2.25, -1.5, 0 }, { 2.75, 1.5, 0.1 });
  EXPECT_EQ(ridge.size(), 8u);
  expectBox(ridge.bounds(), { 2.25, -1.5, 0 }, { 2.75, 1.5, 0.1 });
  const TriangleMesh strip = inside(model.mesh, { 1.4, -1.5, 0 }, { 1.6, 1.5, 0.02 });
  EXPECT_EQ(strip.size(), 12u);
  expectBox(strip.bounds(), { 1.4, -1.5, 0 }, { 1.6, 1.5, 0.02 });
}

TEST(ModelLoaderOpenHrpStyle, GeneratedQuadsAndDefUseCrates)
{
  // boxes_on_floor.wrl: a floor quad at z = 0 (2), two boxes of 6 quads each (12 each), and a
  // DEF'd crate with its USE 1 m further along y (12 each).
  const LoadedModel model = loadModel(openhrpFixture("boxes_on_floor.wrl"));
  EXPECT_EQ(model.mesh.size(), 50u);
  EXPECT_EQ(model.degenerate_triangles, 0u);
  expectBox(model.mesh.bounds(), { -1, -1, 0 }, { 3, 1, 0.4 });
  EXPECT_EQ(inside(model.mesh, { -1, -1, 0 }, { 3, 1, 0 }).size(), 2u + 4u * 2u)
      << "the floor, and the bottom faces of the four boxes standing on it";
  const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boxes = {
    { { 0.3, -0.6, 0 }, { 0.5, -0.2, 0.2 } },      // BOX_A
    { { 1.0, 0.1, 0 }, { 1.3, 0.5, 0.4 } },        // BOX_B
    { { 2.05, -0.65, 0 }, { 2.35, -0.35, 0.3 } },  // CRATE
    { { 2.05, 0.35, 0 }, { 2.35, 0.65, 0.3 } },    // USE CRATE
  };
  for (const auto& [lo, hi] : boxes)
  {
    const TriangleMesh box = inside(model.mesh, lo, hi);
    EXPECT_EQ(box.size(), 12u) << lo.transpose();
    expectBox(box.bounds(), lo, hi);
  }
}

TEST(ModelLoaderOpenHrpStyle, BoxesOnFloorCellsByHand)
{
  // boxes_on_floor.wrl on a 0.1 m grid whose cell planes, at 0.025 + 0.1 n in x, y and z, meet
  // none of its faces (all on multiples of 0.05): origin (-1.175, -1.175), 43 x 23 cells, layers
  // k = 0..6 of z [-0.175 + 0.1 k, -0.075 + 0.1 k]. Coordinate c lies in cell floor((c + 1.175) / 0.1)
  // along x and y, and in layer floor((c + 0.175) / 0.1) along z. A closed box's surface occupies
  // the cells overlapping the box except those strictly inside it:
  //   FLOOR   z = 0 in layer 1; x [-1, 3] -> i 1..41, y [-1, 1] -> j 1..21:       41 * 21 = 861
  //   BOX_A   i 14..16 (15 inside), j 5..9 (6..8), k 1..3 (2):           3*5*3 - 1*3*1 =  42
  //   BOX_B   i 21..24 (22..23), j 12..16 (13..15), k 1..5 (2..4):       4*5*5 - 2*3*3 =  82
  //   CRATE   i 32..35 (33..34), j 5..8 (6..7), k 1..4 (2..3):           4*4*4 - 2*2*2 =  56
  //   USE     i 32..35 (33..34), j 15..18 (16..17), k 1..4 (2..3):                       56
  // Each box's layer 1 (3*5, 4*5, 4*4 and 4*4 cells) is also the floor's: 861 + 27 + 62 + 40 + 40 = 1030.
  const LoadedModel model = loadModel(openhrpFixture("boxes_on_floor.wrl"));
  const GridSpec spec = test::makeSpec(-1.175, -1.175, 0.025, 0.1, 43, 23, 5, 2);
  auto shell = [](int i, int j, int k, int i0, int i1, int j0, int j1, int k0, int k1)
  {
    const bool overlaps = i >= i0 && i <= i1 && j >= j0 && j <= j1 && k >= k0 && k <= k1;
    const bool within = i > i0 && i < i1 && j > j0 && j < j1 && k > k0 && k < k1;
    return overlaps && !within;
  };
  const DenseGrid grid = FastVoxelizer().voxelize(model.mesh, spec);
  std::size_t occupied = 0, wrong = 0;
  for (int k = 0; k < spec.nz(); ++k)
    for (int j = 0; j < spec.ny(); ++j)
      for (int i = 0; i < spec.nx(); ++i)
      {
        const bool floor = k == 1 && i >= 1 && i <= 41 && j >= 1 && j <= 21;
        const bool expected = floor || shell(i, j, k, 14, 16, 5, 9, 1, 3) || shell(i, j, k, 21, 24, 12, 16, 1, 5) ||
                              shell(i, j, k, 32, 35, 5, 8, 1, 4) || shell(i, j, k, 32, 35, 15, 18, 1, 4);
        if (grid.occupied(i, j, k) != expected && ++wrong <= 10)
          ADD_FAILURE() << "cell " << i << " " << j << " " << k << " expected " << expected;
        occupied += grid.occupied(i, j, k);
      }
  EXPECT_EQ(wrong, 0u);
  EXPECT_EQ(occupied, 1030u);
}

TEST(ModelLoaderOpenHrpStyle, WedgeRidgeUnevenPatchAndConcavePlate)
{
  // ramps_on_floor.wrl: floor quad (2), a wedge whose collapsed low end makes 4 of its 12
  // triangles zero-area, a trapezoid ridge (12), an uneven patch of 12 triangles (ccw FALSE, a
  // repeated point) and an L-shaped concave hexagon (convex FALSE, 4 triangles).
  const LoadedModel model = loadModel(openhrpFixture("ramps_on_floor.wrl"));
  EXPECT_EQ(model.mesh.size(), 2u + 12u + 12u + 12u + 4u);
  EXPECT_EQ(model.degenerate_triangles, 4u);
  expectBox(model.mesh.bounds(), { -1, -1, -0.02 }, { 3, 1, 0.25 });

  const TriangleMesh wedge = inside(model.mesh, { 0.2, -0.25, 0 }, { 0.6, 0.25, 0.08 });
  EXPECT_EQ(wedge.size(), 12u);
  EXPECT_EQ(wedge.degenerateCount(), 4u) << "one per side, two for the collapsed end";
  expectBox(wedge.bounds(), { 0.2, -0.25, 0 }, { 0.6, 0.25, 0.08 });
  double wedge_area = 0;
  for (const Triangle& t : wedge.triangles)
    wedge_area += doubleArea(t) / 2;
  // Slope 0.4 x 0.5 tilted by 0.08 over 0.4, bottom 0.4 x 0.5, high end 0.5 x 0.08, two sides 0.4 x 0.08 / 2.
  EXPECT_NEAR(wedge_area, 0.5 * std::hypot(0.4, 0.08) + 0.2 + 0.04 + 2 * 0.016, 1e-6);

  const TriangleMesh ridge = inside(model.mesh, { 1.0, -0.4, 0 }, { 1.8, 0.4, 0.06 });
  EXPECT_EQ(ridge.size(), 12u);
  expectBox(ridge.bounds(), { 1.0, -0.4, 0 }, { 1.8, 0.4, 0.06 });

  const TriangleMesh patch = inside(model.mesh, { 2.0, -0.4, -0.02 }, { 2.6, 0.4, 0.03 });
  EXPECT_EQ(patch.size(), 12u);
  EXPECT_EQ(patch.degenerateCount(), 0u);
  expectBox(patch.bounds(), { 2.0, -0.4, -0.02 }, { 2.6, 0.4, 0.03 });

  // The L: its triangles cover 0.2 m^2, points of both its arms once and the notch never (a fan from
  // its first point would cover (-0.55, -0.45) and 0.36 m^2).
  const TriangleMesh shelf = inside(model.mesh, { -0.8, -0.8, 0.25 }, { -0.2, -0.2, 0.25 });
  ASSERT_EQ(shelf.size(), 4u);
  double shelf_area = 0;
  for (const Triangle& t : shelf.triangles)
    shelf_area += doubleArea(t) / 2;
  EXPECT_NEAR(shelf_area, 0.2, 1e-6);
  for (const auto& [x, y, times] : std::vector<std::tuple<double, double, int>>{
           { -0.73, -0.66, 1 }, { -0.31, -0.71, 1 }, { -0.67, -0.29, 1 }, { -0.55, -0.45, 0 }, { -0.29, -0.27, 0 } })
  {
    int covered = 0;
    for (const Triangle& t : shelf.triangles)
      covered += coversXy(t, x, y);
    EXPECT_EQ(covered, times) << "(" << x << ", " << y << ")";
  }
}

TEST(ModelLoaderOpenHrpStyle, ModellerExportTurnedZUpAndScaled)
{
  // cabinet.wrl: authored Y up in modeller units; translation (1.5, -0.5, 0), +90 deg about x and
  // scale 0.02 put the modeller's (x, y, z) at (1.5 + 0.02 x, -0.5 - 0.02 z, 0.02 y). Six boards of
  // 12 triangles and an octagonal knob of 28.
  const LoadedModel model = loadModel(openhrpFixture("cabinet.wrl"));
  EXPECT_EQ(model.mesh.size(), 6u * 12u + 28u);
  EXPECT_EQ(model.degenerate_triangles, 0u);
  expectBox(model.mesh.bounds(), { 1.5, -0.9, 0 }, { 2.3, -0.44, 0.72 });
  // A part's box also holds the faces of its neighbours that lie in its planes.
  const std::vector<std::tuple<const char*, Eigen::Vector3d, Eigen::Vector3d, std::size_t>> parts = {
    { "board-top and the tops of left, right and back (z = 0.68)",
      { 1.5, -0.9, 0.68 },
      { 2.3, -0.5, 0.72 },
      12 + 3 * 2 },
    { "board-shelf", { 1.54, -0.88, 0.32 }, { 2.26, -0.5, 0.34 }, 12 },
    { "board-door, the knob's octagon and the shelf's front (y = -0.5) on it",
      { 1.54, -0.5, 0 },
      { 2.26, -0.48, 0.68 },
      12 + 6 + 2 },
    { "knob-1", { 2.15, -0.48, 0.31 }, { 2.21, -0.44, 0.37 }, 16 + 2 * 6 },
  };
  for (const auto& [name, lo, hi, triangles] : parts)
  {
    const TriangleMesh part = inside(model.mesh, lo, hi);
    EXPECT_EQ(part.size(), triangles) << name;
    expectBox(part.bounds(), lo, hi);
  }
}

TEST(ModelLoaderOpenHrpStyle, InlineInsideAPrototypedSegment)
{
  // room_with_cabinet.wrl: Joint root at (-1, 0.5, 0) holds a Segment whose first child Inlines
  // cabinet.wrl (relative to the room's folder) and whose second is a 4 x 3 x 0.02 plate drawn
  // through a geometry PROTO, 0.01 below the Joint's origin.
  const LoadedModel cabinet = loadModel(openhrpFixture("cabinet.wrl"));
  const LoadedModel room = loadModel(openhrpFixture("room_with_cabinet.wrl"));
  ASSERT_EQ(room.mesh.size(), cabinet.mesh.size() + 12u);
  EXPECT_EQ(room.degenerate_triangles, 0u);
  const Eigen::Vector3d offset(-1, 0.5, 0);
  for (std::size_t t = 0; t < cabinet.mesh.size(); ++t)
    for (int v = 0; v < 3; ++v)
      EXPECT_LT((room.mesh.triangles[t][v] - (cabinet.mesh.triangles[t][v] + offset)).norm(), 1e-6)
          << "triangle " << t << " vertex " << v;
  TriangleMesh plate;
  plate.triangles.assign(room.mesh.triangles.begin() + std::ptrdiff_t(cabinet.mesh.size()), room.mesh.triangles.end());
  expectBox(plate.bounds(), { -3, -1, -0.02 }, { 1, 2, 0 });
  expectBox(room.mesh.bounds(), { -3, -1, -0.02 }, { 1.3, 2, 0.72 });
}

TEST(ModelLoaderOpenHrpStyle, JointTransformFieldsThroughTheProto)
{
  // joint_pose.wrl: Joint ARM with center (1, 0, 0), scaleOrientation +90 deg about z, scale
  // (1, 3, 1), rotation +90 deg about y and translation (0, 0, 2), a Joint nested in it, and the
  // Humanoid turned +90 deg about z and moved by (10, 0, 0). The header works the bounds out; with
  // scaleOrientation ignored LINK would span x [8.5, 11.5] and z [2, 4], with center ignored
  // y [-0.5, 0.5] and z [-1, 5].
  const LoadedModel model = loadModel(openhrpFixture("joint_pose.wrl"));
  ASSERT_EQ(model.mesh.size(), 24u);
  expectBox(model.mesh.bounds(), { 9.5, 0.5, 2 }, { 10.5, 1.6, 8 });
  TriangleMesh link, tool;
  link.triangles.assign(model.mesh.triangles.begin(), model.mesh.triangles.begin() + 12);
  tool.triangles.assign(model.mesh.triangles.begin() + 12, model.mesh.triangles.end());
  expectBox(link.bounds(), { 9.5, 0.5, 2 }, { 10.5, 1.5, 8 });
  expectBox(tool.bounds(), { 9.9, 1.4, 4.7 }, { 10.1, 1.6, 5.3 });
}

TEST(ModelLoaderOpenHrpStyle, ExternProtoFromARelativeUrl)
{
  // extern_protos.wrl declares Joint, Segment and Humanoid by EXTERNPROTO from
  // protos/hrp_protos.wrl: Humanoid at z = 1, Joint at x = 2, a unit Box.
  const LoadedModel model = loadModel(openhrpFixture("extern_protos.wrl"));
  EXPECT_EQ(model.mesh.size(), 12u);
  expectBox(model.mesh.bounds(), { 1.5, -0.5, 0.5 }, { 2.5, 0.5, 1.5 });
  // The PROTO file alone declares, and so draws, nothing.
  expectLoadError(openhrpFixture("protos/hrp_protos.wrl"), { "no geometry" });
}

// --------------------------------------------------------------------------- OpenHRP3 models

// OpenHRP3's own sample models, where present (see test::openHrpModelsDir()); each test below is an
// extra on real files of a behaviour that a ModelLoaderOpenHrpStyle test checks on test/data/openhrp/.

std::string openhrpDir()
{
  return test::openHrpModelsDir() + "/";
}

/// Why an OpenHRP3 models test skips, naming the test that checks the same on the repository's fixtures.
std::string absentBut(const std::string& covered_by)
{
  return openhrpDir() + " is absent; " + covered_by + " checks the same on the repository's fixtures";
}

TEST(ModelLoaderOpenHrp, EveryModelLoadsWithPlausibleBounds)
{
  if (!std::filesystem::is_directory(openhrpDir()))
  {
    GTEST_SKIP() << absentBut("ModelLoaderOpenHrpStyle.* (every model in test/data/openhrp/)");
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
    GTEST_SKIP() << absentBut("ModelLoaderOpenHrpStyle.FloorOfProtoSegments (test/data/openhrp/floor_segments.wrl)");
  }
  // longfloor.wrl: one 12-triangle IndexedFaceSet box x [-2, 5], y [-2, 2], z [-0.1, 0.1] under a
  // Joint at z = -0.1.
  const LoadedModel longfloor = loadModel(openhrpDir() + "longfloor.wrl");
  EXPECT_EQ(longfloor.mesh.size(), 12u);
  expectBox(longfloor.mesh.bounds(), { -2, -2, -0.2 }, { 5, 2, 0 });
  // env.wrl, under a Joint at z = -0.1: Box 4 x 4 x 0.2 at 0 (12), an Extrusion of a closed
  // 3-corner section (x [-0.2, 0.2], z [0.1, 0.15]) along y [-2, 2] (3 side quads + 2 caps = 8), a
  // Box 0.2 x 4 x 0.02 at z 0.11 (12) => 32 triangles, z [-0.2, 0.05].
  const LoadedModel env = loadModel(openhrpDir() + "env.wrl");
  EXPECT_EQ(env.mesh.size(), 32u);
  expectBox(env.mesh.bounds(), { -2, -2, -0.2 }, { 2, 2, 0.05 });
}

TEST(ModelLoaderOpenHrp, FurnitureInlinesDesk)
{
  if (!std::filesystem::is_directory(openhrpDir()))
  {
    GTEST_SKIP() << absentBut(
        "ModelLoaderOpenHrpStyle.InlineInsideAPrototypedSegment "
        "(test/data/openhrp/room_with_cabinet.wrl)");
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