// SDF loader tests. The test world test/data/sdf/test_world.world is rebuilt here from separate
// files (boxes, a cylinder and a plane quad written by the tests from the numbers in the world's
// header comment, a VRML wall, the wedge mesh) and poses worked out by hand; both must give
// exactly the same grid. Grids are in generic position (no face on a cell plane), so rounding in
// the two ways of composing poses cannot change a cell.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "loaders/gazebo/internal/sdf_loader.h"
#include "map_builder/build/projection_2d.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/loaders/scene.h"
#include "map_builder/util/errors.h"
#include "map_builder/voxel/voxelizer.h"
#include "sdf_test_helpers.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;
using test::boxModel;
using test::SdfFiles;
const double PI = 3.14159265358979323846;

std::string sdfData(const std::string& name)
{
  return std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/sdf/" + name;
}

std::string obj(const std::vector<Eigen::Vector3d>& vertices, const std::vector<std::vector<int>>& faces)
{
  std::ostringstream out;
  out.precision(17);
  for (const Eigen::Vector3d& v : vertices)
    out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const std::vector<int>& face : faces)
  {
    out << "f";
    for (int index : face)
      out << " " << index + 1;
    out << "\n";
  }
  return out.str();
}

/// A box of `size` centred on the origin, as six quads.
std::string boxObj(double sx, double sy, double sz)
{
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 8; ++i)
    v.emplace_back((i & 1 ? 0.5 : -0.5) * sx, (i & 2 ? 0.5 : -0.5) * sy, (i & 4 ? 0.5 : -0.5) * sz);
  return obj(v, { { 0, 2, 3, 1 }, { 4, 5, 7, 6 }, { 0, 1, 5, 4 }, { 2, 6, 7, 3 }, { 0, 4, 6, 2 }, { 1, 3, 7, 5 } });
}

/// The documented cylinder tessellation: 32 vertices per ring at angles 2 pi k / 32 from +x.
std::string cylinderObj(double r, double length)
{
  std::vector<Eigen::Vector3d> v;
  for (double z : { -length / 2, length / 2 })
    for (int k = 0; k < 32; ++k)
      v.emplace_back(r * std::cos(2 * PI * k / 32), r * std::sin(2 * PI * k / 32), z);
  std::vector<std::vector<int>> faces;
  for (int k = 0; k < 32; ++k)
    faces.push_back({ k, (k + 1) % 32, 32 + (k + 1) % 32, 32 + k });
  std::vector<int> bottom, top;
  for (int k = 0; k < 32; ++k)
  {
    bottom.push_back(31 - k);
    top.push_back(32 + k);
  }
  faces.push_back(bottom);
  faces.push_back(top);
  return obj(v, faces);
}

std::string quadObj(double x0, double y0, double x1, double y1, double z)
{
  return obj({ { x0, y0, z }, { x1, y0, z }, { x1, y1, z }, { x0, y1, z } }, { { 0, 1, 2, 3 } });
}

ModelPlacement pose(double x, double y, double z, double roll, double pitch, double yaw, double scale = 1.0)
{
  ModelPlacement placement;
  const double values[6] = { x, y, z, roll, pitch, yaw };
  std::copy(values, values + 6, placement.pose);
  placement.scale = scale;
  return placement;
}

// Covers x [-2.5137, 2.4863], y [-2.4871, 2.5129], z [-0.2877, 2.0123]: no face of the test world
// lies on a cell plane (the walls end at +-2 +- 0.125, the ground is at z = 0).
GridSpec worldGrid()
{
  GridSpec spec;
  spec.origin_x = -2.5137;
  spec.origin_y = -2.4871;
  spec.origin_z = 0.0123;
  spec.grid_size = 0.1;
  spec.grid_number_x = 50;
  spec.grid_number_y = 50;
  spec.grid_number_z_hi = 20;
  spec.grid_number_z_lo = 3;
  return spec;
}

DenseGrid voxelize(const LoadedModel& model, const GridSpec& spec)
{
  TriangleMesh storage;
  return FastVoxelizer().voxelize(meshForGrid(model, spec, storage), spec);
}

std::size_t differences(const DenseGrid& a, const DenseGrid& b)
{
  std::size_t count = 0;
  for (std::size_t c = 0; c < a.cells().size(); ++c)
    count += a.cells()[c] != b.cells()[c];
  return count;
}

const char* const GROUND_PLANE =
    "<model name=\"ground_plane\"><static>true</static><link name=\"link\"><collision name=\"collision\">"
    "<geometry><plane><normal>0 0 1</normal><size>100 100</size></plane></geometry></collision></link></model>\n";

// ------------------------------------------------------------------------- the test world

