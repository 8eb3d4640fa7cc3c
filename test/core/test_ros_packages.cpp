// findRosPackage() against rospack's rules (ros/rospack src/rospack.cpp, crawlDetail() and
// addStackage()), on package trees built in a temporary folder: the path's order, the first
// package of a name, CATKIN_IGNORE, rospack_nosubdirs, package.xml and manifest.xml as regular
// files only, metapackages, <name> white space, hidden folders, depth, links, a crawl again for a
// name the cached crawl lacks.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "loaders/internal/ros_packages.h"
#include "map_builder/loaders/ros_packages.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;

class RosPackagesTest : public ::testing::Test
{
protected:
  /// Writes `text` to `dir_/relative`, creating its folders.
  void write(const std::string& relative, const std::string& text = "") const
  {
    const fs::path path = fs::path(dir_) / relative;
    fs::create_directories(path.parent_path());
    std::ofstream(path) << text;
  }
  /// A package.xml naming `name` in `dir_/folder`.
  void package(const std::string& folder, const std::string& name, const std::string& extra = "") const
  {
    write(folder + "/package.xml", "<package format=\"2\"><name>" + name + "</name>" + extra + "</package>");
  }
  /// findRosPackage() with ROS_PACKAGE_PATH set to `path` (':'-separated folders below dir_).
  std::string find(const std::string& name, const std::string& path) const
  {
    std::string value;
    std::size_t begin = 0;
    for (std::size_t colon; begin <= path.size(); begin = colon + 1)
    {
      colon = path.find(':', begin);
      if (colon == std::string::npos)
        colon = path.size();
      value += (value.empty() ? "" : ":") + dir_ + "/" + path.substr(begin, colon - begin);
    }
    const test::ScopedEnv ros_package_path("ROS_PACKAGE_PATH", value);
    return findRosPackage(name);
  }

  const test::TempDir temp_{ "map_builder_ros_packages" };
  const std::string dir_ = temp_.path();
};

TEST_F(RosPackagesTest, TheFirstPackageOfANameWinsInPathOrder)
{
  package("a/src/dup", "dup");
  package("b/dup", "dup");
  EXPECT_EQ(find("dup", "a:b"), dir_ + "/a/src/dup");
  EXPECT_EQ(find("dup", "b:a"), dir_ + "/b/dup");
  // Within one folder, sub-folders in name order.
  package("c/2_second", "twice");
  package("c/1_first", "twice");
  EXPECT_EQ(find("twice", "c"), dir_ + "/c/1_first");
  // The path's own folder may be the package.
  EXPECT_EQ(find("dup", "b/dup"), dir_ + "/b/dup");
  EXPECT_EQ(find("nothing", "a:b"), "");
}

TEST_F(RosPackagesTest, TheNameIsPackageXmlsCollapsedAsTinyXmlReadsIt)
{
  package("ws/folder_name", "\n    declared_name\n  ");
  EXPECT_EQ(find("declared_name", "ws"), dir_ + "/ws/folder_name");
  EXPECT_EQ(find("folder_name", "ws"), "");
  // No <name>, or an empty one: the folder's name.
  write("ws/nameless/package.xml", "<package format=\"2\"></package>");
  write("ws/empty_name/package.xml", "<package format=\"2\"><name></name></package>");
  EXPECT_EQ(find("nameless", "ws"), dir_ + "/ws/nameless");
  EXPECT_EQ(find("empty_name", "ws"), dir_ + "/ws/empty_name");
}

TEST_F(RosPackagesTest, CatkinIgnoreAndNosubdirsCountAsRegularFilesOnly)
{
  write("ws/ignored/CATKIN_IGNORE");
  package("ws/ignored/inside", "ignored_inside");
  package("ws/ignored_package", "ignored_package");
  write("ws/ignored_package/CATKIN_IGNORE");
  write("ws/stop/rospack_nosubdirs");
  package("ws/stop/below", "below_nosubdirs");
  // A folder of that name is no marker for rospack (is_regular_file()).
  fs::create_directories(dir_ + "/ws/dir_marker/CATKIN_IGNORE");
  fs::create_directories(dir_ + "/ws/dir_marker/rospack_nosubdirs");
  package("ws/dir_marker/pkg", "behind_folder_markers");
  EXPECT_EQ(find("ignored_inside", "ws"), "");
  EXPECT_EQ(find("ignored_package", "ws"), "");
  EXPECT_EQ(find("below_nosubdirs", "ws"), "");
  EXPECT_EQ(find("behind_folder_markers", "ws"), dir_ + "/ws/dir_marker/pkg");
}

