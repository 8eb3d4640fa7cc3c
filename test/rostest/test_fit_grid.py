#!/usr/bin/env python3
"""fit_grid through the running node: the fitted grid's eight values (worked out by hand for
test/data/fit/room.world), nothing published without build, the maps published with build, and
refusals that leave the published maps as they were."""
import math
import re
import sys
import time
import unittest

import rospy
import rostest
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetMap

from map_builder.msg import Grid3D
from map_builder.srv import FitGrid

import room_fixture

# Finite geometry x [-2.125, 3], y [-2.125, 2.125], z [0, 1] (robot excluded); margin 0.25 at
# g = 0.25: x [-2.375, 3.25] -> origin -2.5, 23 columns; y [-2.375, 2.375] -> -2.5, 20 rows;
# z [-0.25, 1.25] with the ground plane at 0 and ground_clearance 0: origin_z 0.25 (the lowest
# multiple of g above the floor), 2 layers below, 4 above.
FITTED = (-2.5, -2.5, 0.25, 0.25, 23, 20, 4, 2)


def latched(topic, msg_type, timeout):
    box = []
    sub = rospy.Subscriber(topic, msg_type, box.append)
    deadline = time.time() + timeout
    while not box and time.time() < deadline:
        time.sleep(0.02)
    sub.unregister()
    return box[-1] if box else None


class FitGridTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.wait_for_service("fit_grid", 60)
        cls.fit = rospy.ServiceProxy("fit_grid", FitGrid)

    def test_1_fit_without_build_answers_and_publishes_nothing(self):
        response = self.fit(grid_size=0.25, margin=0.25)
        self.assertTrue(response.success, response.message)
        self.assertEqual(room_fixture.fields(response.grid), FITTED)
        self.assertEqual(response.cells, 23 * 20 * 6)
        self.assertIn("ground plane at z = 0", response.message)
        self.assertEqual(response.occupied_cells_3d, 0)
        self.assertIsNone(latched("map", OccupancyGrid, 1.0), "fit_grid without build published a map")
        with self.assertRaises(rospy.ServiceException):
            rospy.ServiceProxy("static_map", GetMap)()
        # Each has_ flag sets its value: origin_z 0 keeps 1 layer below and 5 above.
        response = self.fit(grid_size=0.25, margin=0.25, has_origin_z=True, origin_z=0.0)
        self.assertTrue(response.success, response.message)
        self.assertEqual(room_fixture.fields(response.grid), (-2.5, -2.5, 0.0, 0.25, 23, 20, 5, 1))
        response = self.fit(grid_size=0.25, margin=0.25, has_z_min=True, z_min=0.5, has_z_max=True, z_max=1.0)
        self.assertTrue(response.success, response.message)
        self.assertEqual(room_fixture.fields(response.grid), (-2.5, -2.5, 0.5, 0.25, 23, 20, 2, 0))

    def test_2_fit_with_build_publishes_the_fitted_maps(self):
        response = self.fit(grid_size=0.25, margin=0.25, build=True)
        self.assertTrue(response.success, response.message)
        self.assertEqual(room_fixture.fields(response.grid), FITTED)
        self.assertGreater(response.occupied_cells_3d, 0)
        grid_map = latched("map", OccupancyGrid, 30)
        self.assertIsNotNone(grid_map)
        self.assertEqual((grid_map.info.width, grid_map.info.height), (23, 20))
        self.assertEqual(grid_map.info.resolution, 0.25)
        self.assertEqual((grid_map.info.origin.position.x, grid_map.info.origin.position.y,
                          grid_map.info.origin.position.z), (-2.5, -2.5, 0.25))
        expected = room_fixture.expected_map(FITTED)
        self.assertEqual(list(grid_map.data), expected)
        self.assertEqual(response.occupied_cells_2d, expected.count(100))
        self.assertEqual(grid_map.data[room_fixture.cell_of(FITTED, -1.0, -1.0)], 0, "the excluded robot is mapped")
        grid_3d = latched("grid_3d", Grid3D, 30)
        self.assertEqual(room_fixture.fields(grid_3d.spec), FITTED)
        self.assertEqual(sum(bytearray(grid_3d.data)), response.occupied_cells_3d)

    def test_3_refusals_keep_the_maps(self):
        self.assertTrue(self.fit(grid_size=0.25, margin=0.25, build=True).success)
        response = self.fit(grid_size=0.01, margin=0.25, build=True)
        self.assertFalse(response.success)
        self.assertIn("more than max_cells = 100000", response.message)
        found = re.search(r"needs (\d+) x (\d+) x (\d+) = (\d+) cells", response.message)
        self.assertIsNotNone(found, response.message)
        nx, ny, nz, cells = (int(v) for v in found.groups())
        self.assertEqual(nx * ny * nz, cells)
        self.assertGreater(cells, 100000)
        # The finest cell it names (3 significant digits, rounded up) fits, and one step of its
        # last digit finer does not.
        finest = re.search(r"the finest grid_size that fits is ([0-9.e-]+) \((\d+) x (\d+) x (\d+) = (\d+) cells\)",
                           response.message)
        self.assertIsNotNone(finest, response.message)
        g = float(finest.group(1))
        answer = self.fit(grid_size=g, margin=0.25)
        self.assertTrue(answer.success, answer.message)
        self.assertEqual(answer.cells, int(finest.group(5)))
        self.assertLessEqual(answer.cells, 100000)
        step = 10.0 ** (math.floor(math.log10(g)) - 2)
        finer = self.fit(grid_size=round(g - step, 12), margin=0.25)
        self.assertFalse(finer.success, finer.message)
        for request, named in [(dict(grid_size=0.0, margin=0.25), "grid_size = 0"),
                               (dict(grid_size=0.25, margin=-1.0), "margin = -1"),
                               # A fit of one 1e300 m cell was built and published with resolution inf.
                               (dict(grid_size=1e300, margin=0.0), "grid_size = 1.0000000000000001e+300: must be from "
                                                                   "1e-9 to 1e9 m"),
                               (dict(grid_size=0.25, margin=1e300), "margin = 1.0000000000000001e+300"),
                               (dict(grid_size=0.25, margin=0.0, has_origin_z=True, origin_z=0.1),
                                "origin_z = 0.10000000000000001 is not a multiple of grid_size 0.25"),
                               (dict(grid_size=0.25, margin=0.0, has_z_min=True, z_min=2.0, has_z_max=True,
                                     z_max=1.0), "z_max = 1: must not be below z_min = 2")]:
            response = self.fit(build=True, **request)
            self.assertFalse(response.success, request)
            self.assertIn(named, response.message)
        grid_map = latched("map", OccupancyGrid, 10)
        self.assertEqual((grid_map.info.width, grid_map.info.height), (23, 20))
        self.assertEqual(list(grid_map.data), room_fixture.expected_map(FITTED))


if __name__ == "__main__":
    rospy.init_node("test_fit_grid")
    rostest.rosrun("map_builder", "fit_grid", FitGridTest, sys.argv)