class SdfWorld : public SdfFiles
{
protected:
  /// The test world as separate files: every part but the robot, or the robot alone.
  std::vector<SceneEntry> composed(bool with_scenery, bool with_robot)
  {
    const GridSpec spec = worldGrid();
    const double g = spec.grid_size;
    std::vector<SceneEntry> entries;
    auto add = [&entries](const std::string& file, const ModelPlacement& placement) {
      entries.push_back(SceneEntry{ file, placement });
    };
    if (with_scenery)
    {
      // The ground plane clipped to the grid plus one cell, as meshForGrid() documents.
      add(write("ground.obj", quadObj(spec.origin_x - g, spec.origin_y - g, spec.origin_x + (spec.nx() + 1) * g,
                                      spec.origin_y + (spec.ny() + 1) * g, 0.0)),
          ModelPlacement());
      const std::string wall_ns = write("wall_ns.obj", boxObj(4, 0.25, 1));
      add(wall_ns, pose(0, -2, 0.5, 0, 0, 0));
      add(wall_ns, pose(0, 2, 0.5, 0, 0, 0));
      add(write("wall_west.wrl", "#VRML V2.0 utf8\nShape { geometry Box { size 0.25 4 1 } }\n"),
          pose(-2, 0, 0.5, 0, 0, 0));
      add(wall_ns, pose(2, 0, 0.5, 0, 0, PI / 2));
      add(write("pillar.obj", cylinderObj(0.25, 1.5)), pose(1, 1, 0.75, 0, 0, 0));
      add(sdfData("sdf_test_crate/meshes/wedge.obj"), pose(-1, 0.75, 0.25, 0.3, 0, 0.5, 0.5));
      // shelf_unit (1, -1, yaw 90 deg) * shelf (0.5, 0, 0) * board (0, 0, 0.375) = (1, -0.5, 0.375), yaw 90 deg.
      add(write("shelf.obj", boxObj(0.5, 0.25, 0.75)), pose(1, -0.5, 0.375, 0, 0, PI / 2));
    }
    if (with_robot)
    {
      // Links straight above the model origin: the yaw does not move them.
      add(write("robot_base.obj", boxObj(0.5, 0.375, 0.25)), pose(-0.5, -1, 0.125, 0, 0, 0.25));
      add(write("robot_mast.obj", boxObj(0.125, 0.125, 0.5)), pose(-0.5, -1, 0.5, 0, 0, 0.25));
    }
    return entries;
  }
};

TEST_F(SdfWorld, EqualsTheSceneComposedFromSeparateFiles)
{
  const LoadedModel world = loadModel(sdfData("test_world.world"));
  EXPECT_EQ(world.name, "test_world");
  EXPECT_EQ(world.planes.size(), 1u);
  // 4 walls + shelf + 2 robot boxes (12 each), the 124-triangle cylinder, the 8-triangle wedge.
  EXPECT_EQ(world.mesh.size(), 7u * 12u + 124u + 8u);
  EXPECT_TRUE(world.excluded_models.empty());
  EXPECT_TRUE(world.warnings.empty());
  EXPECT_EQ(world.format.rfind("SDF 1.7", 0), 0u) << world.format;

  const LoadedModel scene = loadScene(composed(true, true));
  const GridSpec spec = worldGrid();
  const DenseGrid expected = voxelize(scene, spec);
  const DenseGrid actual = voxelize(world, spec);
  EXPECT_GT(expected.occupiedCount(), 0u);
  EXPECT_EQ(differences(actual, expected), 0u) << "cells differ; world " << actual.occupiedCount() << " occupied, "
                                               << "scene " << expected.occupiedCount();
  EXPECT_TRUE(actual == expected);
}

TEST_F(SdfWorld, ExcludingTheRobotRemovesExactlyItsCells)
{
  ModelLoadOptions options;
  options.exclude_models = { "robot" };
  const LoadedModel world = loadModel(sdfData("test_world.world"), ModelPlacement(), options);
  EXPECT_EQ(world.excluded_models, std::vector<std::string>{ "robot" });
  EXPECT_TRUE(world.warnings.empty());
  EXPECT_EQ(world.mesh.size(), 5u * 12u + 124u + 8u);

  const GridSpec spec = worldGrid();
  const DenseGrid all = voxelize(loadScene(composed(true, true)), spec);
  const DenseGrid scenery = voxelize(loadScene(composed(true, false)), spec);
  const DenseGrid robot = voxelize(loadScene(composed(false, true)), spec);
  const DenseGrid actual = voxelize(world, spec);
  EXPECT_TRUE(actual == scenery) << differences(actual, scenery) << " cells differ";

  // The removed cells are the robot's cells that nothing else occupies, and there are some.
  std::size_t removed = 0;
  for (std::size_t c = 0; c < all.cells().size(); ++c)
  {
    EXPECT_EQ(all.cells()[c] != 0, scenery.cells()[c] != 0 || robot.cells()[c] != 0) << "cell " << c;
    if (all.cells()[c] != 0 && actual.cells()[c] == 0)
    {
      ++removed;
      EXPECT_NE(robot.cells()[c], 0) << "cell " << c << " removed but not the robot's";
    }
  }
  EXPECT_GT(removed, 50u);
}

TEST_F(SdfWorld, GlobPatternsMatchScopedAndPlainNames)
{
  ModelLoadOptions options;
  options.exclude_models = { "rob*", "shelf_unit::sh?lf", "nothing_like_this" };
  const LoadedModel world = loadModel(sdfData("test_world.world"), ModelPlacement(), options);
  EXPECT_EQ(world.excluded_models, (std::vector<std::string>{ "shelf_unit::shelf", "robot" }));
  ASSERT_EQ(world.warnings.size(), 1u);
  EXPECT_NE(world.warnings[0].find("'nothing_like_this' matches no model"), std::string::npos) << world.warnings[0];
  EXPECT_EQ(world.mesh.size(), 4u * 12u + 124u + 8u);
  EXPECT_NE(world.summary().find("2 model(s) excluded (shelf_unit::shelf, robot)"), std::string::npos)
      << world.summary();
}

