"""The Python side of map_builder's ROS 2 node.

The generated interfaces are the Python package ``map_builder_ros2`` (``map_builder_ros2.msg``,
``map_builder_ros2.srv``), installed by rosidl; this package holds the node's own code.
"""
