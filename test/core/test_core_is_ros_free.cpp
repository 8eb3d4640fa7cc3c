// The core must build without ROS: no ROS header in include/map_builder/core or src/core, and the
// collision/loader libraries stay behind the public headers (HOUSE_STYLE "The shape of the package").
#include <gtest/gtest.h>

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

TEST(CoreIsRosFree, NoRosHeaders)
{
  for (const char* folder : { "include/map_builder/core", "src/core" })
  {
    std::size_t files = 0;
    const std::vector<std::string> hits = includesMatching(SOURCE_DIR / folder, ROS_INCLUDE, files);
    EXPECT_GT(files, 5u) << folder << " looks empty: wrong source path?";
    for (const std::string& hit : hits)
      ADD_FAILURE() << "ROS header in the core: " << hit;
  }
}

TEST(CoreIsRosFree, PublicHeadersExposeOnlyStdEigenOctomap)
{
  const std::regex hidden(R"(#\s*include\s*[<"](fcl/|assimp/|Inventor/|sdf/|zlib))");
  std::size_t files = 0;
  for (const std::string& hit : includesMatching(SOURCE_DIR / "include/map_builder/core", hidden, files))
    ADD_FAILURE() << "library header in a public core header: " << hit;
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
