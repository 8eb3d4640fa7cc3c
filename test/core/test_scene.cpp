// Composed scenes (map_models): concatenation, placement per entry, the archive name rule, errors,
// and the configuration checks of map_models / exclude_models / scene_name.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "map_builder/loaders/scene.h"
#include "map_builder/map_builder_config.h"
#include "map_builder/util/errors.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;

std::string dataFile(const std::string& name)
{
  return std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/" + name;
}

SceneEntry entry(const std::string& file, double x = 0, double y = 0, double z = 0, double yaw = 0, double scale = 1)
{
  SceneEntry e;
  e.file = file;
  e.placement.pose[0] = x;
  e.placement.pose[1] = y;
  e.placement.pose[2] = z;
  e.placement.pose[5] = yaw;
  e.placement.scale = scale;
  return e;
}

class SceneFiles : public ::testing::Test
{
protected:
  void SetUp() override
  {
    // A world with a ground plane at z = 0 and a 1 m cube model named robot at (0, 0, 0.5).
    world_ = dir_ + "/yard.world";
    std::ofstream(world_) << "<?xml version=\"1.0\"?><sdf version=\"1.7\"><world name=\"w\">"
                             "<model name=\"ground\"><static>true</static><link name=\"l\"><collision name=\"c\">"
                             "<geometry><plane><normal>0 0 1</normal></plane></geometry></collision></link></model>"
                             "<model name=\"robot\"><pose>0 0 0.5 0 0 0</pose><link name=\"l\"><collision name=\"c\">"
                             "<geometry><box><size>1 1 1</size></box></geometry></collision></link></model>"
                             "</world></sdf>";
  }
  const test::TempDir temp_{ "map_builder_scene_test" };
  const std::string dir_ = temp_.path();
  std::string world_;
};

TEST_F(SceneFiles, MixesVrmlMeshAndSdfEachWithItsPlacement)
{
  // cube_quads.obj: unit cube x [1, 2], y [-1, 0], z [0, 1]; box.wrl.gz: VRML Box 1 x 2 x 3 centred.
  const std::vector<SceneEntry> entries = { entry(dataFile("cube_quads.obj"), 10, 0, 0, 0, 2.0),
                                            entry(dataFile("box.wrl.gz"), 0, 20, 1.5), entry(world_, 0, 0, 3) };
  const LoadedModel scene = loadScene(entries);
  EXPECT_EQ(scene.name, "cube_quads");
  ASSERT_EQ(scene.mesh.size(), 12u + 12u + 12u);
  ASSERT_EQ(scene.planes.size(), 1u);
  EXPECT_EQ(scene.planes[0].point, Eigen::Vector3d(0, 0, 3));
  EXPECT_EQ(scene.planes[0].normal, Eigen::Vector3d(0, 0, 1));

  TriangleMesh cube, box, robot;
  cube.triangles.assign(scene.mesh.triangles.begin(), scene.mesh.triangles.begin() + 12);
  box.triangles.assign(scene.mesh.triangles.begin() + 12, scene.mesh.triangles.begin() + 24);
  robot.triangles.assign(scene.mesh.triangles.begin() + 24, scene.mesh.triangles.end());
  // Scale 2 then shift x by 10: x [12, 14], y [-2, 0], z [0, 2].
  EXPECT_EQ(cube.bounds().min(), Eigen::Vector3d(12, -2, 0));
  EXPECT_EQ(cube.bounds().max(), Eigen::Vector3d(14, 0, 2));
  // Box 1 x 2 x 3 centred, moved to (0, 20, 1.5): x [-0.5, 0.5], y [19, 21], z [0, 3].
  EXPECT_EQ(box.bounds().min(), Eigen::Vector3d(-0.5, 19, 0));
  EXPECT_EQ(box.bounds().max(), Eigen::Vector3d(0.5, 21, 3));
  // The world's robot cube at z [0, 1], lifted by 3.
  EXPECT_EQ(robot.bounds().min(), Eigen::Vector3d(-0.5, -0.5, 3));
  EXPECT_NE(scene.format.find("scene of 3 files"), std::string::npos) << scene.format;
  EXPECT_NE(scene.path.find(world_), std::string::npos) << scene.path;
}

