// With ~initial_grid set, the maps are published at start-up without any service call.
#include <gtest/gtest.h>
#include <map_builder/Grid3D.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>

TEST(MapBuilderInitialGrid, MapsArriveWithoutAnyCall)
{
  ros::NodeHandle nh;
  nav_msgs::OccupancyGridConstPtr map;
  map_builder::Grid3DConstPtr grid;
  ros::Subscriber map_sub =
      nh.subscribe<nav_msgs::OccupancyGrid>("map", 1, [&](const nav_msgs::OccupancyGridConstPtr& msg) { map = msg; });
  ros::Subscriber grid_sub =
      nh.subscribe<map_builder::Grid3D>("grid_3d", 1, [&](const map_builder::Grid3DConstPtr& msg) { grid = msg; });
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(60.0);
  while ((!map || !grid) && ros::WallTime::now() < deadline)
  {
    ros::spinOnce();
    ros::WallDuration(0.05).sleep();
  }
  ASSERT_TRUE(map);
  ASSERT_TRUE(grid);
  // The grid of initial_grid in the .test file.
  EXPECT_EQ(map->info.width, 40u);
  EXPECT_EQ(map->info.height, 30u);
  EXPECT_FLOAT_EQ(map->info.resolution, 0.25f);
  EXPECT_DOUBLE_EQ(map->info.origin.position.x, -1.0);
  EXPECT_EQ(grid->data.size(), 40u * 30u * 10u);
  EXPECT_EQ(grid->spec.grid_number_z_lo, 2);
  std::size_t occupied = 0;
  for (std::uint8_t cell : grid->data)
    occupied += cell;
  EXPECT_GT(occupied, 0u);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_initial_grid");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
