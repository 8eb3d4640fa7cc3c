// A world whose lamp mesh does not exist (test/data/gazebo/missing_mesh.world): the node maps the
// block alone and every set_grid answer lists the warning; with strict_world the world is refused
// and every set_grid answers with that error.
#include <gtest/gtest.h>
#include <map_builder/SetGrid.h>
#include <ros/ros.h>

namespace
{
// origin (-0.47, -0.47, 0.013), 0.5 m, 6 x 4 x (2 + 0): the block [0, 2] x [0, 1] x [0, 1] meets
// columns 0..4 and rows 0..2 (15 cells in 2D). In layer 0 ([0.013, 0.513]) its side faces occupy
// the ring of those cells (15 - 3 inside = 12), in layer 1 its top face at z = 1 all 15: 27 in 3D.
map_builder::SetGrid grid()
{
  map_builder::SetGrid srv;
  srv.request.origin_x = -0.47;
  srv.request.origin_y = -0.47;
  srv.request.origin_z = 0.013;
  srv.request.grid_size = 0.5;
  srv.request.grid_number_x = 6;
  srv.request.grid_number_y = 4;
  srv.request.grid_number_z_hi = 2;
  srv.request.grid_number_z_lo = 0;
  return srv;
}
}  // namespace

TEST(MapBuilderMissingMesh, TheWorldIsMappedWithoutItAndEveryAnswerListsTheWarning)
{
  ASSERT_TRUE(ros::service::waitForService("/lenient/set_grid", ros::Duration(30.0)));
  for (int attempt = 0; attempt < 2; ++attempt)
  {
    map_builder::SetGrid srv = grid();
    ASSERT_TRUE(ros::service::call("/lenient/set_grid", srv));
    EXPECT_TRUE(srv.response.success) << srv.response.message;
    EXPECT_EQ(srv.response.occupied_cells_2d, 15u);
    EXPECT_EQ(srv.response.occupied_cells_3d, 27u);
    const std::string& message = srv.response.message;
    EXPECT_NE(message.find("; 1 load warning(s): "), std::string::npos) << message;
    EXPECT_NE(message.find("missing_mesh.world: model 'lamp' link 'shade' collision 'glass': mesh uri "
                           "'meshes/no_such_lamp.dae' cannot be resolved (looked for 'meshes/no_such_lamp.dae' in "),
              std::string::npos)
        << message;
    EXPECT_NE(message.find("left out of the map, as Gazebo simulates the world without it"), std::string::npos)
        << message;
  }
}

TEST(MapBuilderMissingMesh, StrictWorldRefusesTheWorld)
{
  ASSERT_TRUE(ros::service::waitForService("/strict/set_grid", ros::Duration(30.0)));
  map_builder::SetGrid srv = grid();
  ASSERT_TRUE(ros::service::call("/strict/set_grid", srv)) << "the node must keep serving";
  EXPECT_FALSE(srv.response.success);
  const std::string& message = srv.response.message;
  EXPECT_NE(message.find("model not loaded: Cannot load model"), std::string::npos) << message;
  EXPECT_NE(message.find("meshes/no_such_lamp.dae"), std::string::npos) << message;
  EXPECT_NE(message.find("refused: strict_world is set"), std::string::npos) << message;
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_missing_mesh");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