TEST_F(SdfWorld, PlacementMovesTheWholeWorldPlanesIncluded)
{
  const LoadedModel world = loadModel(sdfData("test_world.world"), pose(10, 0, 2, 0, 0, PI / 2, 2.0));
  ASSERT_EQ(world.planes.size(), 1u);
  EXPECT_NEAR(world.planes[0].point.z(), 2.0, 1e-12);
  EXPECT_NEAR(world.planes[0].normal.z(), 1.0, 1e-12);
  // Walls at x, y = +-(2 + 0.125) scaled by 2, turned by 90 deg, moved to (10, 0, 2).
  const Eigen::AlignedBox3d box = world.mesh.bounds();
  EXPECT_NEAR(box.min().x(), 10 - 4.25, 1e-9);
  EXPECT_NEAR(box.max().x(), 10 + 4.25, 1e-9);
  EXPECT_NEAR(box.min().z(), 2.0, 1e-9);
}

// --------------------------------------------------------------------- ground plane and 2D

TEST_F(SdfFiles, GroundPlaneDropsOutOfThe2dMapWithGroundClearance)
{
  // Box x [0.23, 0.43], y [0.17, 0.37], z [0, 0.5] on a ground plane at z = 0. Grid origin (0, 0, 0),
  // g = 0.1: the box covers columns i = 2..4, rows j = 1..3.
  const std::string path =
      writeWorld("ground.world", GROUND_PLANE + boxModel("box", "0.33 0.27 0.25 0 0 0", "0.2 0.2 0.5"));
  const LoadedModel model = loadModel(path);
  GridSpec spec;
  spec.grid_size = 0.1;
  spec.grid_number_x = 8;
  spec.grid_number_y = 8;
  spec.grid_number_z_hi = 10;
  spec.grid_number_z_lo = 2;
  TriangleMesh storage;
  const TriangleMesh& mesh = meshForGrid(model, spec, storage);
  const DenseGrid grid = FastVoxelizer().voxelize(mesh, spec);
  // The plane z = 0 is the shared face of layers 1 and 2 (closed cells): both are full, layer 0 is empty.
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i)
    {
      EXPECT_FALSE(grid.occupied(i, j, 0)) << i << " " << j;
      EXPECT_TRUE(grid.occupied(i, j, 1)) << i << " " << j;
      EXPECT_TRUE(grid.occupied(i, j, 2)) << i << " " << j;
    }

  const std::vector<std::uint8_t> floor_kept = project2d(mesh, grid, ProjectionOptions());
  for (std::uint8_t cell : floor_kept)
    EXPECT_EQ(cell, 1);

  ProjectionOptions clearance;
  clearance.ground_clearance_m = 0.05;
  const std::vector<std::uint8_t> map2d = project2d(mesh, grid, clearance);
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i)
      EXPECT_EQ(map2d[std::size_t(i + 8 * j)], (i >= 2 && i <= 4 && j >= 1 && j <= 3) ? 1 : 0) << i << " " << j;
}

TEST(SdfPlanes, MeshForGridClipsPlanesToTheGridPlusOneCell)
{
  LoadedModel model;
  model.mesh = loadModel(std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/cube_quads.obj").mesh;
  TriangleMesh storage;
  GridSpec spec;
  spec.origin_x = -1;
  spec.origin_y = 2;
  spec.origin_z = 0.5;
  spec.grid_size = 0.25;
  spec.grid_number_x = 4;
  spec.grid_number_y = 8;
  spec.grid_number_z_hi = 2;
  spec.grid_number_z_lo = 2;
  // No planes: the model's own mesh, not a copy.
  EXPECT_EQ(&meshForGrid(model, spec, storage), &model.mesh);

  InfinitePlane plane;
  plane.point = Eigen::Vector3d(5, 5, 0.25);
  model.planes.push_back(plane);
  const TriangleMesh& mesh = meshForGrid(model, spec, storage);
  ASSERT_EQ(mesh.size(), 12u + 2u);
  // Grid x [-1, 0], y [2, 4]; plus one cell of 0.25: x [-1.25, 0.25], y [1.75, 4.25], all at z = 0.25 exactly.
  Eigen::AlignedBox3d box;
  for (std::size_t t = 12; t < 14; ++t)
    for (const Eigen::Vector3d& v : mesh.triangles[t])
    {
      box.extend(v);
      EXPECT_EQ(v.z(), 0.25);
    }
  EXPECT_EQ(box.min(), Eigen::Vector3d(-1.25, 1.75, 0.25));
  EXPECT_EQ(box.max(), Eigen::Vector3d(0.25, 4.25, 0.25));

  // A plane outside the grown grid (z = 2 > 0.5 + 2 * 0.25 + 0.25) adds nothing.
  model.planes[0].point.z() = 2.0;
  EXPECT_EQ(meshForGrid(model, spec, storage).size(), 12u);
}

TEST(SdfPlanes, TiltedPlaneIsClippedToThePolygonInsideTheBox)
{
  // x + z = 1 inside [0, 2]^3: the strip x in [0, 1], z = 1 - x, y in [0, 2], area 2 * sqrt(2).
  InfinitePlane plane;
  plane.point = Eigen::Vector3d(1, 0, 0);
  plane.normal = Eigen::Vector3d(1, 0, 1).normalized();
  const Eigen::AlignedBox3d box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(2));
  const TriangleMesh mesh = clipPlane(plane, box);
  ASSERT_GE(mesh.size(), 2u);
  double area = 0;
  for (const Triangle& t : mesh.triangles)
  {
    area += 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).norm();
    for (const Eigen::Vector3d& v : t)
    {
      EXPECT_NEAR(v.x() + v.z(), 1.0, 1e-12);
      EXPECT_GE(v.minCoeff(), -1e-12);
      EXPECT_LE(v.maxCoeff(), 2 + 1e-12);
    }
  }
  EXPECT_NEAR(area, 2 * std::sqrt(2.0), 1e-12);
  // A plane that misses the box.
  plane.point = Eigen::Vector3d(5, 0, 0);
  EXPECT_TRUE(clipPlane(plane, box).empty());
}

