#!/usr/bin/env python3
"""The bad-request battery against the live node: set_grid, map_output, save_map, static_map and
octomap_binary with every kind of bad value. Each must be answered with a message naming the field
at fault, leave the node serving, leave every latched map as it was (no new message, same stamp),
and leave no file behind (no new entry, hidden or temporary, in the archive or output folder).
"""
import os
import shutil
import sys
import tempfile
import unittest

import rosgraph
import rospy
import rostest
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import MapMetaData, OccupancyGrid
from nav_msgs.srv import GetMap
from octomap_msgs.msg import Octomap
from octomap_msgs.srv import GetOctomap

from hostile_common import LatchedWatch, cells_of, directory_entries, parse_map_file
from map_builder.msg import Grid3D
from map_builder.srv import MapOutput, SetGrid

try:
    from map_builder.srv import SaveMap
except ImportError:  # the service is newer than this test
    SaveMap = None

NS = "/hostile"
ARCHIVE_DIR = "/tmp/map_builder_hostile_requests/archive"
MAX_CELLS = 20000  # the launch file's max_cells
NAN, INF = float("nan"), float("inf")
GRID = (-0.463, -0.463, 0.037, 0.1, 30, 20, 10, 2)  # 7200 cells, origin off the lattice
CELLS = cells_of(GRID)
TOPICS = [("map", OccupancyGrid), ("map_metadata", MapMetaData), ("octomap_binary", Octomap),
          ("octomap_full", Octomap), ("grid_3d", Grid3D), ("map_offset", PointStamped)]


def with_field(grid, index, value):
    changed = list(grid)
    changed[index] = value
    return tuple(changed)


# (what, request, words the answer must contain). Field order: origin_x origin_y origin_z grid_size
# grid_number_x grid_number_y grid_number_z_hi grid_number_z_lo.
FLOAT_FIELDS = ["origin_x", "origin_y", "origin_z", "grid_size"]
BAD_GRIDS = (
    [("%s NaN" % f, with_field(GRID, i, NAN), [f, "finite"]) for i, f in enumerate(FLOAT_FIELDS)] +
    [("%s +inf" % f, with_field(GRID, i, INF), [f, "finite"]) for i, f in enumerate(FLOAT_FIELDS)] +
    [("%s -inf" % f, with_field(GRID, i, -INF), [f, "finite"]) for i, f in enumerate(FLOAT_FIELDS)] + [
        ("grid_size 0", with_field(GRID, 3, 0.0), ["grid_size", "greater than 0"]),
        ("grid_size -0.0", with_field(GRID, 3, -0.0), ["grid_size"]),
        ("grid_size -0.1", with_field(GRID, 3, -0.1), ["grid_size", "-0.1"]),
        ("grid_number_x 0", with_field(GRID, 4, 0), ["grid_number_x", "0"]),
        ("grid_number_y 0", with_field(GRID, 5, 0), ["grid_number_y", "0"]),
        ("grid_number_x -1", with_field(GRID, 4, -1), ["grid_number_x", "-1"]),
        ("grid_number_y -32768", with_field(GRID, 5, -32768), ["grid_number_y", "-32768"]),
        ("grid_number_z_hi -1", with_field(GRID, 6, -1), ["grid_number_z_hi", "-1"]),
        ("grid_number_z_lo -32768", with_field(GRID, 7, -32768), ["grid_number_z_lo", "-32768"]),
        ("no layer", (0.0, 0.0, 0.0, 0.1, 10, 10, 0, 0), ["grid_number_z_hi + grid_number_z_lo"]),
        # 20001 = max_cells + 1, and the largest int16 grid (whose count overflows 32 bits).
        ("one cell over max_cells", (0.0, 0.0, 0.0, 0.1, MAX_CELLS + 1, 1, 1, 0), ["max_cells", "20001"]),
        ("largest int16 grid", (0.0, 0.0, 0.0, 0.1, 32767, 32767, 32767, 32767), ["max_cells", "70362301923326"]),
        # OctoMap keys reach |c| < 32768 g = 3276.8 m for g = 0.1: the only cell's centre is at 3276.85.
        ("x leaves the key range", (3276.8, 0.0, 0.0, 0.1, 1, 1, 1, 0), ["origin_x", "key range"]),
        ("y leaves the key range below", (0.0, -3277.0, 0.0, 0.1, 1, 1, 1, 0), ["origin_y", "key range"]),
        # g = 0.001: limit 32.768 m; HI 0, LO 1 puts the one cell in [-32.8, -32.799], centre -32.7995.
        ("z leaves the key range", (0.0, 0.0, -32.799, 0.001, 1, 1, 0, 1), ["origin_z", "key range"]),
        ("origin 1e300", with_field(GRID, 0, 1e300), ["origin_x", "key range"]),
        ("denormal grid_size", with_field(GRID, 3, 5e-324), ["grid_size", "must be from 1e-9 to 1e9 m"]),
        ("grid_size 1e308 (cell corners overflow)", with_field(GRID, 3, 1e308), ["grid_size", "must be from 1e-9 to 1e9 m"]),
    ])

