// URDF environments: link and collision poses by hand, the workcell fixture against the same
// shapes written as SDF and against sdformat's own URDF conversion (cell for cell), package://
// meshes, exclude_models on links, geometry_source, xacro (present, and absent by PATH), errors.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <regex>
#include <string>

#include "loaders/gazebo/internal/sdf_loader.h"
#include "loaders/urdf/internal/urdf_loader.h"
#include "map_builder/build/grid_fitting.h"
#include "map_builder/build/map_building.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
using test::makeSpec;
using test::readBytes;

std::string urdfFile(const std::string& name)
{
  return std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/urdf/" + name;
}

/// Every URDF test resolves package://workcell_meshes through the fixture package folder.
class Urdf : public ::testing::Test
{
protected:
  test::ScopedEnv package_path_{ "ROS_PACKAGE_PATH", urdfFile("packages") };
  const test::TempDir temp_{ "map_builder_urdf_test" };

  std::string write(const std::string& name, const std::string& text) const
  {
    const std::string path = temp_.file(name);
    std::ofstream(path) << text;
    return path;
  }

  std::string loadError(const std::string& path, const ModelLoadOptions& options = ModelLoadOptions()) const
  {
    try
    {
      loadModel(path, ModelPlacement(), options);
    }
    catch (const ModelLoadError& e)
    {
      return e.what();
    }
    ADD_FAILURE() << path << " was loaded";
    return "";
  }
};

constexpr std::size_t BOX = 12, CYLINDER = 124, SPHERE = 960, GUARD = 12;
/// plate, table top, 4 legs, fixture ball and guard, arm base, arm link, fence.
constexpr std::size_t WORKCELL_TRIANGLES = BOX + BOX + 4 * CYLINDER + SPHERE + GUARD + CYLINDER + BOX + BOX;

TEST_F(Urdf, LinkAndCollisionPosesByHand)
{
  // b hangs off a at (1, 0, 0) turned 90 degrees about z (b's x is a's y, b's y is a's -x); b's
  // box 0.2 x 0.4 x 1 sits at (1, 0, 0.5) in b, so at (1, 1, 0.5) in a: x [0.8, 1.2], y [0.9, 1.1],
  // z [0, 1]. c hangs off b at (0, 0, 2) in b (a's (1, 0, 2)) through a prismatic joint (at zero),
  // pitched 90 degrees: c's x is a's -z, c's y is a's -x, c's z is a's y. c's box 0.2 x 0.1 x 0.3
  // at (0.5, 0, 0) in c is centred at (1, 0, 1.5): x [0.95, 1.05], y [-0.15, 0.15], z [1.4, 1.6].
  const std::string path = write("chain.urdf", R"(<robot name="chain">
    <link name="a"/>
    <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/>
      <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <link name="b"><collision><origin xyz="1 0 0.5"/><geometry><box size="0.2 0.4 1"/></geometry></collision></link>
    <joint name="bc" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="0 0 2" rpy="0 1.5707963267948966 0"/>
      <axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
    <link name="c"><collision><origin xyz="0.5 0 0"/><geometry><box size="0.2 0.1 0.3"/></geometry></collision></link>
  </robot>)");
  const LoadedModel model = loadModel(path);
  EXPECT_EQ(model.format, "URDF (urdfdom), collision geometry");
  EXPECT_EQ(model.name, "chain");
  ASSERT_EQ(model.mesh.size(), 2 * BOX);
  TriangleMesh b, c;
  b.triangles.assign(model.mesh.triangles.begin(), model.mesh.triangles.begin() + BOX);  // depth first: b, then c
  c.triangles.assign(model.mesh.triangles.begin() + BOX, model.mesh.triangles.end());
  EXPECT_TRUE(b.bounds().min().isApprox(Eigen::Vector3d(0.8, 0.9, 0.0), 1e-12)) << b.bounds().min().transpose();
  EXPECT_TRUE(b.bounds().max().isApprox(Eigen::Vector3d(1.2, 1.1, 1.0), 1e-12)) << b.bounds().max().transpose();
  EXPECT_TRUE(c.bounds().min().isApprox(Eigen::Vector3d(0.95, -0.15, 1.4), 1e-12)) << c.bounds().min().transpose();
  EXPECT_TRUE(c.bounds().max().isApprox(Eigen::Vector3d(1.05, 0.15, 1.6), 1e-12)) << c.bounds().max().transpose();

  ModelLoadOptions without_c;
  without_c.exclude_models = { "c" };
  LoadedModel only_b = loadModel(path, ModelPlacement(), without_c);
  EXPECT_EQ(only_b.mesh.size(), BOX);
  EXPECT_EQ(only_b.excluded_models, std::vector<std::string>{ "chain::c" });
  ModelLoadOptions without_b;
  without_b.exclude_models = { "chain::b" };  // the scoped name; b takes c with it
  EXPECT_NE(loadError(path, without_b)
                .find("no geometry to map: 1 link(s) with no collision geometry, excluded by "
                      "exclude_models: chain::b"),
            std::string::npos);
}

