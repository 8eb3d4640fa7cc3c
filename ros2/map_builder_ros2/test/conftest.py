"""Shared set-up of map_builder_ros2's tests.

Run them against an install space (colcon test, or scripts/lib/ros2_env.sh's run_ros2_tests):
the generated interface modules are importable only from there.
"""

import os
import tempfile

# DDS traffic of the tests stays on this machine, in a domain of its own per test run, so two
# runs at once (or a robot on the network) never see each other's nodes.
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
# The nodes load through the load cache: into a folder of this run (scripts/test sets one), never ~/.cache.
if "XDG_CACHE_HOME" not in os.environ:
    os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="map_builder_ros2_test_cache_")
