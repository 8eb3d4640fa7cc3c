// Talks to a running map_builder (node or nodelet, per the .test file) through real service
// clients and latched subscriptions, and checks every map against an independent computation:
// the FCL reference voxeliser on the same model, on a grid in generic position (doc/contract.md section 2).
#include <geometry_msgs/PointStamped.h>
#include <gtest/gtest.h>
#include <map_builder/Grid3D.h>
#include <map_builder/SetGrid.h>
#include <nav_msgs/GetMap.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/OccupancyGrid.h>
#include <octomap_msgs/GetOctomap.h>
#include <octomap_msgs/Octomap.h>
#include <octomap_msgs/conversions.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <ros/service_traits.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <limits>
#include <memory>
#include <string>

#include "map_builder/loaders/model_loader.h"
#include "map_builder/map_builder_config.h"
#include "map_builder/reference/fcl_voxelizer.h"
#include "map_builder/ros/msg_conversions.h"
#include "map_builder/voxel/voxelizer.h"
#include "node_test_clients.h"

namespace
{
using map_builder::SetGrid;
namespace core = map_builder::core;
using map_builder::test::callSetGrid;
using map_builder::test::countCellsInCubes;
using map_builder::test::waitForLatched;

// The grid every check uses: the sample world's bounds, origin off the g lattice by 0.37 g.
SetGrid::Request testGrid()
{
  static const core::LoadedModel model =
      core::loadModel(ros::package::getPath("map_builder") + "/models/" + core::DEFAULT_MODEL_FILE);
  const Eigen::AlignedBox3d box = model.mesh.bounds();
  const double g = 0.1;
  SetGrid::Request request;
  request.grid_size = g;
  request.origin_x = box.min().x() - 2.0 * g + 0.37 * g;
  request.origin_y = box.min().y() - 2.0 * g + 0.37 * g;
  request.origin_z = 0.37 * g;
  request.grid_number_x = std::int16_t(std::ceil(box.sizes().x() / g) + 4);
  request.grid_number_y = std::int16_t(std::ceil(box.sizes().y() / g) + 4);
  request.grid_number_z_hi = std::int16_t(std::ceil(box.max().z() / g) + 2);
  request.grid_number_z_lo = std::int16_t(std::ceil(-box.min().z() / g) + 2);
  return request;
}

// The reference grid for testGrid(), computed once.
const core::DenseGrid& referenceGrid()
{
  static const core::DenseGrid grid = []
  {
    const core::LoadedModel model =
        core::loadModel(ros::package::getPath("map_builder") + "/models/" + core::DEFAULT_MODEL_FILE);
    return core::ReferenceVoxelizer().voxelize(model.mesh, map_builder::fromSetGridRequest(testGrid()));
  }();
  return grid;
}

std::string formatDouble(double value)
{
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  return buffer;
}

TEST(MapBuilderRos, PositionalRosserviceCallBuildsTheGrid)
{
  const SetGrid::Request r = testGrid();
  ros::NodeHandle nh;
  ASSERT_TRUE(ros::service::waitForService(nh.resolveName("set_grid"), ros::Duration(30.0)));
  // Exactly as a user types it: eight positional values.
  const std::string command = "rosservice call " + nh.resolveName("set_grid") + " -- " + formatDouble(r.origin_x) +
                              " " + formatDouble(r.origin_y) + " " + formatDouble(r.origin_z) + " " +
                              formatDouble(r.grid_size) + " " + std::to_string(r.grid_number_x) + " " +
                              std::to_string(r.grid_number_y) + " " + std::to_string(r.grid_number_z_hi) + " " +
                              std::to_string(r.grid_number_z_lo) + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[512];
  while (fgets(buffer, sizeof(buffer), pipe))
    output += buffer;
  const int status = pclose(pipe);
  EXPECT_EQ(status, 0) << output;
  EXPECT_NE(output.find("success: True"), std::string::npos) << output;
  const std::uint64_t expected_3d = referenceGrid().occupiedCount();
  EXPECT_NE(output.find("occupied_cells_3d: " + std::to_string(expected_3d)), std::string::npos)
      << "expected occupied_cells_3d " << expected_3d << " in:\n"
      << output;
}

TEST(MapBuilderRos, ResponseCountsEqualTheReference)
{
  const SetGrid::Request request = testGrid();
  const SetGrid::Response response = callSetGrid(request);
  ASSERT_TRUE(response.success) << response.message;
  const core::DenseGrid& expected = referenceGrid();
  EXPECT_EQ(response.occupied_cells_3d, expected.occupiedCount());

  const core::GridSpec spec = expected.spec();
  std::uint64_t expected_2d = 0;
  for (int j = 0; j < spec.ny(); ++j)
    for (int i = 0; i < spec.nx(); ++i)
    {
      bool any = false;
      for (int k = spec.grid_number_z_lo; k < spec.nz(); ++k)
        any = any || expected.occupied(i, j, k);
      expected_2d += any;
    }
  EXPECT_EQ(response.occupied_cells_2d, expected_2d);
  EXPECT_GT(response.build_seconds, 0.0);
  EXPECT_FALSE(response.probability_reused);
}

/**
 * The markers: a DELETEALL, then CUBE_LISTs of cubes of g * 2^level (level = id / 65536). Counted
 * cell by cell against the reference grid (no cell centre lies on a cube face in generic
 * position): every occupied cell's centre lies in exactly one cube, there are at most
 * max_marker_cubes cubes, and with no more occupied cells than that no cube holds a free cell.
 */
void expectMarkersCoverTheGrid(const visualization_msgs::MarkerArray& markers, const core::DenseGrid& expected,
                               const std::string& frame)
{
  const core::GridSpec spec = expected.spec();
  const double g = spec.grid_size;
  int max_cubes = int(core::MapBuilderConfig().max_marker_cubes);
  ros::NodeHandle("~").param("max_marker_cubes", max_cubes, max_cubes);
  ASSERT_GE(markers.markers.size(), 2u);
  EXPECT_EQ(markers.markers[0].action, visualization_msgs::Marker::DELETEALL);
  std::vector<int> covered(spec.cellCount(), 0);
  std::size_t cubes = 0;
  for (std::size_t m = 1; m < markers.markers.size(); ++m)
  {
    const visualization_msgs::Marker& list = markers.markers[m];
    EXPECT_EQ(list.type, visualization_msgs::Marker::CUBE_LIST);
    EXPECT_EQ(list.action, visualization_msgs::Marker::ADD);
    EXPECT_EQ(list.ns, "occupied_cells");
    EXPECT_EQ(list.header.frame_id, frame);
    const int level = list.id / 65536;
    ASSERT_TRUE(level >= 0 && level <= 16) << list.id;
    const double size = g * double(1 << level);
    EXPECT_DOUBLE_EQ(list.scale.x, size);
    EXPECT_DOUBLE_EQ(list.scale.z, size);
    EXPECT_FALSE(list.points.empty());
    cubes += list.points.size();
    countCellsInCubes(list, spec, covered);
  }
  std::size_t occupied_uncovered = 0, covered_twice = 0, free_covered = 0;
  for (std::size_t n = 0; n < covered.size(); ++n)
  {
    occupied_uncovered += expected.cells()[n] && covered[n] == 0;
    covered_twice += covered[n] > 1;
    free_covered += !expected.cells()[n] && covered[n] > 0;
  }
  EXPECT_EQ(occupied_uncovered, 0u);
  EXPECT_EQ(covered_twice, 0u);
  EXPECT_LE(cubes, std::size_t(max_cubes));
  // Fewer occupied cells than the limit: nothing is merged, the cubes are occupied leaves only.
  if (expected.occupiedCount() <= std::uint64_t(max_cubes))
  {
    EXPECT_EQ(free_covered, 0u);
  }
}

TEST(MapBuilderRos, LatchedMapsArriveAndMatchTheReference)
{
  ASSERT_TRUE(callSetGrid(testGrid()).success);
  const core::DenseGrid& expected = referenceGrid();
  const core::GridSpec spec = expected.spec();
  std::string frame;
  ros::NodeHandle("~").param<std::string>("expected_frame", frame, "map");

  // Subscribed only now, after the build: latching must deliver every map.
  auto grid = waitForLatched<map_builder::Grid3D>("grid_3d");
  ASSERT_TRUE(grid);
  EXPECT_EQ(grid->header.frame_id, frame);
  EXPECT_FALSE(grid->header.stamp.isZero());
  ASSERT_EQ(grid->data.size(), spec.cellCount());
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < grid->data.size(); ++i)
    mismatches += (grid->data[i] != 0) != (expected.cells()[i] != 0);
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(grid->spec.origin_x, spec.origin_x);
  EXPECT_EQ(grid->spec.grid_number_z_lo, spec.grid_number_z_lo);

