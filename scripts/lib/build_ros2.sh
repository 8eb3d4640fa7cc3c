#!/usr/bin/env bash
# Sets up the ROS 2 Jazzy venv ($WS/ros2_venv), builds ros2/'s interface packages into
# $WS/ros2_install, and prints the environment that uses them as `export` lines (the log goes to
# standard error), so that
#   eval "$(scripts/lib/build_ros2.sh)"
# makes rclpy, map_builder_ros2.msg/.srv and octomap_msgs importable in this shell.
# Exits 1, with the reason logged, when the wheels cannot be installed or a build fails.
source "$(dirname "${BASH_SOURCE[0]}")/ros2_env.sh"

build_ros2_interfaces || exit 1
ros2_env_exports