TEST_F(RosPackagesTest, APackageFolderIsNotEnteredAndManifestsAreRegularFiles)
{
  package("ws/outer", "outer");
  package("ws/outer/inner", "inner");
  EXPECT_EQ(find("outer", "ws"), dir_ + "/ws/outer");
  EXPECT_EQ(find("inner", "ws"), "");
  // A folder named package.xml makes no package: its parent is entered.
  fs::create_directories(dir_ + "/ws/not_a_package/package.xml");
  package("ws/not_a_package/real", "real");
  EXPECT_EQ(find("not_a_package", "ws"), "");
  EXPECT_EQ(find("real", "ws"), dir_ + "/ws/not_a_package/real");
}

TEST_F(RosPackagesTest, RosbuildManifestNamesThePackageAfterItsFolder)
{
  write("ws/dry_folder/manifest.xml", "<package><description>rosbuild</description></package>");
  // manifest.xml is looked for first: beside a package.xml, the folder's name still wins.
  write("ws/both/manifest.xml", "<package/>");
  package("ws/both", "wet_name");
  package("ws/dry_folder/nested", "nested_in_dry");
  EXPECT_EQ(find("dry_folder", "ws"), dir_ + "/ws/dry_folder");
  EXPECT_EQ(find("both", "ws"), dir_ + "/ws/both");
  EXPECT_EQ(find("wet_name", "ws"), "");
  EXPECT_EQ(find("nested_in_dry", "ws"), "");
}

TEST_F(RosPackagesTest, AMetapackageIsNoPackageAndIsNotEntered)
{
  package("ws/meta", "meta", "<export><metapackage/></export>");
  package("ws/meta/member", "member");
  package("ws2/meta", "meta");
  EXPECT_EQ(find("meta", "ws"), "");
  EXPECT_EQ(find("member", "ws"), "");
  // rospack then finds the next package of that name.
  EXPECT_EQ(find("meta", "ws:ws2"), dir_ + "/ws2/meta");
}

TEST_F(RosPackagesTest, HiddenFoldersAreSkippedDeepOnesFoundLinksFollowedOnce)
{
  package("ws/.hidden/pkg", "hidden_pkg");
  EXPECT_EQ(find("hidden_pkg", "ws"), "");
  std::string deep = "ws";
  for (int level = 0; level < 30; ++level)
    deep += "/d" + std::to_string(level);
  package(deep, "deep_pkg");
  EXPECT_EQ(find("deep_pkg", "ws"), dir_ + "/" + deep);

  package("elsewhere/linked", "linked_pkg");
  fs::create_directories(dir_ + "/links");
  fs::create_directory_symlink(dir_ + "/elsewhere", dir_ + "/links/to_elsewhere");
  fs::create_directory_symlink(dir_ + "/links", dir_ + "/links/loop");  // a cycle ends, it does not hang
  EXPECT_EQ(find("linked_pkg", "links"), dir_ + "/links/to_elsewhere/linked");
}

TEST_F(RosPackagesTest, ANameMissingFromTheCachedCrawlIsCrawledFor)
{
  package("ws/first", "first");
  EXPECT_EQ(find("first", "ws"), dir_ + "/ws/first");
  // Made after the crawl was cached: rospack's findWithRecrawl() finds it, so must this.
  package("ws/later", "later");
  EXPECT_EQ(find("later", "ws"), dir_ + "/ws/later");
  const test::ScopedEnv ros_package_path("ROS_PACKAGE_PATH", dir_ + "/ws");
  EXPECT_EQ(detail::rosPackages(dir_ + "/ws")->by_name.count("later"), 1u);
}

}  // namespace
}  // namespace map_builder::core
