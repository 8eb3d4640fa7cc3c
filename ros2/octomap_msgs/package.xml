<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>octomap_msgs</name>
  <version>2.0.0</version>
  <description>
    The ROS 2 octomap_msgs interfaces (Octomap, OctomapWithPose, GetOctomap, BoundingBoxQuery)
    with the same fields as the official ROS 2 package (2.0.x), so that their type hashes match and
    octomap_server, rviz and other ROS 2 nodes interoperate. Carried by map_builder for ROS 2
    installs that have no octomap_msgs; build it only where the system has none. The C++
    conversions.h of the official package is not carried.
  </description>
  <maintainer email="maintainers@map-builder.invalid">map_builder maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