  auto map = waitForLatched<nav_msgs::OccupancyGrid>("map");
  ASSERT_TRUE(map);
  EXPECT_EQ(map->header.frame_id, frame);
  EXPECT_EQ(map->info.width, std::uint32_t(spec.nx()));
  EXPECT_EQ(map->info.height, std::uint32_t(spec.ny()));
  EXPECT_FLOAT_EQ(map->info.resolution, float(spec.grid_size));
  EXPECT_DOUBLE_EQ(map->info.origin.position.x, spec.origin_x);
  EXPECT_DOUBLE_EQ(map->info.origin.position.y, spec.origin_y);
  EXPECT_DOUBLE_EQ(map->info.origin.orientation.w, 1.0);
  ASSERT_EQ(map->data.size(), spec.layerCellCount());
  for (int j = 0; j < spec.ny(); ++j)
    for (int i = 0; i < spec.nx(); ++i)
    {
      bool any = false;
      for (int k = spec.grid_number_z_lo; k < spec.nz(); ++k)
        any = any || expected.occupied(i, j, k);
      ASSERT_EQ(map->data[std::size_t(i) + std::size_t(spec.nx()) * std::size_t(j)], any ? 100 : 0)
          << "2D cell " << i << ", " << j;
    }

  auto metadata = waitForLatched<nav_msgs::MapMetaData>("map_metadata");
  ASSERT_TRUE(metadata);
  EXPECT_EQ(metadata->width, map->info.width);