BAD_OUTPUTS = [
    # (what, values, num, words)
    ("num one more", [0.5] * CELLS, CELLS + 1, ["num = %d" % (CELLS + 1), str(CELLS)]),
    ("num one less", [0.5] * CELLS, CELLS - 1, ["num = %d" % (CELLS - 1)]),
    ("num -1", [0.5] * CELLS, -1, ["num = -1"]),
    ("num INT32_MIN", [0.5] * CELLS, -2 ** 31, ["num = -2147483648"]),
    ("num INT32_MAX", [0.5] * CELLS, 2 ** 31 - 1, ["num = 2147483647"]),
    ("one value short", [0.5] * (CELLS - 1), CELLS - 1, [str(CELLS - 1), "%d cells" % CELLS]),
    ("one value long", [0.5] * (CELLS + 1), CELLS + 1, [str(CELLS + 1), "%d cells" % CELLS]),
    ("no values", [], 0, ["0 entries", "%d cells" % CELLS]),
    ("NaN", [NAN] + [0.5] * (CELLS - 1), CELLS, ["value[0]"]),
    ("+inf last", [0.5] * (CELLS - 1) + [INF], CELLS, ["value[%d]" % (CELLS - 1)]),
    ("-inf", [0.5] * 5 + [-INF] + [0.5] * (CELLS - 6), CELLS, ["value[5]"]),
    ("-0.1", [0.5, -0.1] + [0.5] * (CELLS - 2), CELLS, ["value[1]", "-0.1"]),
    ("1.1", [0.5, 0.5, 1.1] + [0.5] * (CELLS - 3), CELLS, ["value[2]", "1.1"]),
    ("just above 1 in float32", [0.5] * 3 + [1.0000001] + [0.5] * (CELLS - 4), CELLS, ["value[3]"]),
    ("tiny negative", [0.5] * 4 + [-1e-30] + [0.5] * (CELLS - 5), CELLS, ["value[4]"]),
]


def advertised(service):
    try:
        return rosgraph.Master("/test_hostile_requests").lookupService(service) is not None
    except Exception:
        return False