TEST_F(Urdf, WorkcellEqualsTheSameShapesWrittenAsSdf)
{
  const LoadedModel urdf = loadModel(urdfFile("workcell.urdf"));
  const LoadedModel sdf = loadModel(urdfFile("workcell.sdf"));
  EXPECT_EQ(urdf.mesh.size(), WORKCELL_TRIANGLES);
  EXPECT_EQ(sdf.mesh.size(), WORKCELL_TRIANGLES);
  EXPECT_EQ(urdf.name, "workcell");

  // The fitted grid, and one in generic position. At 0.035 m no face but the plate's bottom (z = 0,
  // exact in both) lies on a cell plane: sdformat resolves some poses 1 ulp off (the fixture's
  // z = 0.8 comes out as 0.8000000000000002), which decides cells whose plane a face lies in
  // exactly, as with FCL's tolerance (doc/contract.md section 2); the URDF path keeps such values exact.
  GridFitRequest fit;
  fit.grid_size = 0.035;
  fit.margin_m = 0.1;
  const GridSpec fitted = fitGrid(urdf, fit, 0.0, DEFAULT_MAX_CELLS).spec;
  EXPECT_EQ(fitted, fitGrid(sdf, fit, 0.0, DEFAULT_MAX_CELLS).spec);
  for (const GridSpec& spec : { fitted, makeSpec(-1.6137, -1.2071, -0.0513, 0.037, 90, 70, 40, 2) })
  {
    const BuiltMaps a = buildMaps(urdf.mesh, spec, BuildOptions());
    const BuiltMaps b = buildMaps(sdf.mesh, spec, BuildOptions());
    EXPECT_GT(a.occupied_3d, 1000u) << spec.toString();
    EXPECT_EQ(a.occupied_3d, b.occupied_3d) << spec.toString();
    EXPECT_TRUE(a.grid == b.grid) << "the URDF and the SDF differ in some cell of " << spec.toString();
    EXPECT_EQ(a.map2d, b.map2d);
  }
}

TEST_F(Urdf, WorkcellEqualsSdformatsOwnConversionWhereItKeepsTheLinks)
{
  // sdformat's converter (Gazebo's reading) lumps fixed joints and drops links without inertia.
  // With an <inertial> in every link it keeps them all: then its poses must be ours.
  std::string text = readBytes(urdfFile("workcell.urdf"));
  text = std::regex_replace(text, std::regex("<link name=\"(\\w+)\">"),
                            "<link name=\"$1\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" "
                            "iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>");
  const std::string with_mass = write("workcell_with_mass.urdf", text);
  const LoadedModel ours = loadModel(with_mass);
  LoadedModel converted;
  detail::loadSdf(with_mass, ModelLoadOptions(), converted);
  EXPECT_EQ(converted.mesh.size(), WORKCELL_TRIANGLES);
  const GridSpec spec = makeSpec(-1.6137, -1.2071, -0.0513, 0.037, 90, 70, 40, 2);
  const BuiltMaps a = buildMaps(ours.mesh, spec, BuildOptions());
  const BuiltMaps b = buildMaps(converted.mesh, spec, BuildOptions());
  EXPECT_GT(a.occupied_3d, 1000u);
  EXPECT_TRUE(a.grid == b.grid) << a.occupied_3d << " vs " << b.occupied_3d;

  // Without inertia (as written for MoveIt) the converter keeps nothing at all, which is why
  // map_builder reads URDF itself.
  LoadedModel dropped;
  EXPECT_THROW(detail::loadSdf(urdfFile("workcell.urdf"), ModelLoadOptions(), dropped), ModelLoadError);
}

