// A node whose model file does not exist stays up and answers every set_grid with that error.
#include <gtest/gtest.h>
#include <map_builder/MapOutput.h>
#include <map_builder/SetGrid.h>
#include <nav_msgs/GetMap.h>
#include <ros/ros.h>

TEST(MapBuilderMissingModel, EverySetGridAnswersWithTheLoadError)
{
  ros::NodeHandle nh;
  ASSERT_TRUE(ros::service::waitForService(nh.resolveName("set_grid"), ros::Duration(30.0)));
  for (int attempt = 0; attempt < 3; ++attempt)
  {
    map_builder::SetGrid srv;
    srv.request.grid_size = 0.1;
    srv.request.grid_number_x = srv.request.grid_number_y = 10;
    srv.request.grid_number_z_hi = 5;
    ASSERT_TRUE(ros::service::call(nh.resolveName("set_grid"), srv)) << "the node must keep serving";
    EXPECT_FALSE(srv.response.success);
    EXPECT_NE(srv.response.message.find("/nonexistent/world.wrl"), std::string::npos) << srv.response.message;
  }
  // The other services still answer: no map yet, and map_output has no grid to archive.
  nav_msgs::GetMap get_map;
  EXPECT_FALSE(ros::service::call(nh.resolveName("static_map"), get_map));
  map_builder::MapOutput output;
  ASSERT_TRUE(ros::service::call(nh.resolveName("map_output"), output));
  EXPECT_FALSE(output.response.success);
  EXPECT_NE(output.response.message.find("no grid"), std::string::npos) << output.response.message;
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_missing_model");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