class HostileRequests(unittest.TestCase):
    baseline = None

    @classmethod
    def setUpClass(cls):
        rospy.wait_for_service(NS + "/set_grid", 60)
        rospy.wait_for_service(NS + "/static_map", 60)
        cls.set_grid = rospy.ServiceProxy(NS + "/set_grid", SetGrid)
        cls.map_output = rospy.ServiceProxy(NS + "/map_output", MapOutput)
        cls.static_map = rospy.ServiceProxy(NS + "/static_map", GetMap)
        cls.get_octomap = rospy.ServiceProxy(NS + "/octomap_binary", GetOctomap)
        cls.has_save_map = SaveMap is not None and advertised(NS + "/save_map")
        cls.save_map = rospy.ServiceProxy(NS + "/save_map", SaveMap) if cls.has_save_map else None
        cls.watch = LatchedWatch(NS, TOPICS)
        cls.out = tempfile.mkdtemp(prefix="map_builder_hostile_out_")
        cls.refused = []  # every distinct bad request answered correctly, for the summary

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.out, ignore_errors=True)
        print("\n%d distinct bad requests refused correctly%s" %
              (len(cls.refused), "" if cls.has_save_map else " (save_map not advertised: its cases skipped)"))

    def assertRefused(self, what, response, words):
        self.assertFalse(response.success, what + ": accepted: " + response.message)
        for word in words:
            self.assertIn(word, response.message, what)
        self.refused.append(what)

    def assertNothingChanged(self, what):
        """The node still serves, the maps it serves and has published are the baseline's."""
        base = HostileRequests.baseline
        self.assertIsNotNone(base, "no baseline grid was built")
        rospy.sleep(0.2)  # a wrongly published message would have arrived by now (local host)
        self.assertEqual(self.watch.snapshot(), base["counts"], what + ": a latched topic was republished")
        served = self.static_map().map
        self.assertEqual(served.header.stamp, base["map"].header.stamp, what + ": static_map changed")
        self.assertEqual(served.info, base["map"].info, what)
        self.assertEqual(served.data, base["map"].data, what)
        self.assertEqual(self.get_octomap().map.data, base["octomap"].data, what + ": octomap_binary changed")
        self.assertEqual(directory_entries(ARCHIVE_DIR), base["archive"], what + ": the archive folder changed")

    def test_1_before_any_grid(self):
        refused = self.map_output(value=[0.5] * CELLS, num=CELLS)
        self.assertRefused("map_output before any grid", refused, ["no grid"])
        for name, call in (("static_map", self.static_map), ("octomap_binary", self.get_octomap)):
            with self.assertRaises(rospy.ServiceException, msg=name + " answered before any grid"):
                call()
            self.refused.append(name + " before any grid")
        if self.has_save_map:
            response = self.save_map(directory=self.out, basename="early")
            self.assertRefused("save_map before any grid", response, ["no grid"])
            self.assertEqual(directory_entries(self.out), [])
        self.assertEqual(directory_entries(ARCHIVE_DIR), [])
        # Bad grids are refused before any grid exists too, and still no map is served.
        self.assertRefused("grid_size NaN as the first request", self.set_grid(*with_field(GRID, 3, NAN)),
                           ["grid_size"])
        with self.assertRaises(rospy.ServiceException):
            self.static_map()

    def test_2_baseline(self):
        response = self.set_grid(*GRID)
        self.assertTrue(response.success, response.message)
        self.assertTrue(self.watch.wait_for({t: 1 for t, _ in TOPICS}), "latched maps not received")
        HostileRequests.baseline = {
            "counts": self.watch.snapshot(),
            "map": self.static_map().map,
            "octomap": self.get_octomap().map,
            "archive": directory_entries(ARCHIVE_DIR),
        }
        self.assertEqual(HostileRequests.baseline["map"].info.width, GRID[4])

    def test_3_bad_set_grid(self):
        self.assertGreaterEqual(len(BAD_GRIDS), 30)
        for what, grid, words in BAD_GRIDS:
            self.assertRefused("set_grid " + what, self.set_grid(*grid), words)
        self.assertNothingChanged("set_grid battery")

    def test_4_bad_map_output(self):
        for what, values, num, words in BAD_OUTPUTS:
            self.assertRefused("map_output " + what, self.map_output(value=values, num=num), words)
        self.assertNothingChanged("map_output battery")

    def test_5_refused_set_grid_keeps_the_grid_for_map_output(self):
        # A refused set_grid must not become the grid map_output archives with.
        self.assertFalse(self.set_grid(*with_field(GRID, 4, 0)).success)
        written = self.map_output(value=[0.25] * CELLS, num=CELLS)
        self.assertTrue(written.success, written.message)
        name, _, grid, values = parse_map_file(written.archive_path)
        self.assertEqual(grid, GRID)
        self.assertEqual(values, tuple([0.25] * CELLS))
        self.assertEqual(os.path.dirname(written.archive_path), ARCHIVE_DIR)
        HostileRequests.baseline["archive"] = directory_entries(ARCHIVE_DIR)
        self.assertEqual(HostileRequests.baseline["archive"], [os.path.basename(written.archive_path)])
        self.assertNothingChanged("map_output after a refused set_grid")

    def test_6_bad_save_map(self):
        if not self.has_save_map:
            self.skipTest("save_map is not advertised by this node yet: its bad-request cases are skipped")
        blocker = os.path.join(self.out, "a_file")
        open(blocker, "w").close()
        parent_before = directory_entries(os.path.dirname(self.out))
        before = directory_entries(self.out)
        cases = [
            ("basename with /", self.out, "a/b", ["a/b"]),
            ("basename ..", self.out, "..", [".."]),
            ("basename ../escape", self.out, "../escape", ["../escape"]),
            ("basename .", self.out, ".", ["basename"]),
            ("absolute basename", self.out, "/tmp/map_builder_hostile_abs", ["/tmp/map_builder_hostile_abs"]),
            ("basename with NUL", self.out, "ok\0../../x", ["basename"]),
            ("basename of 300 bytes", self.out, "n" * 300, ["n" * 32]),
            ("directory is a file", blocker, "room", [blocker]),
            ("directory below a file", os.path.join(blocker, "sub"), "room", [blocker]),
        ]
        for what, directory, basename, words in cases:
            self.assertRefused("save_map " + what, self.save_map(directory=directory, basename=basename), words)
        self.assertEqual(directory_entries(self.out), before, "a refused save_map left a file")
        self.assertEqual(directory_entries(os.path.dirname(self.out)), parent_before, "save_map wrote outside")
        self.assertFalse(os.path.exists("/tmp/map_builder_hostile_abs.pgm"))
        self.assertNothingChanged("save_map battery")

    def test_7_still_serving(self):
        self.assertGreaterEqual(len(self.refused), 40, "fewer than 40 distinct bad requests were checked")
        other = with_field(GRID, 4, 31)
        response = self.set_grid(*other)
        self.assertTrue(response.success, response.message)
        self.assertTrue(self.watch.wait_for({t: HostileRequests.baseline["counts"][t] + 1 for t, _ in TOPICS}))
        self.assertEqual(self.static_map().map.info.width, 31)
        # Exactly max_cells is still accepted.
        response = self.set_grid(0.0, 0.0, 0.0, 0.1, MAX_CELLS, 1, 1, 0)
        self.assertTrue(response.success, response.message)


if __name__ == "__main__":
    shutil.rmtree(os.path.dirname(ARCHIVE_DIR), ignore_errors=True)
    rospy.init_node("test_hostile_requests")
    rostest.rosrun("map_builder", "hostile_requests", HostileRequests, sys.argv)
