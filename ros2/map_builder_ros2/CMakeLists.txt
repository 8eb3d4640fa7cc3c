cmake_minimum_required(VERSION 3.8)
project(map_builder_ros2)

find_package(ament_cmake REQUIRED)
find_package(ament_cmake_python REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

# The ROS 1 package's srv/ and msg/ with the same fields in the same order; each file says what
# ROS 2 made change (only types: std_msgs/Header, builtin_interfaces/Time), and
# test/test_interfaces.py checks that the field lists stay equal.
rosidl_generate_interfaces(${PROJECT_NAME}
  msg/GridSpec.msg
  msg/Grid3D.msg
  msg/ProbabilityGrid.msg
  srv/SetGrid.srv
  srv/FitGrid.srv
  srv/SaveMap.srv
  srv/MapOutput.srv
  DEPENDENCIES builtin_interfaces std_msgs
)

# The node's own Python code. rosidl already installs the Python package map_builder_ros2 (the
# generated msg and srv modules) through ament_python_install_package, which cannot be called
# twice for one name: the node's code is the package map_builder_ros2_node.
ament_python_install_package(map_builder_ros2_node)
# `ros2 run map_builder_ros2 map_builder_ros2`: the node's executable, where ros2 run looks for it.
install(PROGRAMS scripts/map_builder_ros2 DESTINATION lib/${PROJECT_NAME})
install(DIRECTORY config DESTINATION share/${PROJECT_NAME})
# map_model's default, the sample world: the repository's models/, when this package sits in a
# map_builder checkout (ros2/map_builder_ros2), installed where the node looks for it.
set(MB_MODELS_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../../models)
if(EXISTS ${MB_MODELS_DIR}/EnvSampleWithBumpAndObstacle.wrl)
  install(DIRECTORY ${MB_MODELS_DIR}/ DESTINATION share/${PROJECT_NAME}/models FILES_MATCHING PATTERN "*.wrl")
else()
  message(WARNING "map_builder_ros2: no models/ beside ros2/ (${MB_MODELS_DIR}): map_model must be set")
endif()

if(BUILD_TESTING)
  find_package(ament_cmake_pytest REQUIRED)
  # Run against the install space (colcon test, or scripts/lib/ros2_env.sh): the generated
  # modules are importable only from there.
  ament_add_pytest_test(test_interfaces test/test_interfaces.py TIMEOUT 120)
  ament_add_pytest_test(test_communication test/test_communication.py TIMEOUT 120)
  # The node: these need map_builder_py on PYTHONPATH (and MAP_BUILDER_CLI for the ROS 1 comparison).
  ament_add_pytest_test(test_params test/test_params.py TIMEOUT 120)
  ament_add_pytest_test(test_conversions test/test_conversions.py TIMEOUT 120)
  ament_add_pytest_test(test_node test/test_node.py TIMEOUT 600)
endif()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
