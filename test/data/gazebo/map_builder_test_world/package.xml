<?xml version="1.0"?>
<!-- A world package as Gazebo world packages are laid out: gazebo_ros puts its models folder on
     the model path and the package folder on the resource path. Not built: it lies inside the
     map_builder package, where catkin and rospack never look; the tests put it on ROS_PACKAGE_PATH. -->
<package format="2">
  <name>map_builder_test_world</name>
  <version>0.0.1</version>
  <description>Test fixture: a Gazebo world package for map_builder's path tests.</description>
  <maintainer email="maintainers@map-builder.invalid">map_builder maintainers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>gazebo_ros</exec_depend>
  <export>
    <gazebo_ros gazebo_model_path="${prefix}/models" gazebo_media_path="${prefix}"/>
  </export>
</package>
