// What the node rostests share: a latched-topic wait, a set_grid client, and the cells a
// marker cube holds (by the cell centres inside it, as rviz draws it).
#pragma once

#include <gtest/gtest.h>
#include <map_builder/SetGrid.h>
#include <ros/ros.h>
#include <visualization_msgs/Marker.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "map_builder/geometry/grid_spec.h"

namespace map_builder::test
{
/// The first message on a latched `topic`, or null after `timeout_s`.
template <class Msg>
boost::shared_ptr<const Msg> waitForLatched(const std::string& topic, double timeout_s = 30.0)
{
  ros::NodeHandle nh;
  boost::shared_ptr<const Msg> received;
  ros::Subscriber sub = nh.subscribe<Msg>(topic, 1, [&](const boost::shared_ptr<const Msg>& msg) { received = msg; });
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (!received && ros::WallTime::now() < deadline && ros::ok())
  {
    ros::spinOnce();
    ros::WallDuration(0.01).sleep();
  }
  return received;
}

inline SetGrid::Response callSetGrid(const SetGrid::Request& request)
{
  ros::NodeHandle nh;
  SetGrid srv;
  srv.request = request;
  EXPECT_TRUE(ros::service::waitForService(nh.resolveName("set_grid"), ros::Duration(30.0)));
  EXPECT_TRUE(ros::service::call(nh.resolveName("set_grid"), srv));
  return srv.response;
}

/// Adds 1 to `covered[cell]` for every cell of `spec` whose centre lies inside a cube of `list`
/// (cubes of edge list.scale.x centred on its points).
inline void countCellsInCubes(const visualization_msgs::Marker& list, const core::GridSpec& spec,
                              std::vector<int>& covered)
{
  const double g = spec.grid_size, size = list.scale.x;
  const double lower[3] = { spec.origin_x, spec.origin_y, core::cellLowerZ(spec, 0) };
  const int count[3] = { spec.nx(), spec.ny(), spec.nz() };
  for (const geometry_msgs::Point& p : list.points)
  {
    const double c[3] = { p.x, p.y, p.z };
    int first[3], last[3];
    for (int a = 0; a < 3; ++a)
    {
      first[a] = std::max(0, int(std::ceil((c[a] - 0.5 * size - lower[a]) / g - 0.5)));
      last[a] = std::min(count[a] - 1, int(std::floor((c[a] + 0.5 * size - lower[a]) / g - 0.5)));
    }
    for (int k = first[2]; k <= last[2]; ++k)
      for (int j = first[1]; j <= last[1]; ++j)
        for (int i = first[0]; i <= last[0]; ++i)
          ++covered[core::cellIndex(spec, i, j, k)];
  }
}

}  // namespace map_builder::test
