// Gazebo's paths as gazebo_ros sets them, on the fixture package test/data/gazebo/
// map_builder_test_world (its package.xml exports gazebo_model_path and gazebo_media_path): every
// test runs with only ROS_PACKAGE_PATH set (no GAZEBO_* or SDF_PATH variable) and HOME pointed at
// an empty folder (no Gazebo model database), as in a plain shell on a machine without Gazebo.
// Expected geometry is worked out from the fixtures' numbers, written in their comments.

#include <gtest/gtest.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>

#include "loaders/gazebo/internal/gazebo_paths.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "sdf_test_helpers.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;
using test::expectLoadError;

const std::string GAZEBO_DATA = std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/gazebo";
const std::string PACKAGE_DIR = GAZEBO_DATA + "/map_builder_test_world";

/// Sets (or, with nullopt, unsets) environment variables for one scope and restores them after.
class ScopedEnvironment
{
public:
  explicit ScopedEnvironment(const std::map<std::string, std::optional<std::string>>& values)
  {
    for (const auto& entry : values)
    {
      const char* old = std::getenv(entry.first.c_str());
      saved_[entry.first] = old ? std::optional<std::string>(old) : std::nullopt;
      set(entry.first, entry.second);
    }
  }
  ~ScopedEnvironment()
  {
    for (const auto& entry : saved_)
      set(entry.first, entry.second);
  }
  ScopedEnvironment(const ScopedEnvironment&) = delete;
  ScopedEnvironment& operator=(const ScopedEnvironment&) = delete;

private:
  static void set(const std::string& name, const std::optional<std::string>& value)
  {
    value ? setenv(name.c_str(), value->c_str(), 1) : unsetenv(name.c_str());
  }
  std::map<std::string, std::optional<std::string>> saved_;
};

/// Runs the test body in `dir` as working directory, restoring the previous one after.
class ScopedWorkingDirectory
{
public:
  explicit ScopedWorkingDirectory(const std::string& dir)
  {
    char buffer[PATH_MAX];
    previous_ = getcwd(buffer, sizeof(buffer)) ? buffer : "/";
    EXPECT_EQ(chdir(dir.c_str()), 0) << dir;
  }
  ~ScopedWorkingDirectory() { EXPECT_EQ(chdir(previous_.c_str()), 0); }

private:
  std::string previous_;
};

