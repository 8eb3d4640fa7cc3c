// The core must build without ROS: no ROS header in its stage folders, the collision/loader
// libraries stay behind the public headers, and each library includes only what it links
// (doc/layout.md: map_builder_maps needs Eigen, OctoMap and zlib; FCL is map_builder_reference's).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace
{
namespace fs = std::filesystem;

// Every `#include` line of the files below `folder`, as "file:line: text".
std::vector<std::string> includesMatching(const fs::path& folder, const std::regex& pattern, std::size_t& files)
{
  std::vector<std::string> hits;
  for (const auto& entry : fs::recursive_directory_iterator(folder))
  {
    if (!entry.is_regular_file())
      continue;
    ++files;
    std::ifstream in(entry.path());
    std::string line;
    for (int number = 1; std::getline(in, line); ++number)
      if (std::regex_search(line, pattern))
        hits.push_back(entry.path().string() + ":" + std::to_string(number) + ": " + line);
  }
  return hits;
}

const fs::path SOURCE_DIR(MAP_BUILDER_SOURCE_DIR);
const std::regex ROS_INCLUDE(
    R"(#\s*include\s*[<"](ros/|nodelet/|pluginlib/|roscpp|rosconsole|[a-z_]+_msgs/|map_builder/[A-Z]))");

/// The stage folders of the ROS-free core (everything but src/ros, src/nodes and the ROS headers).
const std::vector<std::string> CORE_STAGES = { "geometry", "loaders", "voxel", "reference",
                                               "octomap",  "build",   "io",    "util" };
/// The stages of the map_builder_maps library.
const std::vector<std::string> MAPS_STAGES = { "geometry", "voxel", "octomap", "build", "io", "util" };

std::vector<fs::path> coreFolders(const std::vector<std::string>& stages, bool with_public = true)
{
  std::vector<fs::path> folders;
  for (const std::string& stage : stages)
  {
    folders.push_back(SOURCE_DIR / "src" / stage);
    if (with_public && fs::exists(SOURCE_DIR / "include/map_builder" / stage))
      folders.push_back(SOURCE_DIR / "include/map_builder" / stage);
  }
  return folders;
}

TEST(CoreIsRosFree, NoRosHeaders)
{
  for (const fs::path& folder : coreFolders(CORE_STAGES))
  {
    std::size_t files = 0;
    if (!fs::exists(folder))
      continue;  // src/util may hold nothing yet in a partial checkout
    const std::vector<std::string> hits = includesMatching(folder, ROS_INCLUDE, files);
    EXPECT_GT(files, 0u) << folder << " looks empty: wrong source path?";
    for (const std::string& hit : hits)
      ADD_FAILURE() << "ROS header in the core: " << hit;
  }
}

TEST(CoreIsRosFree, PublicHeadersExposeOnlyStdEigenOctomap)
{
  const std::regex hidden(R"(#\s*include\s*[<"](fcl/|assimp/|Inventor/|sdf/|urdf|gdal|FreeImage|tinyxml|zlib))");
  std::size_t files = 0;
  for (const std::string& stage : CORE_STAGES)
    if (fs::exists(SOURCE_DIR / "include/map_builder" / stage))
      for (const std::string& hit : includesMatching(SOURCE_DIR / "include/map_builder" / stage, hidden, files))
        ADD_FAILURE() << "library header in a public core header: " << hit;
  EXPECT_GT(files, 15u);
}

TEST(CoreIsRosFree, MapsLibraryIncludesNoLoaderOrFcl)
{
  // map_builder_maps links Eigen, OctoMap and zlib only: no parser, no FCL, no loader header.
  const std::regex loader(
      R"(#\s*include\s*[<"](fcl/|assimp/|Inventor/|sdf/|urdf|gdal|FreeImage|tinyxml|console_bridge|)"
      R"(map_builder/loaders/|map_builder/reference/|loaders/|reference/))");
  std::size_t files = 0;
  for (const fs::path& folder : coreFolders(MAPS_STAGES))
    if (fs::exists(folder))
      for (const std::string& hit : includesMatching(folder, loader, files))
        ADD_FAILURE() << "map_builder_maps includes what it does not link: " << hit;
  EXPECT_GT(files, 20u);
}

TEST(CoreIsRosFree, FclOnlyInTheReferenceLibrary)
{
  const std::regex fcl(R"(#\s*include\s*[<"]fcl/)");
  std::vector<std::string> stages = CORE_STAGES;
  stages.erase(std::find(stages.begin(), stages.end(), "reference"));
  std::size_t files = 0;
  for (const fs::path& folder : coreFolders(stages))
    if (fs::exists(folder))
      for (const std::string& hit : includesMatching(folder, fcl, files))
        ADD_FAILURE() << "FCL outside src/reference: " << hit;
  for (const char* folder : { "src/ros", "src/nodes", "src/tools" })
    for (const std::string& hit : includesMatching(SOURCE_DIR / folder, fcl, files))
      ADD_FAILURE() << "FCL outside src/reference: " << hit;
}

TEST(CoreIsRosFree, TheScanFindsAnInjectedInclude)
{
  // The patterns above must match the lines they are meant to catch.
  const fs::path folder = fs::temp_directory_path() / "map_builder_ros_free_probe";
  fs::create_directories(folder);
  std::ofstream(folder / "probe.h") << "#pragma once\n#include <ros/ros.h>\n#include <nav_msgs/OccupancyGrid.h>\n"
                                    << "#include \"map_builder/SetGrid.h\"\n#include <fcl/fcl.h>\n";
  std::size_t files = 0;
  EXPECT_EQ(includesMatching(folder, ROS_INCLUDE, files).size(), 3u);
  fs::remove_all(folder);
}

}  // namespace