// ---------------------------------------------------------------------------------- faults

TEST_F(SdfFiles, UnresolvedMeshUriIsNamed)
{
  const std::string path =
      writeWorld("w.world",
                 "<model name=\"statue\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry>"
                 "<mesh><uri>model://no_such_model_anywhere/meshes/statue.dae</uri></mesh></geometry></collision>"
                 "</link></model>");
  // Gazebo simulates a world without a mesh it cannot find: a warning (test_gazebo_paths.cpp);
  // strict_world refuses it, and with it the world.
  ModelLoadOptions strict;
  strict.strict_world = true;
  expectError(path,
              { "model 'statue' link 'l' collision 'c'", "model://no_such_model_anywhere/meshes/statue.dae",
                "cannot be resolved", dir_, "strict_world" },
              strict);
}

TEST_F(SdfFiles, UnresolvedIncludeIsNamed)
{
  const std::string path = writeWorld("w.world", "<include><uri>model://no_such_model_anywhere</uri></include>");
  expectError(path, { "line 4: <include> uri 'model://no_such_model_anywhere' cannot be resolved", dir_ });
}

TEST_F(SdfFiles, UnknownGeometryIsNamed)
{
  const std::string path = writeWorld("w.world",
                                      "<model name=\"party_hat\"><static>true</static><link name=\"l\">"
                                      "<collision name=\"c\"><geometry><cone><radius>1</radius><length>2"
                                      "</length></cone></geometry></collision></link></model>");
  expectError(path, { "model 'party_hat' link 'l' collision 'c'", "unknown geometry <cone>" });
}

TEST_F(SdfFiles, HeightmapWithoutItsImageIsNamed)
{
  const std::string path =
      writeWorld("w.world",
                 "<model name=\"terrain\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry>"
                 "<heightmap><uri>file://terrain.png</uri><size>10 10 2</size></heightmap></geometry></collision>"
                 "</link></model>");
  expectError(path,
              { "model 'terrain' link 'l' collision 'c'", "heightmap uri 'file://terrain.png'", "cannot be resolved" });
}

TEST_F(SdfFiles, MalformedXmlIsRefusedWithTheParserReason)
{
  const std::string path = write("broken.world",
                                 "<?xml version=\"1.0\"?>\n<sdf version=\"1.7\">\n<world name=\"w\">\n"
                                 "<model name=\"m\">\n<link name=\"l\">\n</world>\n</sdf>\n");
  expectError(path, { "not well-formed XML", "XML_ERROR_MISMATCHED_ELEMENT", "Line number=5", "name=link" });
}

TEST_F(SdfFiles, InvalidSdfValueIsRefused)
{
  const std::string path = writeWorld("bad_value.world", boxModel("crooked", "0 0 0 0 0 0", "1 1"));
  expectError(path, { "not valid", "<size>" });
}

TEST_F(SdfFiles, WorldWithoutGeometryIsRefused)
{
  const std::string path = writeWorld("empty.world",
                                      "<light name=\"sun\" type=\"directional\"><direction>0 0 -1"
                                      "</direction></light>\n<model name=\"marker\"><static>true"
                                      "</static><link name=\"l\"/></model>");
  expectError(path, { "no geometry to map", "1 model(s) with no collision geometry" });
}

TEST_F(SdfFiles, WorldWithOnlyAnExcludedRobotIsRefused)
{
  // No static geometry: the only model is the (non-static) robot, and it is excluded.
  const std::string path = writeWorld("robot_only.world", boxModel("robot", "0 0 0.2 0 0 0", "0.5 0.5 0.4", false));
  ModelLoadOptions options;
  options.exclude_models = { "robot" };
  expectError(path, { "no geometry to map", "1 excluded by exclude_models (robot)" }, options);
  // Not excluded, the robot is mapped like any model.
  EXPECT_EQ(loadModel(path).mesh.size(), 12u);
}

TEST_F(SdfFiles, FileWithNeitherWorldNorModelIsRefused)
{
  const std::string path =
      write("light.sdf", "<?xml version=\"1.0\"?><sdf version=\"1.7\"><light name=\"l\" type=\"point\"/></sdf>");
  expectError(path, { "no <world> and no <model>" });
}

// ------------------------------------------------------------------------ other features

