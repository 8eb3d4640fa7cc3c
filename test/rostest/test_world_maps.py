#!/usr/bin/env python3
"""launch/world_maps.launch as a simulation launch file includes it: every map is published once,
at start-up, latched (a late subscriber gets exactly one message per topic), for the grid fitted
to the world without the excluded robot (worked out by hand), with the floor out of the 2D map.

Runs under /use_sim_time with no clock, as a simulation does before gzserver ticks: the test
waits on wall time only."""
import sys
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import MapMetaData, OccupancyGrid
from nav_msgs.srv import GetMap
from octomap_msgs.msg import Octomap
from visualization_msgs.msg import MarkerArray

from map_builder.msg import Grid3D

import room_fixture

# room.world without the robot at g = 0.125, margin 0.25: x [-2.375, 3.25] -> origin -2.375 and
# 45 columns; y [-2.375, 2.375] -> -2.375 and 38 rows; z [-0.25, 1.25] with the ground plane at 0:
# origin_z 0.125, 3 layers below, 9 above.
FITTED = (-2.375, -2.375, 0.125, 0.125, 45, 38, 9, 3)
# Without the duct too, origin_z 0: x [-2.375, 2.375] -> 38 columns; z given as [-0.125, 0.5]
# from 0 is 1 layer below and 4 above (the walls, 0 to 1 m, still reach into it);
# ground_clearance 0.05 keeps the floor at origin_z out of the 2D map.
WITHOUT_DUCT = (-2.375, -2.375, 0.0, 0.125, 38, 38, 4, 1)

TOPICS = [("map", OccupancyGrid), ("map_metadata", MapMetaData), ("octomap_binary", Octomap),
          ("octomap_full", Octomap), ("grid_3d", Grid3D), ("map_offset", PointStamped),
          ("occupied_cells_vis_array", MarkerArray)]


class Listener:
    """Every message of every map topic in `namespace`, from the moment it is created."""

    def __init__(self, namespace=""):
        self.messages = {topic: [] for topic, _ in TOPICS}
        self.subscribers = [rospy.Subscriber(namespace + topic, msg_type, self.messages[topic].append)
                            for topic, msg_type in TOPICS]

    def wait_for_all(self, timeout):
        deadline = time.time() + timeout
        while time.time() < deadline and not all(self.messages.values()):
            time.sleep(0.05)
        return [topic for topic, got in self.messages.items() if not got]

    def close(self):
        for subscriber in self.subscribers:
            subscriber.unregister()


class WorldMapsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.first = Listener()
        missing = cls.first.wait_for_all(90)
        assert not missing, "never published: %s" % missing
        time.sleep(3.0)  # anything published twice would have arrived by now
        cls.first.close()

    def test_1_every_map_is_published_once(self):
        for topic, messages in self.first.messages.items():
            self.assertEqual(len(messages), 1, topic)

    def test_2_a_late_subscriber_gets_each_map_exactly_once(self):
        late = Listener()
        self.assertEqual(late.wait_for_all(10), [])
        time.sleep(1.0)
        late.close()
        for topic, messages in late.messages.items():
            self.assertEqual(len(messages), 1, topic)
        self.assertEqual(late.messages["map"][0].data, self.first.messages["map"][0].data)
        self.assertEqual(late.messages["map"][0].header.stamp, self.first.messages["map"][0].header.stamp)

    def test_3_the_maps_are_those_of_the_fitted_grid(self):
        grid_map = self.first.messages["map"][0]
        info = grid_map.info
        self.assertEqual((info.width, info.height, info.resolution), (45, 38, 0.125))
        self.assertEqual((info.origin.position.x, info.origin.position.y, info.origin.position.z),
                         (-2.375, -2.375, 0.125))
        self.assertEqual(grid_map.header.frame_id, "map")
        expected = room_fixture.expected_map(FITTED)
        self.assertEqual(list(grid_map.data), expected, "walls and duct only: no floor, no robot")
        self.assertEqual(grid_map.data[room_fixture.cell_of(FITTED, -1.0, -1.0)], 0)
        self.assertEqual(grid_map.data[room_fixture.cell_of(FITTED, 0.1, 0.1)], 0)
        self.assertEqual(grid_map.data[room_fixture.cell_of(FITTED, 2.5, 0.05)], 100)  # the duct
        self.assertEqual(room_fixture.fields(self.first.messages["grid_3d"][0].spec), FITTED)
        self.assertEqual(self.first.messages["map_metadata"][0], info)
        octomap = self.first.messages["octomap_binary"][0]
        self.assertTrue(octomap.binary)
        self.assertEqual(octomap.resolution, 0.125)
        offset = self.first.messages["map_offset"][0].point
        self.assertEqual((offset.x, offset.y, offset.z), (-2.375, -2.375, 0.125))
        self.assertGreater(len(self.first.messages["occupied_cells_vis_array"][0].markers), 1)
        self.assertEqual(rospy.ServiceProxy("static_map", GetMap)().map.data, grid_map.data)
        # The include's arguments became the node's parameters.
        self.assertEqual(rospy.get_param("map_builder/exclude_models"), ["robot"])
        self.assertEqual(rospy.get_param("map_builder/initial_grid"), {"fit": True, "grid_size": 0.125, "margin": 0.25})

    def test_4_a_second_include_leaves_out_what_it_is_told(self):
        listener = Listener("without_duct/")
        self.assertEqual(listener.wait_for_all(30), [])
        listener.close()
        self.assertEqual(rospy.get_param("without_duct/map_builder/exclude_models"), ["robot", "duct"])
        self.assertEqual(rospy.get_param("without_duct/map_builder/initial_grid"),
                         {"fit": True, "grid_size": 0.125, "margin": 0.25, "origin_z": 0, "z_min": -0.125,
                          "z_max": 0.5})
        self.assertEqual(rospy.get_param("without_duct/map_builder/ground_clearance"), 0.05)
        self.assertEqual(room_fixture.fields(listener.messages["grid_3d"][0].spec), WITHOUT_DUCT)
        grid_map = listener.messages["map"][0]
        self.assertEqual((grid_map.info.width, grid_map.info.height), (38, 38))
        self.assertEqual(list(grid_map.data), room_fixture.expected_map(WITHOUT_DUCT, without=("duct",)))


if __name__ == "__main__":
    rospy.init_node("test_world_maps")
    rostest.rosrun("map_builder", "world_maps", WorldMapsTest, sys.argv)