TEST_F(Urdf, PackageMeshesResolveThroughRosPackagePath)
{
  // The guard (x [0, 0.5] scaled by 2, y [0, 0.25], z [0, 0.125]) alone, at (-0.5, 0.2, 0) in the fixture.
  const std::string path = write("guard.urdf", R"(<robot name="g"><link name="l"><collision><origin xyz="-0.5 0.2 0"/>
    <geometry><mesh filename="package://workcell_meshes/meshes/guard.obj" scale="2 1 1"/></geometry></collision></link></robot>)");
  const LoadedModel model = loadModel(path);
  EXPECT_EQ(model.mesh.size(), GUARD);
  EXPECT_TRUE(model.mesh.bounds().min().isApprox(Eigen::Vector3d(-0.5, 0.2, 0.0), 1e-6));
  EXPECT_TRUE(model.mesh.bounds().max().isApprox(Eigen::Vector3d(0.5, 0.45, 0.125), 1e-6));
  // A relative filename is relative to the URDF's folder; file:// is absolute.
  const std::string relative = write("relative.urdf", R"(<robot name="r"><link name="l"><collision><geometry>
    <mesh filename="meshes/guard.obj"/></geometry></collision></link></robot>)");
  // Not there yet: a warning naming link, collision, filename and folder; alone it leaves no geometry.
  std::string message = loadError(relative);
  EXPECT_NE(message.find("link 'l' collision #1: mesh 'meshes/guard.obj' cannot be resolved (looked for "
                         "'meshes/guard.obj' in " +
                         temp_.path()),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("no geometry to map: 1 link(s) with no collision geometry, 1 mesh element(s) left out"),
            std::string::npos)
      << message;
  std::filesystem::create_directories(temp_.file("meshes"));
  std::filesystem::copy_file(urdfFile("packages/workcell_meshes/meshes/guard.obj"), temp_.file("meshes/guard.obj"));
  EXPECT_EQ(loadModel(relative).mesh.size(), GUARD);
  const std::string absolute = write("absolute.urdf",
                                     "<robot name=\"a\"><link name=\"l\"><collision><geometry><mesh "
                                     "filename=\"file://" +
                                         temp_.file("meshes/guard.obj") + "\"/></geometry></collision></link></robot>");
  EXPECT_EQ(loadModel(absolute).mesh.size(), GUARD);
  // An unknown package is named, with where it was looked for.
  const std::string unknown = write("unknown.urdf", R"(<robot name="u"><link name="l"><collision><geometry>
    <mesh filename="package://no_such_package/m.stl"/></geometry></collision></link></robot>)");
  message = loadError(unknown);
  EXPECT_NE(message.find("mesh 'package://no_such_package/m.stl' cannot be resolved"), std::string::npos) << message;
  EXPECT_NE(message.find("no ROS package 'no_such_package' on ROS_PACKAGE_PATH"), std::string::npos) << message;
  // A mesh that is no mesh: the loader's own error, under the link's name.
  const std::string garbage = write("garbage.urdf",
                                    "<robot name=\"x\"><link name=\"l\"><collision><geometry><mesh "
                                    "filename=\"" +
                                        std::string(MAP_BUILDER_SOURCE_DIR) +
                                        "/test/data/garbage.stl\"/></geometry></collision></link></robot>");
  message = loadError(garbage);
  EXPECT_NE(message.find("link 'l' collision #1: mesh '"), std::string::npos) << message;
  EXPECT_NE(message.find("cannot be read: Cannot load model"), std::string::npos) << message;
}