TEST_F(SdfFiles, VisualGeometrySource)
{
  // Collision: a 1 m cube. Visual: a 2 m cube and a finite 4 x 2 plane visual at z = 0.
  const std::string path = writeWorld(
      "visual.world",
      "<model name=\"m\"><static>true</static><link name=\"l\">"
      "<collision name=\"c\"><geometry><box><size>1 1 1</size></box></geometry></collision>"
      "<visual name=\"v\"><pose>0 0 1 0 0 0</pose><geometry><box><size>2 2 2</size></box></geometry></visual>"
      "<visual name=\"floor\"><geometry><plane><normal>0 0 1</normal><size>4 2</size></plane></geometry></visual>"
      "</link></model>");
  const LoadedModel collision = loadModel(path);
  EXPECT_EQ(collision.mesh.size(), 12u);
  EXPECT_EQ(collision.mesh.bounds().max(), Eigen::Vector3d(0.5, 0.5, 0.5));

  ModelLoadOptions options;
  options.geometry_source = GeometrySource::VISUAL;
  const LoadedModel visual = loadModel(path, ModelPlacement(), options);
  EXPECT_TRUE(visual.planes.empty());
  EXPECT_EQ(visual.mesh.size(), 12u + 2u);
  EXPECT_EQ(visual.mesh.bounds().min(), Eigen::Vector3d(-2, -1, 0));
  EXPECT_EQ(visual.mesh.bounds().max(), Eigen::Vector3d(2, 1, 2));
  EXPECT_NE(visual.format.find("visual geometry"), std::string::npos) << visual.format;
}

TEST(GeometrySourceNames, ParseAndPrint)
{
  EXPECT_EQ(parseGeometrySource("collision"), GeometrySource::COLLISION);
  EXPECT_EQ(parseGeometrySource("visual"), GeometrySource::VISUAL);
  EXPECT_EQ(toString(GeometrySource::VISUAL), "visual");
  EXPECT_THROW(parseGeometrySource("Visual"), ParameterError);
}

TEST_F(SdfFiles, StatePosesMoveModelsAsGazeboDoes)
{
  // The model's own pose puts the cube at x = 0; the world's <state> moves it to (5, 0, 0.5) and
  // its link to (5, 3, 0.5).
  // A third cube, resized in Gazebo's GUI, has the <state> scale (2, 3, 0.5): a 2 x 3 x 0.5 box.
  const std::string path = writeWorld(
      "state.world", boxModel("a", "0 0 0.5 0 0 0", "1 1 1") + boxModel("b", "0 0 0.5 0 0 0", "1 1 1") +
                         boxModel("c", "0 0 0.5 0 0 0", "1 1 1") +
                         "<state world_name=\"w\"><sim_time>12 0</sim_time>"
                         "<model name=\"a\"><pose frame=''>5 0 0.5 0 0 0</pose><scale>1 1 1</scale></model>"
                         "<model name=\"b\"><pose>9 9 9 0 0 0</pose><link name=\"link\"><pose>5 3 0.5 0 0 0</pose>"
                         "<velocity>0 0 0 0 -0 0</velocity></link></model>"
                         "<model name=\"c\"><pose>0 0 0.25 0 0 0</pose><scale>2 3 0.5</scale></model>"
                         "<light name=\"sun\"><pose>0 0 10 0 -0 0</pose></light></state>");
  const LoadedModel model = loadModel(path);
  ASSERT_EQ(model.mesh.size(), 36u);
  TriangleMesh a, b, c;
  a.triangles.assign(model.mesh.triangles.begin(), model.mesh.triangles.begin() + 12);
  b.triangles.assign(model.mesh.triangles.begin() + 12, model.mesh.triangles.begin() + 24);
  c.triangles.assign(model.mesh.triangles.begin() + 24, model.mesh.triangles.end());
  EXPECT_EQ(a.bounds().min(), Eigen::Vector3d(4.5, -0.5, 0));
  EXPECT_EQ(b.bounds().min(), Eigen::Vector3d(4.5, 2.5, 0));
  EXPECT_EQ(c.bounds().min(), Eigen::Vector3d(-1, -1.5, 0));
  EXPECT_EQ(c.bounds().max(), Eigen::Vector3d(1, 1.5, 0.5));
}

TEST_F(SdfFiles, OldSdfVersionsAreRead)
{
  // SDF 1.4: a pose with the old syntax, a box and a sphere of radius 0.5 at (0, 0, 3).
  const std::string path = writeWorld(
      "old.world",
      boxModel("box", "1 2 0.5 0 0 0", "1 1 1") +
          "<model name=\"ball\"><static>true</static><pose>0 0 3 0 0 0</pose><link name=\"l\"><collision name=\"c\">"
          "<geometry><sphere><radius>0.5</radius></sphere></geometry></collision></link></model>",
      "1.4");
  const LoadedModel model = loadModel(path);
  EXPECT_EQ(model.format.rfind("SDF 1.4", 0), 0u) << model.format;
  ASSERT_EQ(model.mesh.size(), 12u + 960u);
  EXPECT_NEAR(model.mesh.bounds().max().z(), 3.5, 1e-12);
  EXPECT_NEAR(model.mesh.bounds().min().x(), -0.5, 1e-12);
  EXPECT_NEAR(model.mesh.bounds().max().y(), 2.5, 1e-12);
}

TEST_F(SdfFiles, ModelFileIsPlacedByItsOwnPose)
{
  const std::string path = write("crate_copy.sdf", "<?xml version=\"1.0\"?><sdf version=\"1.7\">" +
                                                       boxModel("m", "3 0 0.5 0 0 0", "1 1 1") + "</sdf>");
  const LoadedModel model = loadModel(path);
  EXPECT_EQ(model.mesh.bounds().min(), Eigen::Vector3d(2.5, -0.5, 0));
  EXPECT_EQ(model.name, "crate_copy");
}