TEST_F(SceneFiles, SceneNameOverridesTheFirstStem)
{
  EXPECT_EQ(loadScene({ entry(world_), entry(dataFile("cube_quads.obj")) }).name, "yard");
  EXPECT_EQ(loadScene({ entry(world_), entry(dataFile("cube_quads.obj")) }, ModelLoadOptions(), "site_a").name,
            "site_a");
  EXPECT_EQ(loadScene({ entry(dataFile("box.wrl.gz")) }).name, "box");
  EXPECT_EQ(loadScene({ entry(dataFile("box.wrl.gz")) }, ModelLoadOptions(), "one").name, "one");
}

TEST_F(SceneFiles, ExcludeModelsAppliesToTheSdfEntries)
{
  ModelLoadOptions options;
  options.exclude_models = { "robot" };
  const LoadedModel scene = loadScene({ entry(dataFile("cube_quads.obj")), entry(world_) }, options);
  EXPECT_EQ(scene.mesh.size(), 12u);
  EXPECT_EQ(scene.planes.size(), 1u);
  EXPECT_EQ(scene.excluded_models, std::vector<std::string>{ "robot" });
}

TEST_F(SceneFiles, ASingleEntryIsExactlyLoadModel)
{
  const SceneEntry one = entry(dataFile("cube_quads.obj"), 1, 2, 3, 0.5, 3.0);
  const LoadedModel scene = loadScene({ one });
  const LoadedModel direct = loadModel(one.file, one.placement);
  EXPECT_EQ(scene.path, direct.path);
  EXPECT_EQ(scene.format, direct.format);
  ASSERT_EQ(scene.mesh.size(), direct.mesh.size());
  for (std::size_t t = 0; t < direct.mesh.size(); ++t)
    for (int v = 0; v < 3; ++v)
      EXPECT_EQ(scene.mesh.triangles[t][v], direct.mesh.triangles[t][v]);
}

TEST_F(SceneFiles, ErrorsNameTheEntry)
{
  try
  {
    loadScene({ entry(dataFile("cube_quads.obj")), entry(dir_ + "/missing.stl") });
    FAIL() << "no error";
  }
  catch (const ModelLoadError& e)
  {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("map_models[1]: ", 0), 0u) << message;
    EXPECT_NE(message.find("missing.stl"), std::string::npos) << message;
  }
  EXPECT_THROW(loadScene({}), ModelLoadError);
}

TEST(SceneConfig, EntriesComeFromMapModelsOrMapModel)
{
  MapBuilderConfig config;
  config.map_model = "a.wrl";
  config.placement.pose[0] = 4;
  config.placement.scale = 0.5;
  std::vector<SceneEntry> entries = config.sceneEntries();
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].file, "a.wrl");
  EXPECT_EQ(entries[0].placement.pose[0], 4);
  EXPECT_EQ(entries[0].placement.scale, 0.5);

  MapBuilderConfig scene;
  scene.map_models = { entry("a.world"), entry("b.stl", 1, 2, 3) };
  entries = scene.sceneEntries();
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[1].file, "b.stl");
  EXPECT_EQ(entries[1].placement.pose[2], 3);
  EXPECT_NO_THROW(scene.validate());
}