TEST_F(Urdf, MissingMeshIsLeftOutWithAWarningOrRefusedUnderStrictWorld)
{
  // The guard found, a second link's mesh missing (wrong letter case): the guard alone is mapped,
  // as rviz and MoveIt show the robot without the missing mesh.
  const std::string path = write("half.urdf", R"(<robot name="h">
    <link name="base"><collision><geometry><mesh filename="package://workcell_meshes/meshes/guard.obj"/></geometry></collision></link>
    <joint name="j" type="fixed"><parent link="base"/><child link="cover"/><origin xyz="0 0 1"/></joint>
    <link name="cover"><collision name="lid"><geometry><mesh filename="package://workcell_meshes/meshes/Guard.obj"/></geometry></collision>
      <collision name="again"><geometry><mesh filename="package://workcell_meshes/meshes/Guard.obj"/></geometry></collision></link>
  </robot>)");
  const LoadedModel model = loadModel(path);
  EXPECT_EQ(model.mesh.size(), GUARD);
  EXPECT_TRUE(model.mesh.bounds().max().isApprox(Eigen::Vector3d(0.5, 0.25, 0.125), 1e-6));
  ASSERT_EQ(model.warnings.size(), 2u);  // one per element, each naming it
  EXPECT_NE(model.warnings[0].find(path + ": link 'cover' collision 'lid': mesh "
                                          "'package://workcell_meshes/meshes/Guard.obj' cannot be resolved"),
            std::string::npos)
      << model.warnings[0];
  EXPECT_NE(model.warnings[1].find("link 'cover' collision 'again'"), std::string::npos) << model.warnings[1];

  ModelLoadOptions strict;
  strict.strict_world = true;
  const std::string message = loadError(path, strict);
  EXPECT_NE(message.find("link 'cover' collision 'lid': mesh 'package://workcell_meshes/meshes/Guard.obj' cannot be "
                         "resolved"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("strict_world"), std::string::npos) << message;
}

TEST_F(Urdf, ExcludeModelsAndGeometrySource)
{
  ModelLoadOptions options;
  options.exclude_models = { "arm_*" };  // arm_base, and arm_link below it
  LoadedModel model = loadModel(urdfFile("workcell.urdf"), ModelPlacement(), options);
  EXPECT_EQ(model.mesh.size(), WORKCELL_TRIANGLES - CYLINDER - BOX);
  EXPECT_EQ(model.excluded_models, std::vector<std::string>{ "workcell::arm_base" });
  options.exclude_models = { "table", "nothing_*" };  // table takes fixture, arm_base and arm_link
  model = loadModel(urdfFile("workcell.urdf"), ModelPlacement(), options);
  EXPECT_EQ(model.mesh.size(), BOX + BOX);  // plate and fence
  ASSERT_EQ(model.warnings.size(), 1u);
  EXPECT_NE(model.warnings[0].find("pattern 'nothing_*' matches neither the robot 'workcell' nor any of its links"),
            std::string::npos);
  options.exclude_models = { "workcell" };
  EXPECT_NE(loadError(urdfFile("workcell.urdf"), options).find("excluded by exclude_models: workcell"),
            std::string::npos);

  // Visual geometry: the workcell has one visual, the table top.
  options.exclude_models.clear();
  options.geometry_source = GeometrySource::VISUAL;
  model = loadModel(urdfFile("workcell.urdf"), ModelPlacement(), options);
  EXPECT_EQ(model.format, "URDF (urdfdom), visual geometry");
  EXPECT_EQ(model.mesh.size(), BOX);
}

TEST_F(Urdf, XacroIsExpandedByTheXacroCommand)
{
  std::string path_value;
  const char* path = std::getenv("PATH");
  bool found = false;
  for (std::string rest = path ? path : ""; !found && !rest.empty();)
  {
    const std::string dir = rest.substr(0, rest.find(':'));
    rest = rest.find(':') == std::string::npos ? "" : rest.substr(rest.find(':') + 1);
    found = access((dir + "/xacro").c_str(), X_OK) == 0;
  }
  if (!found)
    GTEST_SKIP() << "no xacro command on PATH (Debian 12 packages none; scripts/test installs pip's into .ws)";
  const LoadedModel expanded = loadModel(urdfFile("workcell.urdf.xacro"));
  const LoadedModel written = loadModel(urdfFile("workcell.urdf"));
  EXPECT_EQ(expanded.format, "URDF from xacro (urdfdom), collision geometry");
  EXPECT_EQ(expanded.name, "workcell");
  ASSERT_EQ(expanded.mesh.size(), written.mesh.size());
  for (std::size_t t = 0; t < written.mesh.size(); ++t)
    for (int v = 0; v < 3; ++v)
      ASSERT_EQ(expanded.mesh.triangles[t][v], written.mesh.triangles[t][v]) << "triangle " << t;
  // xacro's own error, with its exit status and what it said.
  const std::string broken = write("broken.urdf.xacro",
                                   "<robot name=\"b\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">"
                                   "<xacro:undefined_macro/></robot>");
  const std::string message = loadError(broken);
  EXPECT_NE(message.find("Cannot load model \"" + broken + "\""), std::string::npos) << message;
  EXPECT_NE(message.find("failed (exit status"), std::string::npos) << message;
}

TEST_F(Urdf, MissingXacroIsNamed)
{
  const test::ScopedEnv no_xacro("PATH", temp_.path());  // a folder without xacro
  const std::string message = loadError(urdfFile("workcell.urdf.xacro"));
  EXPECT_NE(message.find("Cannot load model \"" + urdfFile("workcell.urdf.xacro") +
                         "\": it is a xacro file and the "
                         "xacro command is not on PATH (PATH=" +
                         temp_.path() + ")"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("xacro " + urdfFile("workcell.urdf.xacro") + " > workcell.urdf"), std::string::npos)
      << message;
}

TEST_F(Urdf, UnreadableUrdfIsRefusedWithUrdfdomsReason)
{
  struct Case
  {
    std::string text, named;
  };
  const std::vector<Case> cases = {
    { "<robot name=\"x\"><link name=\"a\"/><joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"zz\"/>"
      "</joint></robot>",
      "it is not a URDF urdfdom can read: Failed to build tree: child link [zz] of joint [j] not found" },
    { "<robot name=\"x\"><link name=\"a\"><collision><geometry><box size=\"1 "
      "1\"/></geometry></collision></link></robot>",
      "Could not parse collision element for Link [a]" },
    { "<robot name=\"x\"><link name=\"a\">", "it is not a URDF urdfdom can read" },
    { "<sdf version=\"1.7\"/>", "Could not find the 'robot' element" },
    { "<robot name=\"x\"><link name=\"a\"><visual><geometry><box size=\"1 1 1\"/></geometry></visual></link></robot>",
      "no geometry to map: 1 link(s) with no collision geometry (geometry_source: visual maps its <visual> elements)" },
  };
  for (std::size_t c = 0; c < cases.size(); ++c)
  {
    const std::string path = write("bad_" + std::to_string(c) + ".urdf", cases[c].text);
    const std::string message = loadError(path);
    EXPECT_EQ(message.rfind("Cannot load model \"" + path + "\": ", 0), 0u) << message;
    EXPECT_NE(message.find(cases[c].named), std::string::npos) << message;
  }
  // A mesh scale of zero flattens it: refused; a negative factor mirrors it, as rviz draws it.
  const std::string flat = write("flat.urdf", R"(<robot name="f"><link name="l"><collision><geometry>
    <mesh filename="package://workcell_meshes/meshes/guard.obj" scale="1 0 1"/></geometry></collision></link></robot>)");
  EXPECT_NE(loadError(flat).find("mesh scale (1, 0, 1) must be finite and non-zero"), std::string::npos);
  const std::string mirrored = write("mirrored.urdf", R"(<robot name="m"><link name="l"><collision><geometry>
    <mesh filename="package://workcell_meshes/meshes/guard.obj" scale="-1 1 1"/></geometry></collision></link></robot>)");
  EXPECT_TRUE(loadModel(mirrored).mesh.bounds().min().isApprox(Eigen::Vector3d(-0.5, 0, 0), 1e-6));
}

TEST(UrdfNames, FileKinds)
{
  EXPECT_TRUE(isUrdfFile("a/cell.urdf"));
  EXPECT_TRUE(isUrdfFile("cell.URDF"));
  EXPECT_TRUE(isUrdfFile("cell.urdf.xacro"));
  EXPECT_TRUE(isUrdfFile("cell.xacro"));
  EXPECT_FALSE(isUrdfFile("cell.world"));
  EXPECT_EQ(modelNameFromPath("/x/cell.urdf.xacro"), "cell");
  EXPECT_EQ(modelNameFromPath("/x/cell.xacro"), "cell");
  EXPECT_EQ(modelNameFromPath("/x/cell.urdf"), "cell");
}

}  // namespace
}  // namespace map_builder::core
