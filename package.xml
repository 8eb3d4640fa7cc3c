<?xml version="1.0"?>
<package format="3">
  <name>map_builder</name>
  <version>0.1.0</version>
  <description>
    Builds exact 3D voxel grids, OctoMaps and 2D occupancy grids on request from a robot's
    environment model: Gazebo SDF worlds and models (.world, .sdf) with their heightmap terrains
    (images and DEMs), URDF and xacro files, any mesh format assimp reads (COLLADA, glTF, OBJ, STL,
    PLY, ...) and VRML97. Keeps an archive of obstacle-probability grids. A ROS 1 nodelet and node
    around a ROS-free core.
  </description>
  <maintainer email="maintainers@map-builder.invalid">map_builder maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>octomap_msgs</depend>
  <depend>roslib</depend>
  <depend>octomap</depend>
  <depend>fcl</depend>
  <depend>assimp</depend>
  <depend>eigen</depend>
  <depend>coin</depend>
  <depend>zlib</depend>
  <depend>sdformat</depend>
  <depend>urdfdom</depend>
  <depend>libconsole-bridge-dev</depend>
  <!-- heightmaps: DEMs and the image/DEM choice through GDAL, images through FreeImage (as Gazebo 11) -->
  <depend>gdal</depend>
  <depend>freeimage</depend>
  <depend>tinyxml2</depend>
  <!-- the load cache's content hashes (XXH3-128) -->
  <depend>libxxhash-dev</depend>

  <build_depend>message_generation</build_depend>
  <!-- map_builder_bench writes its JSON report with nlohmann-json (header-only) -->
  <build_depend>nlohmann-json-dev</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rosservice</exec_depend>
  <!-- optional: map_builder.launch rviz:=true and demo.launch open it -->
  <exec_depend>rviz</exec_depend>

  <build_depend>pybind11-dev</build_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
