// A grid of more cells than max_dense_cells (20000 in tiled_grid.test) through the running node:
// built tile by tile, its latched 2D map and OctoMaps and the octomap_binary service must equal
// those of a dense build of the same model and grid made here with the core, grid_3d must stay
// the last dense grid's, the markers must cover exactly the dense grid's occupied cells, map_output
// must be refused, and save_map must write every file but the .binvox. max_cells is given as
// 3.0e9, as a grid beyond 32-bit XmlRpc integers must be.
#include <gtest/gtest.h>
#include <map_builder/Grid3D.h>
#include <map_builder/MapOutput.h>
#include <map_builder/SaveMap.h>
#include <map_builder/SetGrid.h>
#include <nav_msgs/OccupancyGrid.h>
#include <octomap_msgs/GetOctomap.h>
#include <octomap_msgs/Octomap.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "map_builder/build/map_building.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/map_builder_config.h"
#include "map_builder/ros/msg_conversions.h"
#include "map_builder/ros/ros_params.h"
#include "node_test_clients.h"

namespace
{
using map_builder::SetGrid;
namespace core = map_builder::core;
using map_builder::test::callSetGrid;
using map_builder::test::countCellsInCubes;
using map_builder::test::waitForLatched;

constexpr std::uint64_t MAX_DENSE_CELLS = 20000;  // as tiled_grid.test sets it

const core::LoadedModel& sampleWorld()
{
  static const core::LoadedModel model =
      core::loadModel(ros::package::getPath("map_builder") + "/models/" + core::DEFAULT_MODEL_FILE);
  return model;
}

/// The sample world's bounds plus two cells, the origin `shift` cells off the lattice.
SetGrid::Request gridAt(double g, double shift)
{
  const Eigen::AlignedBox3d box = sampleWorld().mesh.bounds();
  SetGrid::Request request;
  request.grid_size = g;
  request.origin_x = (std::floor(box.min().x() / g) - 2.0 + shift) * g;
  request.origin_y = (std::floor(box.min().y() / g) - 2.0 + shift) * g;
  request.origin_z = shift * g;
  request.grid_number_x = std::int16_t(std::ceil(box.sizes().x() / g) + 4);
  request.grid_number_y = std::int16_t(std::ceil(box.sizes().y() / g) + 4);
  request.grid_number_z_hi = std::int16_t(std::ceil(box.max().z() / g) + 2);
  request.grid_number_z_lo = std::int16_t(std::ceil(-box.min().z() / g) + 2);
  return request;
}

bool contains(const std::string& text, const std::string& part)
{
  return text.find(part) != std::string::npos;
}

/// How many cubes of `markers` (after its DELETEALL) hold each cell centre of `spec`.
std::vector<int> cubesPerCell(const visualization_msgs::MarkerArray& markers, const core::GridSpec& spec,
                              std::size_t& cubes)
{
  std::vector<int> covered(spec.cellCount(), 0);
  cubes = 0;
  for (std::size_t m = 1; m < markers.markers.size(); ++m)
  {
    const visualization_msgs::Marker& list = markers.markers[m];
    EXPECT_EQ(list.type, visualization_msgs::Marker::CUBE_LIST);
    cubes += list.points.size();
    countCellsInCubes(list, spec, covered);
  }
  return covered;
}

TEST(TiledGrid, MaxCellsBeyond32BitsIsReadFromADouble)
{
  EXPECT_EQ(map_builder::loadConfig(ros::NodeHandle("/map_builder")).max_cells, 3000000000u);
}

TEST(TiledGrid, LargeGridIsBuiltInTilesAndEqualsTheDenseMaps)
{
  // First a grid that fits: grid_3d and the cubes are published.
  const SetGrid::Request small = gridAt(0.25, 0.37);
  const core::GridSpec small_spec = map_builder::fromSetGridRequest(small);
  ASSERT_LE(small_spec.cellCount(), MAX_DENSE_CELLS);
  const SetGrid::Response dense_response = callSetGrid(small);
  ASSERT_TRUE(dense_response.success) << dense_response.message;
  EXPECT_FALSE(contains(dense_response.message, "tile by tile")) << dense_response.message;
  auto first_grid = waitForLatched<map_builder::Grid3D>("grid_3d");
  ASSERT_TRUE(first_grid);
  EXPECT_EQ(first_grid->data.size(), small_spec.cellCount());

  // Then one over max_dense_cells, in generic position.
  const SetGrid::Request large = gridAt(0.05, 0.37);
  const core::GridSpec spec = map_builder::fromSetGridRequest(large);
  ASSERT_GT(spec.cellCount(), 20 * MAX_DENSE_CELLS);
  const SetGrid::Response response = callSetGrid(large);
  ASSERT_TRUE(response.success) << response.message;
  EXPECT_TRUE(contains(response.message, "built tile by tile")) << response.message;
  EXPECT_TRUE(contains(response.message, "max_dense_cells = 20000")) << response.message;
  EXPECT_TRUE(contains(response.message, "grid_3d")) << response.message;
  EXPECT_TRUE(contains(response.message, "map_output refused")) << response.message;
  EXPECT_FALSE(response.probability_reused);

  // The dense build of the same grid, here, with the core.
  core::BuildOptions options;
  options.max_dense_cells = spec.cellCount();
  const core::BuiltMaps dense = core::buildMaps(sampleWorld().mesh, spec, options);
  ASSERT_FALSE(dense.tiled);
  EXPECT_EQ(response.occupied_cells_3d, dense.occupied_3d);
  EXPECT_EQ(response.occupied_cells_2d, dense.occupied_2d);
  ASSERT_GT(dense.occupied_3d, 1000u);

  auto map = waitForLatched<nav_msgs::OccupancyGrid>("map");
  ASSERT_TRUE(map);
  EXPECT_EQ(map->info.width, std::uint32_t(spec.nx()));
  ASSERT_EQ(map->data.size(), dense.map2d.size());
  for (std::size_t c = 0; c < dense.map2d.size(); ++c)
    ASSERT_EQ(map->data[c], dense.map2d[c] ? 100 : 0) << "2D cell " << c;

  auto binary = waitForLatched<octomap_msgs::Octomap>("octomap_binary");
  ASSERT_TRUE(binary);
  EXPECT_TRUE(binary->binary);
  EXPECT_EQ(binary->resolution, spec.grid_size);
  EXPECT_TRUE(binary->data == dense.octomap.binary);
  auto full = waitForLatched<octomap_msgs::Octomap>("octomap_full");
  ASSERT_TRUE(full);
  EXPECT_FALSE(full->binary);
  EXPECT_TRUE(full->data == dense.octomap.full);
  ros::NodeHandle nh;
  octomap_msgs::GetOctomap get;
  ASSERT_TRUE(ros::service::call(nh.resolveName("octomap_binary"), get));
  EXPECT_TRUE(get.response.map.data == dense.octomap.binary);

  // grid_3d still holds the small grid; the markers, read from the OctoMap, show the large one: in
  // generic position no cell centre lies on a cube face, and with fewer occupied cells than
  // max_marker_cubes (the default) every occupied cell is in one cube and no free cell in any.
  auto grid = waitForLatched<map_builder::Grid3D>("grid_3d");
  ASSERT_TRUE(grid);
  EXPECT_EQ(grid->header.stamp, first_grid->header.stamp);
  EXPECT_EQ(grid->data.size(), small_spec.cellCount());
  auto markers = waitForLatched<visualization_msgs::MarkerArray>("occupied_cells_vis_array");
  ASSERT_TRUE(markers);
  ASSERT_GE(markers->markers.size(), 2u);
  EXPECT_EQ(markers->markers[0].action, visualization_msgs::Marker::DELETEALL);
  EXPECT_EQ(markers->markers[0].header.stamp, map->header.stamp);
  ASSERT_LT(dense.occupied_3d, core::MapBuilderConfig().max_marker_cubes);
  std::size_t cubes = 0;
  const std::vector<int> covered = cubesPerCell(*markers, spec, cubes);
  std::size_t occupied_uncovered = 0, covered_twice = 0, free_covered = 0;
  for (std::size_t n = 0; n < covered.size(); ++n)
  {
    occupied_uncovered += dense.grid.cells()[n] && covered[n] == 0;
    covered_twice += covered[n] > 1;
    free_covered += !dense.grid.cells()[n] && covered[n] > 0;
  }
  EXPECT_EQ(occupied_uncovered, 0u);
  EXPECT_EQ(covered_twice, 0u);
  EXPECT_EQ(free_covered, 0u);
  EXPECT_LE(cubes, dense.occupied_3d);

  // map_output has no dense grid to archive for.
  map_builder::MapOutput output;
  output.request.value = { 0.5f };
  output.request.num = 1;
  ASSERT_TRUE(ros::service::call(nh.resolveName("map_output"), output));
  EXPECT_FALSE(output.response.success);
  EXPECT_TRUE(contains(output.response.message, "tile by tile")) << output.response.message;
  EXPECT_TRUE(contains(output.response.message, std::to_string(spec.cellCount()))) << output.response.message;
  EXPECT_TRUE(output.response.archive_path.empty());

  // save_map writes every file but the .binvox, the OctoMaps as the dense payloads.
  const std::string directory = "/tmp/map_builder_rostest_tiled/saved";
  std::filesystem::remove_all(directory);
  map_builder::SaveMap save;
  save.request.directory = directory;
  save.request.basename = "tiled";
  ASSERT_TRUE(ros::service::call(nh.resolveName("save_map"), save));
  ASSERT_TRUE(save.response.success) << save.response.message;
  std::vector<std::string> names;
  for (const std::string& file : save.response.files)
    names.push_back(std::filesystem::path(file).filename().string());
  EXPECT_EQ(names, (std::vector<std::string>{ "tiled.pgm", "tiled.yaml", "tiled.bt", "tiled.ot", "tiled.png" }));
  EXPECT_FALSE(std::filesystem::exists(directory + "/tiled.binvox"));
  EXPECT_EQ(std::filesystem::file_size(directory + "/tiled.ot") > dense.octomap.full.size(), true);

  // A grid that fits again is dense: grid_3d follows it.
  const SetGrid::Response again = callSetGrid(small);
  ASSERT_TRUE(again.success) << again.message;
  auto last_grid = waitForLatched<map_builder::Grid3D>("grid_3d");
  ASSERT_TRUE(last_grid);
  EXPECT_GT(last_grid->header.stamp, first_grid->header.stamp);
  output.request.value.assign(small_spec.cellCount(), 0.25f);
  output.request.num = int(small_spec.cellCount());
  ASSERT_TRUE(ros::service::call(nh.resolveName("map_output"), output));
  EXPECT_TRUE(output.response.success) << output.response.message;
}

}  // namespace

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_tiled_grid");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