  auto offset = waitForLatched<geometry_msgs::PointStamped>("map_offset");
  ASSERT_TRUE(offset);
  EXPECT_EQ(offset->header.frame_id, frame);
  EXPECT_DOUBLE_EQ(offset->point.x, spec.origin_x);
  EXPECT_DOUBLE_EQ(offset->point.y, spec.origin_y);
  EXPECT_DOUBLE_EQ(offset->point.z, spec.origin_z);

  auto markers = waitForLatched<visualization_msgs::MarkerArray>("occupied_cells_vis_array");
  ASSERT_TRUE(markers);
  expectMarkersCoverTheGrid(*markers, expected, frame);

  auto full = waitForLatched<octomap_msgs::Octomap>("octomap_full");
  ASSERT_TRUE(full);
  EXPECT_FALSE(full->binary);
  EXPECT_EQ(full->header.frame_id, frame);
}

// Every grid cell's centre in the OctoMap must be occupied or free exactly as in the grid.
void expectOctomapMatches(const octomap_msgs::Octomap& msg, const core::DenseGrid& expected)
{
  ASSERT_TRUE(msg.binary);
  std::unique_ptr<octomap::AbstractOcTree> abstract(octomap_msgs::msgToMap(msg));
  auto* tree = dynamic_cast<octomap::OcTree*>(abstract.get());
  ASSERT_NE(tree, nullptr);
  const core::GridSpec spec = expected.spec();
  EXPECT_DOUBLE_EQ(tree->getResolution(), spec.grid_size);
  std::size_t wrong = 0, unknown = 0;
  for (int k = 0; k < spec.nz(); ++k)
    for (int j = 0; j < spec.ny(); ++j)
      for (int i = 0; i < spec.nx(); ++i)
      {
        const Eigen::Vector3d c = core::cellCenter(spec, i, j, k);
        octomap::OcTreeNode* node = tree->search(c.x(), c.y(), c.z());
        if (!node)
          ++unknown;
        else if (tree->isNodeOccupied(node) != expected.occupied(i, j, k))
          ++wrong;
      }
  EXPECT_EQ(unknown, 0u);
  EXPECT_EQ(wrong, 0u);
  // Outside the grid is unknown.
  const Eigen::Vector3d outside = core::gridMax(spec) + Eigen::Vector3d::Constant(0.5 * spec.grid_size);
  EXPECT_EQ(tree->search(outside.x() + spec.grid_size, outside.y(), outside.z()), nullptr);
}

