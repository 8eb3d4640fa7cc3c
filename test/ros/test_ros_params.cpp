// resolveModelPath(): a package:// map_model is found by the core's resolver (core::findRosPackage(),
// rospack's rules), the same one the worlds and robots the core loads go through.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "../core/test_helpers.h"
#include "map_builder/loaders/ros_packages.h"
#include "map_builder/ros/ros_params.h"
#include "map_builder/util/errors.h"

namespace map_builder
{
namespace
{
namespace fs = std::filesystem;

void writePackage(const std::string& dir, const std::string& name, const std::string& extra = "")
{
  fs::create_directories(dir);
  std::ofstream(dir + "/package.xml") << "<package format=\"2\"><name>" << name << "</name>" << extra << "</package>";
}

TEST(ResolveModelPath, PackageUrisGoThroughTheCoresResolver)
{
  const core::test::TempDir dir("map_builder_ros_params");
  writePackage(dir.file("ws/src/world_pkg"), "world_pkg");
  writePackage(dir.file("ws/src/meta_pkg"), "meta_pkg", "<export><metapackage/></export>");
  writePackage(dir.file("other/world_pkg"), "world_pkg");
  const core::test::ScopedEnv path("ROS_PACKAGE_PATH", dir.file("ws") + ":" + dir.file("other"));

  EXPECT_EQ(resolveModelPath("package://world_pkg/worlds/a.world"), dir.file("ws/src/world_pkg") + "/worlds/a.world");
  EXPECT_EQ(resolveModelPath("package://world_pkg"), dir.file("ws/src/world_pkg"));
  EXPECT_EQ(resolveModelPath("package://world_pkg/x.wrl"), core::findRosPackage("world_pkg") + "/x.wrl");
  // A metapackage is no package to rospack, and so none here either.
  for (const std::string& unknown : { "package://meta_pkg/a.world", "package://no_such_pkg/a.world" })
  {
    try
    {
      resolveModelPath(unknown);
      ADD_FAILURE() << unknown << " resolved";
    }
    catch (const core::ParameterError& e)
    {
      const std::string package = unknown.substr(10, unknown.find('/', 10) - 10);
      EXPECT_EQ(std::string(e.what()), "invalid parameter ~map_model = " + unknown + ": ROS package '" + package +
                                           "' not found on ROS_PACKAGE_PATH");
    }
  }
}

}  // namespace
}  // namespace map_builder