TEST_F(SdfFiles, CapsuleEllipsoidAndPolylineInSdf18)
{
  const std::string path = writeWorld(
      "shapes.world",
      "<model name=\"m\"><static>true</static><link name=\"l\">"
      "<collision name=\"capsule\"><geometry><capsule><radius>0.5</radius><length>2</length></capsule></geometry>"
      "</collision>"
      "<collision name=\"ellipsoid\"><pose>5 0 0 0 0 0</pose><geometry><ellipsoid><radii>1 2 3</radii></ellipsoid>"
      "</geometry></collision>"
      "<collision name=\"wall\"><pose>0 10 0 0 0 0</pose><geometry><polyline><point>0 0</point><point>2 0</point>"
      "<point>2 1</point><point>0 0</point><height>1.5</height></polyline></geometry></collision>"
      "</link></model>",
      "1.8");
  const LoadedModel model = loadModel(path);
  // Capsule 1024, ellipsoid 960, polyline triangle: 3 side quads (6) + one cap trapezoid per end (2 x 2).
  ASSERT_EQ(model.mesh.size(), 1024u + 960u + 10u);
  TriangleMesh capsule, ellipsoid, wall;
  capsule.triangles.assign(model.mesh.triangles.begin(), model.mesh.triangles.begin() + 1024);
  ellipsoid.triangles.assign(model.mesh.triangles.begin() + 1024, model.mesh.triangles.begin() + 1984);
  wall.triangles.assign(model.mesh.triangles.begin() + 1984, model.mesh.triangles.end());
  EXPECT_NEAR(capsule.bounds().max().z(), 1.5, 1e-12);
  EXPECT_NEAR(capsule.bounds().max().x(), 0.5, 1e-12);
  EXPECT_NEAR(ellipsoid.bounds().max().z(), 3, 1e-12);
  EXPECT_NEAR(ellipsoid.bounds().max().y(), 2, 1e-12);
  EXPECT_NEAR(ellipsoid.bounds().min().x(), 4, 1e-12);
  EXPECT_EQ(wall.bounds().min(), Eigen::Vector3d(0, 10, 0));
  EXPECT_EQ(wall.bounds().max(), Eigen::Vector3d(2, 11, 1.5));
}

TEST_F(SdfFiles, GazeboModelPathAndPackageUris)
{
  // A world outside test/data/sdf finds model://sdf_test_crate through GAZEBO_MODEL_PATH, and a
  // mesh through package:// on ROS_PACKAGE_PATH.
  write("pkgs/my_meshes/package.xml", "<package format=\"2\"><name>my_meshes</name></package>");
  const std::string wedge = sdfData("sdf_test_crate/meshes/wedge.obj");
  fs::copy_file(wedge, dir_ + "/pkgs/my_meshes/wedge.obj");
  const std::string path =
      writeWorld("w.world",
                 "<include><uri>model://sdf_test_crate</uri></include>"
                 "<model name=\"m\"><static>true</static><pose>5 0 0 0 0 0</pose><link name=\"l\">"
                 "<collision name=\"c\"><geometry><mesh><uri>package://my_meshes/wedge.obj</uri></mesh></geometry>"
                 "</collision></link></model>");
  const char* old_model_path = std::getenv("GAZEBO_MODEL_PATH");
  const char* old_package_path = std::getenv("ROS_PACKAGE_PATH");
  const std::string saved_model_path = old_model_path ? old_model_path : "";
  const std::string saved_package_path = old_package_path ? old_package_path : "";
  setenv("GAZEBO_MODEL_PATH", (dir_ + "/nothing_here:" + sdfData("")).c_str(), 1);
  setenv("ROS_PACKAGE_PATH", (dir_ + "/pkgs").c_str(), 1);
  LoadedModel model;
  EXPECT_NO_THROW(model = loadModel(path));
  old_model_path ? setenv("GAZEBO_MODEL_PATH", saved_model_path.c_str(), 1) : unsetenv("GAZEBO_MODEL_PATH");
  old_package_path ? setenv("ROS_PACKAGE_PATH", saved_package_path.c_str(), 1) : unsetenv("ROS_PACKAGE_PATH");
  ASSERT_EQ(model.mesh.size(), 16u);
  // The crate (scale 0.5) at the origin: x [-0.25, 0.25]; the package mesh at x = 5: x [4.5, 5.5].
  EXPECT_EQ(model.mesh.bounds().min(), Eigen::Vector3d(-0.25, -0.5, 0));
  EXPECT_EQ(model.mesh.bounds().max(), Eigen::Vector3d(5.5, 0.5, 1));
}

TEST_F(SdfFiles, UriSchemes)
{
  write("meshes/a.obj", "v 0 0 0\n");
  std::string searched;
  EXPECT_EQ(detail::resolveSdfUri("meshes/a.obj", dir_, "/nonexistent", searched), dir_ + "/meshes/a.obj");
  EXPECT_EQ(detail::resolveSdfUri("file://" + dir_ + "/meshes/a.obj", "/x", "/y", searched), dir_ + "/meshes/a.obj");
  EXPECT_EQ(detail::resolveSdfUri("meshes/a.obj", "/nonexistent", dir_, searched), dir_ + "/meshes/a.obj");
  EXPECT_EQ(detail::resolveSdfUri("https://fuel.example.org/a.obj", dir_, dir_, searched), "");
  EXPECT_NE(searched.find("not supported"), std::string::npos) << searched;
  EXPECT_EQ(detail::resolveSdfUri("meshes/b.obj", dir_, dir_, searched), "");
  EXPECT_NE(searched.find("looked for 'meshes/b.obj' in " + dir_ + ", then in the resource folders"), std::string::npos)
      << searched;
}