TEST(MapBuilderRos, OctomapTopicAndServiceMatchTheGrid)
{
  ASSERT_TRUE(callSetGrid(testGrid()).success);
  EXPECT_EQ(std::string(ros::message_traits::md5sum<octomap_msgs::Octomap>()), "9a45536b45c5e409cd49f04bb2d9999f");
  EXPECT_EQ(std::string(ros::service_traits::md5sum<octomap_msgs::GetOctomap>()), "be9d2869d24fe40d6bc21ac21f6bb2c5");

  auto topic = waitForLatched<octomap_msgs::Octomap>("octomap_binary");
  ASSERT_TRUE(topic);
  expectOctomapMatches(*topic, referenceGrid());

  ros::NodeHandle nh;
  octomap_msgs::GetOctomap srv;
  ASSERT_TRUE(ros::service::call(nh.resolveName("octomap_binary"), srv));
  expectOctomapMatches(srv.response.map, referenceGrid());

  nav_msgs::GetMap get_map;
  ASSERT_TRUE(ros::service::call(nh.resolveName("static_map"), get_map));
  auto map = waitForLatched<nav_msgs::OccupancyGrid>("map");
  ASSERT_TRUE(map);
  EXPECT_EQ(get_map.response.map.data, map->data);
  EXPECT_EQ(get_map.response.map.info.width, map->info.width);
}