TEST(SceneConfig, InvalidCombinationsAreNamed)
{
  auto expectRefused = [](const MapBuilderConfig& config, const std::string& fragment)
  {
    try
    {
      config.validate();
      ADD_FAILURE() << "accepted; expected an error naming " << fragment;
    }
    catch (const ParameterError& e)
    {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  MapBuilderConfig both;
  both.map_model = "a.wrl";
  both.map_models = { entry("b.wrl") };
  expectRefused(both, "map_model");

  MapBuilderConfig posed;
  posed.map_models = { entry("b.wrl") };
  posed.placement.pose[5] = 1.0;
  expectRefused(posed, "model_pose[5]");

  MapBuilderConfig scaled;
  scaled.map_models = { entry("b.wrl") };
  scaled.placement.scale = 2.0;
  expectRefused(scaled, "model_scale");

  MapBuilderConfig no_file;
  no_file.map_models = { entry("b.wrl"), entry("") };
  expectRefused(no_file, "map_models[1].file");

  MapBuilderConfig bad_scale;
  bad_scale.map_models = { entry("b.wrl", 0, 0, 0, 0, -1) };
  expectRefused(bad_scale, "map_models[0].scale");

  MapBuilderConfig bad_pose;
  bad_pose.map_models = { entry("b.wrl", std::nan("")) };
  expectRefused(bad_pose, "map_models[0].pose[0]");

  MapBuilderConfig empty_pattern;
  empty_pattern.model_options.exclude_models = { "robot", "" };
  expectRefused(empty_pattern, "exclude_models[1]");
}

// ------------------------------------------------------------------ map_builder_cli options

class SceneCli : public SceneFiles
{
protected:
  void SetUp() override
  {
    SceneFiles::SetUp();
    cli_ = (fs::read_symlink("/proc/self/exe").parent_path() / "map_builder_cli").string();
    if (!fs::exists(cli_))
      GTEST_SKIP() << "map_builder_cli not built next to the test binary (" << cli_ << ")";
  }
  /// Runs the CLI; returns the exit status, stdout in `out`, stderr in `err`.
  int run(const std::vector<std::string>& args, std::string& out, std::string& err) const
  {
    std::string command = cli_;
    for (const std::string& arg : args)
      command += " '" + arg + "'";
    command += " > " + dir_ + "/stdout 2> " + dir_ + "/stderr < /dev/null";
    const int status = std::system(command.c_str());
    out = test::readBytes(dir_ + "/stdout");
    err = test::readBytes(dir_ + "/stderr");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string cli_;
};

TEST_F(SceneCli, AddModelExcludeModelsAndSceneName)
{
  // Grid origin (-1.03, -1.03, 0.013), g = 0.5, 30 x 4 x (3 + 1): the ground plane (z = 0) lies in
  // the layer below origin_z, so the 2D map holds the footprints only. cube_quads.obj moved by
  // x + 10 (x [11, 12], y [-1, 0]) covers columns 24..26, rows 0..2; the robot cube (x, y in
  // [-0.5, 0.5]) columns 1..3, rows 1..3.
  const std::vector<std::string> grid = { "--grid", "-1.03", "-1.03", "0.013", "0.5", "30", "4", "3", "1" };
  std::vector<std::string> args = {
    "--add-model", world_, "0", "0", "0", "0", "0", "0",     "1",           "--add-model", dataFile("cube_quads.obj"),
    "10",          "0",    "0", "0", "0", "0", "1", "--out", dir_ + "/maps"
  };
  args.insert(args.end(), grid.begin(), grid.end());
  std::string out, err;
  ASSERT_EQ(run(args, out, err), 0) << err;
  EXPECT_NE(out.find("2D 18 of 120 cells"), std::string::npos) << out;
  EXPECT_TRUE(fs::is_regular_file(dir_ + "/maps/yard.pgm"));

  args.insert(args.end(), { "--exclude-models", "robot,nobody", "--scene-name", "yard2" });
  ASSERT_EQ(run(args, out, err), 0) << err;
  EXPECT_NE(out.find("2D 9 of 120 cells"), std::string::npos) << out;
  // Load warnings are counted; --verbose lists them.
  EXPECT_NE(err.find("1 load warning(s)"), std::string::npos) << err;
  EXPECT_EQ(err.find("'nobody' matches no model"), std::string::npos) << err;
  EXPECT_NE(out.find("warnings  1 (--verbose lists them)"), std::string::npos) << out;
  EXPECT_TRUE(fs::is_regular_file(dir_ + "/maps/yard2.pgm"));
  args.push_back("--verbose");
  ASSERT_EQ(run(args, out, err), 0) << err;
  EXPECT_NE(err.find("'nobody' matches no model"), std::string::npos) << err;
}

TEST_F(SceneCli, BadSceneOptionsAreUsageErrors)
{
  const std::vector<std::string> tail = { "--grid", "0", "0", "0", "1", "2", "2", "1", "0", "--out", dir_ + "/maps" };
  auto usage = [&](std::vector<std::string> args, const std::string& named)
  {
    args.insert(args.end(), tail.begin(), tail.end());
    std::string out, err;
    EXPECT_EQ(run(args, out, err), 2) << err;
    EXPECT_NE(err.find(named), std::string::npos) << err;
  };
  usage({ "--model", world_, "--add-model", world_, "0", "0", "0", "0", "0", "0", "1" }, "not both");
  usage({ "--add-model", world_, "0", "0" }, "--add-model needs 8 values");
  usage({ "--add-model", world_, "0", "0", "0", "0", "0", "0", "0" }, "map_models[0].scale");
  usage({ "--model", world_, "--geometry-source", "both" }, "'both' is not collision or visual");
  usage({ "--add-model", world_, "0", "0", "0", "0", "0", "0", "1", "--model-scale", "2" }, "model_scale");
}

}  // namespace
}  // namespace map_builder::core
