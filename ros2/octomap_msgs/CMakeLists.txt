cmake_minimum_required(VERSION 3.8)
project(octomap_msgs)

# Interfaces only: the fields are those of the official ROS 2 octomap_msgs, field for field.
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  msg/Octomap.msg
  msg/OctomapWithPose.msg
  srv/GetOctomap.srv
  srv/BoundingBoxQuery.srv
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