TEST(MapBuilderRos, BadRequestsAreRefusedAndMapsStay)
{
  ASSERT_TRUE(callSetGrid(testGrid()).success);
  auto before = waitForLatched<nav_msgs::OccupancyGrid>("map");
  ASSERT_TRUE(before);

  struct Case
  {
    std::string field;
    SetGrid::Request request;
  };
  std::vector<Case> cases;
  auto add = [&](const std::string& field, auto change)
  {
    SetGrid::Request request = testGrid();
    change(request);
    cases.push_back({ field, request });
  };
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  add("grid_size", [](SetGrid::Request& r) { r.grid_size = 0.0; });
  add("grid_size", [](SetGrid::Request& r) { r.grid_size = -0.05; });
  add("grid_size", [&](SetGrid::Request& r) { r.grid_size = nan; });
  add("grid_size", [&](SetGrid::Request& r) { r.grid_size = inf; });
  // Finite, but inf as the 2D map's float32 resolution.
  add("grid_size = 1.0000000000000001e+300: must be from 1e-9 to 1e9 m",
      [](SetGrid::Request& r) { r.grid_size = 1e300; });
  add("origin_x", [&](SetGrid::Request& r) { r.origin_x = nan; });
  add("origin_y", [&](SetGrid::Request& r) { r.origin_y = -inf; });
  add("origin_z", [&](SetGrid::Request& r) { r.origin_z = inf; });
  add("grid_number_x", [](SetGrid::Request& r) { r.grid_number_x = 0; });
  add("grid_number_y", [](SetGrid::Request& r) { r.grid_number_y = -3; });
  add("grid_number_z_hi", [](SetGrid::Request& r) { r.grid_number_z_hi = -1; });
  add("grid_number_z_lo", [](SetGrid::Request& r) { r.grid_number_z_lo = -1; });
  add("grid_number_z_hi + grid_number_z_lo", [](SetGrid::Request& r) { r.grid_number_z_hi = r.grid_number_z_lo = 0; });
  // max_cells is 249999999 in the .test files: 2500 x 1000 x 100 is one cell over.
  add("max_cells",
      [](SetGrid::Request& r)
      {
        r.grid_size = 0.01;
        r.grid_number_x = 2500;
        r.grid_number_y = 1000;
        r.grid_number_z_hi = 100;
        r.grid_number_z_lo = 0;
      });
  add("origin_x", [](SetGrid::Request& r) { r.origin_x = 1e9; });

  for (const Case& c : cases)
  {
    const SetGrid::Response response = callSetGrid(c.request);
    EXPECT_FALSE(response.success) << c.field;
    EXPECT_NE(response.message.find(c.field), std::string::npos)
        << "message should name " << c.field << ": " << response.message;
  }

  auto after = waitForLatched<nav_msgs::OccupancyGrid>("map");
  ASSERT_TRUE(after);
  EXPECT_EQ(after->header.stamp, before->header.stamp);
  EXPECT_EQ(after->data, before->data);
  EXPECT_EQ(after->info.width, before->info.width);
}

TEST(MapBuilderRos, StaticMapAnswersDuringALargeBuild)
{
  ASSERT_TRUE(callSetGrid(testGrid()).success);
  // The largest grid max_cells allows here (2400 x 2000 x 52 = 249.6M cells): a build of a few
  // tenths of a second at least. static_map is asked every 10 ms while it runs; a server that
  // served it from the build's thread would answer only once the build is done.
  SetGrid::Request large = testGrid();
  large.grid_size = 0.01;
  large.grid_number_x = 2400;
  large.grid_number_y = 2000;
  large.grid_number_z_hi = 50;
  large.grid_number_z_lo = 2;
  const auto start = std::chrono::steady_clock::now();
  auto build = std::async(std::launch::async, [&] { return callSetGrid(large); });
  auto since = [](std::chrono::steady_clock::time_point t)
  { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count(); };

  ros::NodeHandle nh;
  int answers_while_building = 0;
  double slowest = 0.0, latest_while_building = 0.0;
  while (build.wait_for(std::chrono::milliseconds(10)) != std::future_status::ready)
  {
    nav_msgs::GetMap srv;
    const auto call_start = std::chrono::steady_clock::now();
    ASSERT_TRUE(ros::service::call(nh.resolveName("static_map"), srv));
    slowest = std::max(slowest, since(call_start));
    if (build.wait_for(std::chrono::seconds(0)) == std::future_status::ready)
      break;
    ++answers_while_building;
    latest_while_building = since(start);
    // Until the build is published the answer is the previous map, not a half-made one.
    if (srv.response.map.info.width != std::uint32_t(testGrid().grid_number_x))
    {
      EXPECT_EQ(srv.response.map.info.width, std::uint32_t(large.grid_number_x));
    }
  }
  const SetGrid::Response response = build.get();
  const double build_seconds = since(start);
  EXPECT_TRUE(response.success) << response.message;
  EXPECT_LT(slowest, 1.0);
  // Answered while the node was well into the build (not only before it had begun).
  EXPECT_GE(latest_while_building, 0.1) << answers_while_building << " answer(s) during a build of " << build_seconds
                                        << " s; make it larger";
}

}  // namespace

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_map_builder_ros");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
