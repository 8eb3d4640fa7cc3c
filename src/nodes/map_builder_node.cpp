// The stand-alone node: loads the same nodelet in-process, under this node's name and remappings.
#include <nodelet/loader.h>
#include <ros/ros.h>

#include <csignal>

#include "map_builder/ros/ros_params.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "map_builder");
  // A file-size limit must fail the write (EFBIG), not kill the node.
  std::signal(SIGXFSZ, SIG_IGN);
  // Held for the whole run: destroying the first NodeHandle would shut the node down.
  ros::NodeHandle private_nh("~");
  // A nodelet cannot stop its manager, so the node checks the parameters first and exits
  // with the error instead of running without services.
  try
  {
    map_builder::resolveSceneEntries(map_builder::loadConfig(private_nh));
  }
  catch (const std::exception& e)
  {
    ROS_FATAL_STREAM("map_builder not started: " << e.what());
    return 1;
  }
  nodelet::Loader loader;
  const nodelet::M_string remappings(ros::names::getRemappings());
  const nodelet::V_string my_argv(argv + 1, argv + argc);
  if (!loader.load(ros::this_node::getName(), "map_builder/MapBuilderNodelet", remappings, my_argv))
  {
    ROS_FATAL("map_builder: could not load the map_builder/MapBuilderNodelet plugin");
    return 1;
  }
  ros::spin();
  return 0;
}
