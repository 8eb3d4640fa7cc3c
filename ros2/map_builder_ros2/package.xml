<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>map_builder_ros2</name>
  <version>0.1.0</version>
  <description>
    map_builder for ROS 2 (Jazzy), beside the ROS 1 package: the same services, topics and
    parameters over the same ROS-free core. Its interfaces (SetGrid, FitGrid, SaveMap, MapOutput;
    GridSpec, Grid3D, ProbabilityGrid) have the fields of the ROS 1 package's srv/ and msg/.
  </description>
  <maintainer email="maintainers@map-builder.invalid">map_builder maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>ament_cmake_python</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <!-- the node's topics and services (SPEC section 4) -->
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>octomap_msgs</exec_depend>
  <!-- the node (map_builder_ros2_node) also imports map_builder_py, the Python module of the ROS 1
       package's core: python/ of the checkout (pip install ./python, or a build's python/ folder on
       PYTHONPATH); it has no rosdep key -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <test_depend>ament_cmake_pytest</test_depend>
  <test_depend>python3-pytest</test_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
