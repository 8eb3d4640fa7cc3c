<?xml version="1.0"?>
<package format="3">
  <name>octomap_msgs</name>
  <version>0.3.5</version>
  <description>
    The octomap_msgs message and service definitions (Octomap, OctomapWithPose, GetOctomap,
    BoundingBoxQuery) with the same fields, hence the same md5sums, as the official package, and a
    conversions.h with the same functions. Carried by map_builder for ROS 1 installs that do not
    package octomap_msgs; build it only where the system has none.
  </description>
  <maintainer email="maintainers@map-builder.invalid">map_builder maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>octomap</depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
</package>