void write(const std::string& path, const std::string& text)
{
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

/// A model folder NAME holding a static box of `size` whose bottom face lies on z = 0.
void writeBoxModel(const std::string& parent, const std::string& name, double size)
{
  const std::string s = std::to_string(size);
  write(parent + "/" + name + "/model.config",
        "<?xml version=\"1.0\"?><model><name>" + name + "</name><sdf version=\"1.6\">model.sdf</sdf></model>");
  write(parent + "/" + name + "/model.sdf", "<?xml version=\"1.0\"?><sdf version=\"1.6\"><model name=\"" + name +
                                                "\"><static>true</static>"
                                                "<link name=\"link\"><pose>0 0 " +
                                                std::to_string(size / 2) +
                                                " 0 0 0</pose><collision name=\"c\">"
                                                "<geometry><box><size>" +
                                                s + " " + s + " " + s +
                                                "</size></box></geometry></collision></link></model></sdf>");
}

class GazeboPathsTest : public ::testing::Test
{
protected:
  /// The plain shell: only ROS_PACKAGE_PATH (the folder holding the fixture package), an empty HOME.
  std::map<std::string, std::optional<std::string>> plainShell(const std::string& ros_package_path = GAZEBO_DATA)
  {
    return {
      { "ROS_PACKAGE_PATH", ros_package_path }, { "HOME", home_.path() },     { "GAZEBO_MODEL_PATH", std::nullopt },
      { "GAZEBO_RESOURCE_PATH", std::nullopt }, { "SDF_PATH", std::nullopt }, { "GZ_FUEL_CACHE_PATH", std::nullopt },
      { "IGN_FUEL_CACHE_PATH", std::nullopt }
    };
  }
  const test::TempDir home_{ "map_builder_empty_home" };
  const test::TempDir temp_{ "map_builder_gazebo_paths" };
  const std::string dir_ = temp_.path();
};

// ------------------------------------------------------------------ gazebo_ros exports

TEST_F(GazeboPathsTest, PackageExportsAreReadAsRospackPluginsListsThem)
{
  const std::shared_ptr<const detail::RosPackages> packages = detail::rosPackages(GAZEBO_DATA);
  ASSERT_EQ(packages->by_name.count("map_builder_test_world"), 1u);
  const detail::RosPackage& package = packages->by_name.at("map_builder_test_world");
  EXPECT_EQ(package.dir, PACKAGE_DIR);
  EXPECT_EQ(package.gazebo_model_paths, std::vector<std::string>{ PACKAGE_DIR + "/models" });
  EXPECT_EQ(package.gazebo_media_paths, std::vector<std::string>{ PACKAGE_DIR });

  // ${prefix} lists split at ':' (as the AWS hospital exports "${prefix}/models:${prefix}/fuel_models"),
  // a package's <name> wins over its folder's, CATKIN_IGNORE hides a folder, packages are not entered.
  write(dir_ + "/ws/src/folder_name/package.xml",
        "<package format=\"2\"><name>declared_name</name><export><gazebo_ros gazebo_model_path=\"${prefix}/a:"
        "${prefix}/b\"/></export></package>");
  write(dir_ + "/ws/src/folder_name/inner/package.xml", "<package format=\"2\"><name>inner</name></package>");
  write(dir_ + "/ws/src/ignored/package.xml", "<package format=\"2\"><name>ignored</name></package>");
  write(dir_ + "/ws/src/CATKIN_IGNORE_parent/CATKIN_IGNORE", "");
  write(dir_ + "/ws/src/CATKIN_IGNORE_parent/hidden/package.xml",
        "<package format=\"2\"><name>hidden</name></package>");
  write(dir_ + "/ws/src/ignored/CATKIN_IGNORE", "");
  const auto crawled = detail::rosPackages(dir_ + "/ws");
  ASSERT_EQ(crawled->by_name.size(), 1u);
  const detail::RosPackage& declared = crawled->by_name.at("declared_name");
  EXPECT_EQ(declared.gazebo_model_paths,
            (std::vector<std::string>{ dir_ + "/ws/src/folder_name/a", dir_ + "/ws/src/folder_name/b" }));
  EXPECT_TRUE(declared.gazebo_media_paths.empty());
}

TEST_F(GazeboPathsTest, SearchOrderIsGazebosThenMapBuildersAdditions)
{
  ScopedEnvironment environment(plainShell(GAZEBO_DATA));
  const ScopedEnvironment more({ { "GAZEBO_MODEL_PATH", dir_ + "/m1:" + dir_ + "/m2" },
                                 { "GAZEBO_RESOURCE_PATH", dir_ + "/r1" },
                                 { "SDF_PATH", dir_ + "/s1" } });
  const detail::GazeboPaths paths(dir_ + "/world");
  std::vector<std::string> expected_models = { home_.path() + "/.gazebo/models" };
  std::vector<std::string> expected_resources;
  for (const auto& entry : fs::directory_iterator("/usr/share"))  // Gazebo's own folders, where installed
  {
    const std::string name = entry.path().filename().string();
    if (name.compare(0, 6, "gazebo") == 0 && name.find("ros") == std::string::npos && entry.is_directory())
    {
      expected_resources.push_back(entry.path().string());
      if (fs::is_directory(entry.path() / "models"))
        expected_models.push_back((entry.path() / "models").string());
    }
  }
  for (const std::string& dir : std::vector<std::string>{ dir_ + "/m1", dir_ + "/m2", PACKAGE_DIR + "/models",
                                                          dir_ + "/s1", dir_ + "/world", detail::standInModelDir() })
    expected_models.push_back(dir);
  expected_resources.push_back(dir_ + "/r1");
  expected_resources.push_back(PACKAGE_DIR);
  EXPECT_EQ(paths.modelDirs(), expected_models);
  EXPECT_EQ(paths.resourceDirs(), expected_resources);
}

TEST_F(GazeboPathsTest, WorldPackageLoadsWithOnlyRosPackagePathSet)
{
  ScopedEnvironment environment(plainShell());
  const LoadedModel world = loadModel(PACKAGE_DIR + "/worlds/pkg.world");
  EXPECT_TRUE(world.warnings.empty()) << world.warnings.front();
  // The crate (through gazebo_model_path) at x = 2: [1.5, 2.5] x [-0.5, 0.5] x [0, 1], 12
  // triangles; the statue (file://models/... through gazebo_media_path) at x = -2:
  // [-2.25, -1.75] x [-0.25, 0.25] x [0, 2], 12 triangles; the stand-in ground plane at z = 0; the sun adds nothing.
  EXPECT_EQ(world.mesh.size(), 24u);
  EXPECT_EQ(world.mesh.bounds().min(), Eigen::Vector3d(-2.25, -0.5, 0));
  EXPECT_EQ(world.mesh.bounds().max(), Eigen::Vector3d(2.5, 0.5, 2));
  ASSERT_EQ(world.planes.size(), 1u);
  EXPECT_EQ(world.planes[0].point, Eigen::Vector3d::Zero());
  EXPECT_EQ(world.planes[0].normal, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(world.planes[0].source, "model 'ground_plane' link 'link' collision 'collision'");
}

TEST_F(GazeboPathsTest, WithoutTheExportsTheMediaPathMeshIsNotFound)
{
  // The same world with ROS_PACKAGE_PATH empty: model://test_crate_pkg is then on no path, so the
  // include is refused, naming it and the places searched (no working directory among them).
  ScopedEnvironment environment(plainShell(""));
  expectLoadError(PACKAGE_DIR + "/worlds/pkg.world",
                  { "<include> uri 'model://test_crate_pkg' cannot be resolved", home_.path() + "/.gazebo/models",
                    "no ROS package 'test_crate_pkg' on ROS_PACKAGE_PATH" });
}

TEST_F(GazeboPathsTest, FuelIncludesAndTheirMeshesComeFromTheFuelCache)
{
  // Two Fuel models cached as gz-fuel-tools caches them (fuel_cache.h): Crate in gz-sim's cache,
  // versions 1 (a 5 m box, not taken) and 2, whose mesh URI is the Fuel file URL FixPaths()
  // writes and which includes Pallet by the old host, cached by Ignition.
  ScopedEnvironment environment(plainShell(""));
  const std::string crate = home_.path() + "/.gz/fuel/fuel.gazebosim.org/openrobotics/models/crate/";
  writeBoxModel(crate, "1", 5.0);
  write(crate + "2/model.config",
        "<?xml version=\"1.0\"?><model><name>Crate</name><sdf version=\"1.6\">model.sdf</sdf>"
        "</model>");
  write(crate + "2/model.sdf",
        "<?xml version=\"1.0\"?><sdf version=\"1.6\"><model name=\"crate\"><static>true</static>"
        "<link name=\"link\"><collision name=\"c\"><geometry><mesh><uri>"
        "https://fuel.gazebosim.org/1.0/openrobotics/models/crate/2/files/meshes/crate.obj</uri></mesh></geometry>"
        "</collision></link><include><uri>https://fuel.ignitionrobotics.org/1.0/OpenRobotics/models/Pallet</uri>"
        "<pose>0 0 1 0 0 0</pose></include></model></sdf>");
  // The unit cube [0, 1]^3: 12 triangles.
  write(crate + "2/meshes/crate.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
        "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
        "f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
  // Pallet: a 2 m box on z = 0 (12 triangles), z [0, 2] in its frame.
  writeBoxModel(home_.path() + "/.ignition/fuel/fuel.ignitionrobotics.org/openrobotics/models/pallet", "1", 2.0);
  const std::string world = dir_ + "/fuel.world";
  write(world,
        "<?xml version=\"1.0\"?><sdf version=\"1.6\"><world name=\"w\"><include>"
        "<uri>https://fuel.gazebosim.org/1.0/OpenRobotics/models/Crate</uri><pose>10 0 0 0 0 0</pose>"
        "</include></world></sdf>");
  const LoadedModel loaded = loadModel(world);
  EXPECT_TRUE(loaded.warnings.empty()) << loaded.warnings.front();
  // The cube at x = 10: [10, 11] x [0, 1] x [0, 1]; the pallet 1 m up at x = 10: [9, 11] x [-1, 1] x [1, 3].
  EXPECT_EQ(loaded.mesh.size(), 24u);
  EXPECT_EQ(loaded.mesh.bounds().min(), Eigen::Vector3d(9, -1, 0));
  EXPECT_EQ(loaded.mesh.bounds().max(), Eigen::Vector3d(11, 1, 3));

  // A model not in the cache: refused, naming both cache folders and the download command.
  write(world,
        "<?xml version=\"1.0\"?><sdf version=\"1.6\"><world name=\"w\"><include>"
        "<uri>https://fuel.gazebosim.org/1.0/OpenRobotics/models/Missing</uri></include></world></sdf>");
  expectLoadError(world, { "<include> uri 'https://fuel.gazebosim.org/1.0/OpenRobotics/models/Missing' cannot be "
                           "resolved (not in the Fuel cache: looked for fuel.gazebosim.org/openrobotics/models/missing/"
                           "<highest version> in " +
                               home_.path() + "/.gz/fuel, " + home_.path() + "/.ignition/fuel;",
                           "`gz fuel download -u \"https://fuel.gazebosim.org/1.0/OpenRobotics/models/Missing\"`" });
}

TEST_F(GazeboPathsTest, StandInsForSunAndGroundPlaneMatchGazebosModels)
{
  ScopedEnvironment environment(plainShell(""));
  const std::string world = dir_ + "/w.world";
  write(world,
        "<?xml version=\"1.0\"?><sdf version=\"1.6\"><world name=\"w\"><include><uri>model://sun</uri>"
        "</include><include><uri>model://ground_plane</uri></include></world></sdf>");
  const LoadedModel collision = loadModel(world);
  EXPECT_TRUE(collision.mesh.empty());
  ASSERT_EQ(collision.planes.size(), 1u);
  EXPECT_EQ(collision.planes[0].normal, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(collision.planes[0].point.z(), 0.0);
  // Gazebo's ground plane is drawn 100 m x 100 m: the visual is that rectangle at z = 0.
  ModelLoadOptions visual;
  visual.geometry_source = GeometrySource::VISUAL;
  const LoadedModel drawn = loadModel(world, ModelPlacement(), visual);
  ASSERT_EQ(drawn.mesh.size(), 2u);
  EXPECT_EQ(drawn.mesh.bounds().min(), Eigen::Vector3d(-50, -50, 0));
  EXPECT_EQ(drawn.mesh.bounds().max(), Eigen::Vector3d(50, 50, 0));
}

TEST_F(GazeboPathsTest, AModelOnThePathWinsOverTheStandIn)
{
  // A ground_plane of the user's own on GAZEBO_MODEL_PATH (here: a 3 m box) is used instead.
  ScopedEnvironment environment(plainShell(""));
  const ScopedEnvironment models({ { "GAZEBO_MODEL_PATH", dir_ + "/models" } });
  writeBoxModel(dir_ + "/models", "ground_plane", 3.0);
  const std::string world = dir_ + "/worlds/w.world";
  write(world,
        "<?xml version=\"1.0\"?><sdf version=\"1.6\"><world name=\"w\"><include><uri>model://ground_plane"
        "</uri></include></world></sdf>");
  const LoadedModel loaded = loadModel(world);
  EXPECT_TRUE(loaded.planes.empty());
  EXPECT_EQ(loaded.mesh.bounds().max(), Eigen::Vector3d(1.5, 1.5, 3));
}

// ------------------------------------------------------------------ missing and unreadable meshes

TEST_F(GazeboPathsTest, WrongCaseMeshIsAWarningAndTheRestIsMapped)
{
  ScopedEnvironment environment(plainShell());
  const std::string path = PACKAGE_DIR + "/worlds/wrong_case.world";
  const LoadedModel world = loadModel(path);
  // Only the crate: [1.5, 2.5] x [-0.5, 0.5] x [0, 1].
  EXPECT_EQ(world.mesh.size(), 12u);
  EXPECT_EQ(world.mesh.bounds().min(), Eigen::Vector3d(1.5, -0.5, 0));
  EXPECT_EQ(world.mesh.bounds().max(), Eigen::Vector3d(2.5, 0.5, 1));
  ASSERT_EQ(world.warnings.size(), 1u);
  const std::string& warning = world.warnings[0];
  for (const std::string& fragment : std::vector<std::string>{
           path + ": model 'statue' link 'body' collision 'stone'", "mesh uri 'file://models/statue/meshes/Statue.OBJ'",
           "cannot be resolved (looked for 'models/statue/meshes/Statue.OBJ' in " + PACKAGE_DIR +
               "/worlds, then in the resource folders ",
           PACKAGE_DIR + " (each also under models/, media/models/ and Media/models/)",
           "(" + PACKAGE_DIR + "/models/statue/meshes/statue.obj exists, in another letter case)",
           "left out of the map, as Gazebo simulates the world without it" })
    EXPECT_NE(warning.find(fragment), std::string::npos) << "'" << fragment << "' not in: " << warning;
}

TEST_F(GazeboPathsTest, StrictWorldRefusesTheWrongCaseMesh)
{
  ScopedEnvironment environment(plainShell());
  ModelLoadOptions strict;
  strict.strict_world = true;
  expectLoadError(PACKAGE_DIR + "/worlds/wrong_case.world",
                  { "model 'statue' link 'body' collision 'stone'", "Statue.OBJ", "refused: strict_world is set" },
                  strict);
}

TEST_F(GazeboPathsTest, UnreadableMeshIsAWarningNamingTheReaderError)
{
  ScopedEnvironment environment(plainShell(""));
  write(dir_ + "/meshes/empty.stl", "");
  const std::string world = dir_ + "/w.world";
  write(world,
        "<?xml version=\"1.0\"?><sdf version=\"1.6\"><world name=\"w\">"
        "<model name=\"a\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry><box><size>1 1 "
        "1</size></box></geometry></collision></link></model>"
        "<model name=\"b\"><static>true</static><link name=\"l\"><collision name=\"c1\"><geometry><mesh><uri>"
        "meshes/empty.stl</uri></mesh></geometry></collision><collision name=\"c2\"><geometry><mesh><uri>"
        "meshes/empty.stl</uri></mesh></geometry></collision></link></model></world></sdf>");
  const LoadedModel loaded = loadModel(world);
  EXPECT_EQ(loaded.mesh.size(), 12u);
  // One warning per collision that uses it, each naming the loader's reason.
  ASSERT_EQ(loaded.warnings.size(), 2u);
  EXPECT_NE(loaded.warnings[0].find("collision 'c1': mesh uri 'meshes/empty.stl' cannot be read: "), std::string::npos)
      << loaded.warnings[0];
  EXPECT_NE(loaded.warnings[0].find("the file is empty"), std::string::npos) << loaded.warnings[0];
  EXPECT_NE(loaded.warnings[1].find("collision 'c2'"), std::string::npos) << loaded.warnings[1];
  ModelLoadOptions strict;
  strict.strict_world = true;
  expectLoadError(world, { "collision 'c1'", "the file is empty", "strict_world" }, strict);
}

TEST_F(GazeboPathsTest, AWorldWhoseOnlyMeshIsMissingHasNoGeometry)
{
  ScopedEnvironment environment(plainShell(""));
  const std::string world = dir_ + "/w.world";
  write(world,
        "<?xml version=\"1.0\"?><sdf version=\"1.6\"><world name=\"w\"><model name=\"b\"><static>true"
        "</static><link name=\"l\"><collision name=\"c\"><geometry><mesh><uri>meshes/gone.dae</uri></mesh>"
        "</geometry></collision></link></model></world></sdf>");
  // The error says why: the warning of the mesh left out.
  expectLoadError(world, { "no geometry to map",
                           "; 1 load warning(s), the first: model 'b' link 'l' collision 'c': "
                           "mesh uri 'meshes/gone.dae' cannot be resolved" });
}

// ------------------------------------------------------------------ URIs

TEST_F(GazeboPathsTest, ThreeSlashModelUrisResolveAsGazeboResolvesThem)
{
  // Gazebo appends what follows "model://" to each model folder, so model:///NAME/x is model://NAME/x.
  ScopedEnvironment environment(plainShell(""));
  const ScopedEnvironment models({ { "GAZEBO_MODEL_PATH", std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/sdf" } });
  const std::string world = dir_ + "/w.world";
  write(world,
        "<?xml version=\"1.0\"?><sdf version=\"1.6\"><world name=\"w\"><include><uri>model:///sdf_test_crate"
        "</uri></include><model name=\"m\"><static>true</static><pose>5 0 0 0 0 0</pose><link name=\"l\">"
        "<collision name=\"c\"><geometry><mesh><uri>model:///sdf_test_crate/meshes/wedge.obj</uri></mesh>"
        "</geometry></collision></link></model></world></sdf>");
  const LoadedModel loaded = loadModel(world);
  EXPECT_TRUE(loaded.warnings.empty()) << loaded.warnings.front();
  // The crate (its wedge scaled 0.5) at the origin and the plain wedge (x, y in [-0.5, 0.5], z in
  // [0, 1]) at x = 5: 8 triangles each.
  EXPECT_EQ(loaded.mesh.size(), 16u);
  EXPECT_EQ(loaded.mesh.bounds().min(), Eigen::Vector3d(-0.25, -0.5, 0));
  EXPECT_EQ(loaded.mesh.bounds().max(), Eigen::Vector3d(5.5, 0.5, 1));
  std::string searched;
  EXPECT_EQ(detail::GazeboPaths(dir_).resolve("model:///sdf_test_crate/meshes/wedge.obj", dir_, searched),
            std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/sdf/sdf_test_crate/meshes/wedge.obj");
}

TEST_F(GazeboPathsTest, AFolderInTheWorkingDirectoryNeverShadowsAModel)
{
  // The working directory holds "shadowed" (a 5 m box) and "only_here" (a 4 m box); the model path
  // holds "shadowed" as a 1 m box. Gazebo finds the 1 m box, and never "only_here".
  ScopedEnvironment environment(plainShell(""));
  const ScopedEnvironment models({ { "GAZEBO_MODEL_PATH", dir_ + "/models" } });
  writeBoxModel(dir_ + "/models", "shadowed", 1.0);
  writeBoxModel(dir_ + "/cwd", "shadowed", 5.0);
  writeBoxModel(dir_ + "/cwd", "only_here", 4.0);
  const std::string world = dir_ + "/worlds/w.world";
  write(world,
        "<?xml version=\"1.0\"?><sdf version=\"1.6\"><world name=\"w\"><include><uri>model://shadowed</uri>"
        "</include></world></sdf>");
  const std::string other = dir_ + "/worlds/other.world";
  write(other,
        "<?xml version=\"1.0\"?><sdf version=\"1.6\"><world name=\"w\"><include><uri>model://only_here"
        "</uri></include></world></sdf>");
  const ScopedWorkingDirectory cwd(dir_ + "/cwd");
  const LoadedModel loaded = loadModel(world);
  EXPECT_EQ(loaded.mesh.bounds().max(), Eigen::Vector3d(0.5, 0.5, 1));
  expectLoadError(other, { "<include> uri 'model://only_here' cannot be resolved" });
}

TEST_F(GazeboPathsTest, FileUrisAreFoundThroughGazeboResourcePath)
{
  // file://media/... relative to a GAZEBO_RESOURCE_PATH folder, and below its "models" suffix.
  ScopedEnvironment environment(plainShell(""));
  const ScopedEnvironment resources({ { "GAZEBO_RESOURCE_PATH", dir_ + "/nothing:" + dir_ + "/res" } });
  write(dir_ + "/res/media/a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write(dir_ + "/res/models/b/b.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const detail::GazeboPaths paths(dir_ + "/world");
  std::string searched;
  EXPECT_EQ(paths.resolve("file://media/a.obj", dir_ + "/world", searched), dir_ + "/res/media/a.obj");
  EXPECT_EQ(paths.resolve("b/b.obj", dir_ + "/world", searched), dir_ + "/res/models/b/b.obj");
  EXPECT_EQ(paths.resolve("file://media/c.obj", dir_ + "/world", searched), "");
  std::string folders;  // Gazebo's own folders first where it is installed, then these two
  for (const std::string& dir : paths.resourceDirs())
    folders += (folders.empty() ? "" : ", ") + dir;
  EXPECT_NE(folders.find(dir_ + "/nothing, " + dir_ + "/res"), std::string::npos) << folders;
  EXPECT_EQ(searched, "looked for 'media/c.obj' in " + dir_ + "/world, then in the resource folders " + folders +
                          " (each also under models/, media/models/ and Media/models/)");
}

// ------------------------------------------------------------------ world names

TEST_F(GazeboPathsTest, WorldNamesResolveAsGzserverResolvesThem)
{
  // "worlds/empty.world" (gazebo_ros's default world_name) is looked up in the resource folders.
  ScopedEnvironment environment(plainShell(""));
  const ScopedEnvironment resources({ { "GAZEBO_RESOURCE_PATH", dir_ + "/res" } });
  write(dir_ + "/res/worlds/tiny.world", "<sdf version=\"1.6\"><world name=\"tiny\"/></sdf>");
  const ScopedWorkingDirectory cwd(home_.path());
  EXPECT_EQ(resolveModelFileName("worlds/tiny.world"), dir_ + "/res/worlds/tiny.world");
  EXPECT_EQ(resolveModelFileName("worlds/none.world"), "worlds/none.world");
  // An existing relative path is kept (it is relative to the working directory, as for gzserver).
  write(home_.path() + "/worlds/tiny.world", "<sdf version=\"1.6\"><world name=\"tiny\"/></sdf>");
  EXPECT_EQ(resolveModelFileName("worlds/tiny.world"), "worlds/tiny.world");
  fs::remove_all(home_.path() + "/worlds");
}

TEST_F(GazeboPathsTest, WorldNamesResolveThroughTheMediaPathExport)
{
  ScopedEnvironment environment(plainShell());
  const ScopedWorkingDirectory cwd(home_.path());
  EXPECT_EQ(resolveModelFileName("worlds/pkg.world"), PACKAGE_DIR + "/worlds/pkg.world");
}

}  // namespace
}  // namespace map_builder::core