TEST_F(SdfFiles, SubmeshIsSelectedAndCentred)
{
  // Two OBJ objects: part_a at x [0, 1], part_b at x [10, 12], y [0, 2], z [0, 4].
  write("parts.obj",
        "o part_a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n"
        "o part_b\nv 10 0 0\nv 12 0 0\nv 12 2 4\nf 4 5 6\n");
  auto world = [this](const std::string& submesh)
  {
    return writeWorld("w" + std::to_string(submesh.size()) + ".world",
                      "<model name=\"m\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry><mesh>"
                      "<uri>parts.obj</uri>" +
                          submesh + "<scale>1 2 3</scale></mesh></geometry></collision></link></model>");
  };
  const LoadedModel both = loadModel(world(""));
  EXPECT_EQ(both.mesh.size(), 2u);
  EXPECT_EQ(both.mesh.bounds().max(), Eigen::Vector3d(12, 4, 12));
  const LoadedModel b = loadModel(world("<submesh><name>part_b</name></submesh>"));
  ASSERT_EQ(b.mesh.size(), 1u);
  EXPECT_EQ(b.mesh.bounds().min(), Eigen::Vector3d(10, 0, 0));
  // Centred: x [-1, 1], y [-1, 1], z [-2, 2] before the scale (1, 2, 3).
  const LoadedModel centred = loadModel(world("<submesh><name>part_b</name><center>true</center></submesh>"));
  ASSERT_EQ(centred.mesh.size(), 1u);
  EXPECT_EQ(centred.mesh.bounds().min(), Eigen::Vector3d(-1, -2, -6));
  EXPECT_EQ(centred.mesh.bounds().max(), Eigen::Vector3d(1, 2, 6));
  expectError(world("<submesh><name>part_c</name></submesh>"), { "no submesh 'part_c'", "'part_a'" });
}

TEST_F(SdfFiles, ColladaMeshesAndSubmeshesFollowTheOneMeshConvention)
{
  // The Y_UP-declared wall (test/data/wall_y_up_cm.dae: x [0.8, 1.0], y [0.5, 4.5], z [0, 2.5] m)
  // as a world's mesh, as its submesh "Wall", and in a composed scene: the same triangles as
  // map_model gives, moved by the model pose (10, 0, 0).
  const std::string dae = std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/wall_y_up_cm.dae";
  auto world = [&](const std::string& name, const std::string& submesh)
  {
    return writeWorld(name,
                      "<model name=\"wall\"><static>true</static><pose>10 0 0 0 0 0</pose><link name=\"l\">"
                      "<collision name=\"c\"><geometry><mesh><uri>file://" +
                          dae + "</uri>" + submesh + "</mesh></geometry></collision></link></model>");
  };
  const LoadedModel alone = loadModel(dae, pose(10, 0, 0, 0, 0, 0));
  const LoadedModel in_scene =
      loadScene({ SceneEntry{ dae, pose(10, 0, 0, 0, 0, 0) },
                  SceneEntry{ world("scene.world", "<submesh><name>Wall</name></submesh>"), ModelPlacement() } });
  for (const LoadedModel& model : { loadModel(world("mesh.world", "")),
                                    loadModel(world("submesh.world", "<submesh><name>Wall</name></submesh>")) })
  {
    ASSERT_EQ(model.mesh.size(), 12u);
    for (std::size_t t = 0; t < 12; ++t)
      for (int v = 0; v < 3; ++v)
        EXPECT_TRUE(model.mesh.triangles[t][v].isApprox(alone.mesh.triangles[t][v], 1e-12)) << t << " " << v;
  }
  EXPECT_NEAR(alone.mesh.bounds().min().x(), 10.8, 1e-5);
  EXPECT_NEAR(alone.mesh.bounds().max().z(), 2.5, 1e-5);
  ASSERT_EQ(in_scene.mesh.size(), 24u);
  for (std::size_t t = 0; t < 12; ++t)
    EXPECT_EQ(in_scene.mesh.triangles[t], alone.mesh.triangles[t]);
}

TEST_F(SdfFiles, SubmeshesAreNamedAsGazebosColladaLoaderNamesThem)
{
  // test/data/submesh_names.dae: each primitive group is one triangle (x0, 0, 0) (x0 + 1, 0, 0)
  // (x0, 1, 0). "Steering_Wheel" is the node name (its nameless child holds the geometry, whose
  // id is geom-Steering_Wheel): x0 = 0. "Bed" is the first of its node's two groups: x0 = 10, not
  // 20. "Tail_Gate" is the first group of that name, the child's x0 = 30, not its parent Frame's
  // own geometry (x0 = 40), which Gazebo loads after the child and so also calls "Tail_Gate".
  const std::string dae = std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/submesh_names.dae";
  auto world = [&](const std::string& name)
  {
    return writeWorld(name + ".world",
                      "<model name=\"m\"><static>true</static><link name=\"l\"><collision "
                      "name=\"c\"><geometry><mesh><uri>file://" +
                          dae + "</uri><submesh><name>" + name +
                          "</name></submesh></mesh></geometry></collision></link></model>");
  };
  for (const auto& [name, x0] :
       std::vector<std::pair<std::string, double>>{ { "Steering_Wheel", 0.0 }, { "Bed", 10.0 }, { "Tail_Gate", 30.0 } })
  {
    const LoadedModel model = loadModel(world(name));
    ASSERT_EQ(model.mesh.size(), 1u) << name;
    EXPECT_EQ(model.mesh.bounds().min(), Eigen::Vector3d(x0, 0, 0)) << name;
    EXPECT_EQ(model.mesh.bounds().max(), Eigen::Vector3d(x0 + 1, 1, 0)) << name;
  }
  EXPECT_EQ(loadModel(dae).mesh.size(), 5u);
  // Ids and geometry names are not submesh names to Gazebo, nor is a node whose geometry took a child's name.
  for (const std::string name : { "geom-Steering_Wheel", "Steering_Wheel_mesh", "node-Bed", "Frame" })
    expectError(world(name), { "no submesh '" + name + "'", "'Bed', 'Steering_Wheel', 'Tail_Gate'" });
}

