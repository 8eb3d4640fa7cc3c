#!/usr/bin/env python3
"""map_output and archive reuse through the running node, with the independent .map parser of
hostile_common.

The launch file starts a node in /writer with an archive directory. This test builds a grid,
archives probabilities, then starts a second node process (a restart) whose
probability_data_file names that archive, and checks reuse, mismatch warnings and refusals.
"""
import glob
import os
import subprocess
import sys
import time
import unittest

import rospy
import rostest
from rosgraph_msgs.msg import Log

from hostile_common import directory_entries, parse_map_file
from map_builder.msg import ProbabilityGrid
from map_builder.srv import MapOutput, SetGrid

ARCHIVE_DIR = "/tmp/map_builder_rostest_archive"
GRID = (-0.463, -0.463, 0.037, 0.1, 12, 9, 5, 2)  # origin off the lattice; 756 cells
CELLS = 12 * 9 * 7


def sent_values():
    # float32-representable probabilities, so the float32 message round trip is exact.
    return [((i * 37) % 101) / 128.0 for i in range(CELLS)]


def archive_files():
    return sorted(glob.glob(os.path.join(ARCHIVE_DIR, "*.map")))


def all_files():
    return directory_entries(ARCHIVE_DIR)


class ArchiveReuse(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.wait_for_service("/writer/set_grid", 60)
        cls.set_grid = rospy.ServiceProxy("/writer/set_grid", SetGrid)
        cls.map_output = rospy.ServiceProxy("/writer/map_output", MapOutput)
        cls.logs = []
        rospy.Subscriber("/rosout", Log, lambda m: cls.logs.append(m))

    def test_1_refusals_write_nothing(self):
        before = all_files()
        refused = self.map_output(value=[0.5] * CELLS, num=CELLS)
        self.assertFalse(refused.success)
        self.assertIn("no grid", refused.message)
        self.assertTrue(self.set_grid(*GRID).success)
        cases = [
            ("num", [0.5] * CELLS, CELLS + 1),
            ("num", [0.5] * CELLS, -1),
            ("cells", [0.5] * (CELLS - 1), CELLS - 1),
            ("cells", [0.5] * (CELLS + 1), CELLS + 1),
            ("value[3]", [0.5] * 3 + [float("nan")] + [0.5] * (CELLS - 4), CELLS),
            ("value[0]", [-0.1] + [0.5] * (CELLS - 1), CELLS),
            ("value[755]", [0.5] * (CELLS - 1) + [1.1], CELLS),
            ("value[1]", [0.5, float("inf")] + [0.5] * (CELLS - 2), CELLS),
        ]
        for words, value, num in cases:
            response = self.map_output(value=value, num=num)
            self.assertFalse(response.success, words)
            self.assertIn(words, response.message)
        self.assertEqual(all_files(), before, "a refused map_output left a file behind")

    def test_2_two_outputs_in_one_second_give_two_complete_files(self):
        self.assertTrue(self.set_grid(*GRID).success)
        before = set(archive_files())
        first = self.map_output(value=sent_values(), num=CELLS)
        second = self.map_output(value=sent_values(), num=CELLS)
        self.assertTrue(first.success, first.message)
        self.assertTrue(second.success, second.message)
        self.assertNotEqual(first.archive_path, second.archive_path)
        self.assertEqual(set(archive_files()) - before, {first.archive_path, second.archive_path})
        for path in (first.archive_path, second.archive_path):
            name, date, grid, values = parse_map_file(path)
            self.assertEqual(name, "EnvSampleWithBumpAndObstacle")
            self.assertEqual(grid, GRID)
            self.assertEqual(list(values), sent_values())
            self.assertTrue(os.path.basename(path).startswith("EnvSampleWithBumpAndObstacle_%04d%02d%02d_" % date[:3]))
        self.assertFalse([f for f in all_files() if f.endswith(".tmp") or f.startswith(".")])

    def test_3_restart_reuses_the_archive(self):
        self.assertTrue(self.set_grid(*GRID).success)
        written = self.map_output(value=sent_values(), num=CELLS)
        self.assertTrue(written.success, written.message)
        received = []
        rospy.Subscriber("/reader/probability_map", ProbabilityGrid, lambda m: received.append(m))
        reader = subprocess.Popen(["rosrun", "map_builder", "map_builder_node", "__name:=map_builder", "__ns:=/reader",
                                   "_probability_data_file:=" + written.archive_path])
        try:
            rospy.wait_for_service("/reader/set_grid", 60)
            set_grid = rospy.ServiceProxy("/reader/set_grid", SetGrid)
            response = set_grid(*GRID)
            self.assertTrue(response.success, response.message)
            self.assertTrue(response.probability_reused)
            deadline = time.time() + 20
            while not received and time.time() < deadline:
                time.sleep(0.05)
            self.assertTrue(received, "no probability_map message")
            msg = received[-1]
            self.assertEqual(list(msg.probability), sent_values())
            self.assertEqual(msg.source_file, written.archive_path)
            self.assertEqual(msg.model_name, "EnvSampleWithBumpAndObstacle")
            self.assertEqual((msg.spec.origin_x, msg.spec.grid_number_x), (GRID[0], GRID[4]))
            self.assertGreater(msg.archived.to_sec(), 0)

            # One field different: built, not reused, and the warning names the field.
            other = list(GRID)
            other[5] += 1
            response = set_grid(*other)
            self.assertTrue(response.success, response.message)
            self.assertFalse(response.probability_reused)
            deadline = time.time() + 10
            while time.time() < deadline and not any("grid_number_y" in m.msg and "not reused" in m.msg
                                                      for m in self.logs):
                time.sleep(0.05)
            self.assertTrue(any("grid_number_y" in m.msg and "not reused" in m.msg for m in self.logs),
                            "no warning naming grid_number_y")
        finally:
            reader.terminate()
            reader.wait(30)


if __name__ == "__main__":
    subprocess.call(["rm", "-rf", ARCHIVE_DIR])
    rospy.init_node("test_archive_reuse")
    rostest.rosrun("map_builder", "archive_reuse", ArchiveReuse, sys.argv)
