"""Shared set-up of map_builder_ros2's tests.

Run them against an install space (colcon test, or scripts/lib/ros2_env.sh's run_ros2_tests):
the generated interface modules are importable only from there.
"""

import os

# DDS traffic of the tests stays on this machine, in a domain of its own per test run, so two
# runs at once (or a robot on the network) never see each other's nodes.
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