// ------------------------------------------------------------------------------- shapes

TEST(SdfShapes, TriangleCountsAndSurfaces)
{
  EXPECT_EQ(detail::boxTriangles(Eigen::Vector3d(1, 2, 3)).size(), 12u);
  const TriangleMesh box = detail::boxTriangles(Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(box.bounds().min(), Eigen::Vector3d(-0.5, -1, -1.5));
  EXPECT_EQ(box.degenerateCount(), 0u);

  const TriangleMesh cylinder = detail::cylinderTriangles(2.0, 4.0);
  EXPECT_EQ(cylinder.size(), 124u);
  EXPECT_EQ(cylinder.degenerateCount(), 0u);
  for (const Triangle& t : cylinder.triangles)
    for (const Eigen::Vector3d& v : t)
    {
      EXPECT_NEAR(std::hypot(v.x(), v.y()), 2.0, 1e-12);
      EXPECT_EQ(std::abs(v.z()), 2.0);
    }
  // Vertex 0 on +x, as documented.
  EXPECT_EQ(cylinder.bounds().max().x(), 2.0);

  const TriangleMesh sphere = detail::ellipsoidTriangles(Eigen::Vector3d(1.5, 1.5, 1.5));
  EXPECT_EQ(sphere.size(), 960u);
  EXPECT_EQ(sphere.degenerateCount(), 0u);
  for (const Triangle& t : sphere.triangles)
    for (const Eigen::Vector3d& v : t)
      EXPECT_NEAR(v.norm(), 1.5, 1e-12);

  const TriangleMesh capsule = detail::capsuleTriangles(1.0, 2.0);
  EXPECT_EQ(capsule.size(), 1024u);
  EXPECT_EQ(capsule.degenerateCount(), 0u);
  for (const Triangle& t : capsule.triangles)
    for (const Eigen::Vector3d& v : t)
    {
      // Distance to the segment z in [-1, 1] on the axis is the radius.
      const double dz = std::max(0.0, std::abs(v.z()) - 1.0);
      EXPECT_NEAR(std::hypot(std::hypot(v.x(), v.y()), dz), 1.0, 1e-12);
    }
}

TEST(SdfShapes, PolylineWithAHoleOccupiesTheRingOnly)
{
  // Square [0, 1]^2 with a square hole [0.25, 0.75]^2, height 1. Grid g = 0.1, origin (-0.23, -0.23, 0.05):
  // cell planes at x, y = -0.23 + 0.1 i, never on 0, 0.25, 0.75 or 1; z layers [0.05 + 0.1 (k - 1), ...].
  const TriangleMesh mesh =
      detail::polylineTriangles({ { { 0, 0 }, { 1, 0 }, { 1, 1 }, { 0, 1 }, { 0, 0 } },
                                  { { 0.25, 0.25 }, { 0.75, 0.25 }, { 0.75, 0.75 }, { 0.25, 0.75 } } },
                                1.0);
  GridSpec spec;
  spec.origin_x = -0.23;
  spec.origin_y = -0.23;
  spec.origin_z = 0.05;
  spec.grid_size = 0.1;
  spec.grid_number_x = 15;
  spec.grid_number_y = 15;
  spec.grid_number_z_hi = 11;
  spec.grid_number_z_lo = 1;
  const DenseGrid grid = FastVoxelizer().voxelize(mesh, spec);
  auto overlaps = [](double lo, double hi, double a, double b) { return lo <= b && hi >= a; };
  for (int k = 0; k < spec.nz(); ++k)
    for (int j = 0; j < spec.ny(); ++j)
      for (int i = 0; i < spec.nx(); ++i)
      {
        const double x0 = cellLowerX(spec, i), x1 = x0 + 0.1, y0 = cellLowerY(spec, j), y1 = y0 + 0.1;
        const double z0 = cellLowerZ(spec, k), z1 = z0 + 0.1;
        const bool in_square = overlaps(x0, x1, 0, 1) && overlaps(y0, y1, 0, 1);
        // A cell inside the open hole touches nothing of the ring.
        const bool in_hole = x0 > 0.25 && x1 < 0.75 && y0 > 0.25 && y1 < 0.75;
        // A cell crossing the outer or the hole's boundary square touches a side wall.
        auto crossesBoundary = [&](double a, double b)
        {
          const bool inside = x0 > a && x1 < b && y0 > a && y1 < b;
          return overlaps(x0, x1, a, b) && overlaps(y0, y1, a, b) && !inside;
        };
        const bool cap = z0 <= 0 && z1 >= 0 ? true : (z0 <= 1 && z1 >= 1);
        bool expected = false;
        if (overlaps(z0, z1, 0, 1))
          expected = crossesBoundary(0, 1) || crossesBoundary(0.25, 0.75) || (cap && in_square && !in_hole);
        EXPECT_EQ(grid.occupied(i, j, k), expected) << i << " " << j << " " << k;
      }
}

}  // namespace
}  // namespace map_builder::core
