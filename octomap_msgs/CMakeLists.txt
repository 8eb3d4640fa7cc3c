cmake_minimum_required(VERSION 3.10)
project(octomap_msgs)

find_package(catkin REQUIRED COMPONENTS std_msgs geometry_msgs message_generation)
find_package(octomap REQUIRED)

add_message_files(DIRECTORY msg FILES Octomap.msg OctomapWithPose.msg)
add_service_files(DIRECTORY srv FILES GetOctomap.srv BoundingBoxQuery.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  CATKIN_DEPENDS std_msgs geometry_msgs message_runtime
  DEPENDS OCTOMAP
)

install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
