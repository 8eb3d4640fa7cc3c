"""python -m map_builder_ros2_node: the node (map_builder_ros2_node.node)."""
import sys

from .node import main

sys.exit(main())
