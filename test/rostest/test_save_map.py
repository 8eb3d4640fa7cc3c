#!/usr/bin/env python3
"""save_map through the running node: the files map_server, octomap and map_builder_cli users read.

Checks the PGM/YAML pair by map_server's loading rules against the published map, the .bt/.ot
payloads against the published OctoMap messages, that map_builder_cli writes the same bytes for
the same grid, and that bad requests write nothing.
"""
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

import roslib.packages
import rospy
import rostest
import yaml
from nav_msgs.msg import OccupancyGrid
from octomap_msgs.msg import Octomap

from map_builder.srv import SaveMap, SetGrid

# Non-square, origin away from zero and off the lattice.
GRID = (-0.87, 0.43, 0.02, 0.05, 150, 97, 24, 3)


def latched(topic, msg_type, timeout=30):
    box = []
    sub = rospy.Subscriber(topic, msg_type, box.append)
    deadline = time.time() + timeout
    while not box and time.time() < deadline:
        time.sleep(0.02)
    sub.unregister()
    return box[-1] if box else None


def load_like_map_server(yaml_path):
    """map_server's rules: image relative to the YAML, p = (255 - v) / 255 unless negate,
    occupied above occupied_thresh, free below free_thresh, unknown between; image row 0 is
    the top of the map (highest y)."""
    meta = yaml.safe_load(open(yaml_path))
    image = os.path.join(os.path.dirname(yaml_path), meta["image"])
    data = open(image, "rb").read()
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    assert fields[0] == b"P5", fields
    width, height, maxval = int(fields[1]), int(fields[2]), int(fields[3])
    pixels = data[pos + 1:]
    assert len(pixels) == width * height
    cells = [0] * (width * height)
    for row in range(height):
        for col in range(width):
            value = pixels[row * width + col]
            p = value / maxval if meta["negate"] else (maxval - value) / maxval
            cell = 100 if p > meta["occupied_thresh"] else (0 if p < meta["free_thresh"] else -1)
            cells[(height - 1 - row) * width + col] = cell
    return meta, width, height, cells


def payload(path):
    data = open(path, "rb").read()
    return data[data.index(b"\ndata\n") + len(b"\ndata\n"):]


class SaveMapTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.wait_for_service("save_map", 60)
        cls.set_grid = rospy.ServiceProxy("set_grid", SetGrid)
        cls.save_map = rospy.ServiceProxy("save_map", SaveMap)
        cls.out = tempfile.mkdtemp(prefix="map_builder_save_")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.out, ignore_errors=True)

    def test_1_before_any_grid_is_refused(self):
        response = self.save_map(directory=self.out, basename="early")
        self.assertFalse(response.success)
        self.assertIn("no grid", response.message)
        self.assertEqual(os.listdir(self.out), [])

    def test_2_files_match_the_published_maps(self):
        self.assertTrue(self.set_grid(*GRID).success)
        response = self.save_map(directory=self.out, basename="room")
        self.assertTrue(response.success, response.message)
        names = sorted(os.path.basename(f) for f in response.files)
        self.assertEqual(names, sorted("room." + e for e in ("pgm", "yaml", "bt", "ot", "binvox", "png")))

        grid = latched("map", OccupancyGrid)
        meta, width, height, cells = load_like_map_server(os.path.join(self.out, "room.yaml"))
        self.assertEqual((width, height), (grid.info.width, grid.info.height))
        self.assertEqual(meta["image"], "room.pgm")
        self.assertAlmostEqual(meta["resolution"], GRID[3])
        self.assertEqual(meta["origin"], [GRID[0], GRID[1], 0.0])
        self.assertEqual(cells, list(grid.data))

        binary = latched("octomap_binary", Octomap)
        full = latched("octomap_full", Octomap)
        to_bytes = lambda data: bytes(b & 0xFF for b in data)
        self.assertEqual(payload(os.path.join(self.out, "room.bt")), to_bytes(binary.data))
        self.assertEqual(payload(os.path.join(self.out, "room.ot")), to_bytes(full.data))
        self.assertFalse([f for f in os.listdir(self.out) if f.startswith(".")], "temporary files left")

    def test_3_cli_writes_the_same_bytes(self):
        self.assertTrue(self.set_grid(*GRID).success)
        self.assertTrue(self.save_map(directory=self.out, basename="EnvSampleWithBumpAndObstacle").success)
        cli_out = os.path.join(self.out, "cli")
        model = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                             "models", "EnvSampleWithBumpAndObstacle.wrl")
        # The built CLI of this workspace (rosrun would also see other builds below the checkout).
        cli = roslib.packages.find_node("map_builder", "map_builder_cli")[0]
        subprocess.check_call([cli, "--model", model, "--grid"] +
                              [str(v) for v in GRID] + ["--out", cli_out, "--quiet"])
        for ext in ("pgm", "yaml", "bt", "ot", "binvox", "png"):
            name = "EnvSampleWithBumpAndObstacle." + ext
            with open(os.path.join(self.out, name), "rb") as a, open(os.path.join(cli_out, name), "rb") as b:
                self.assertEqual(a.read(), b.read(), name + " differs between save_map and map_builder_cli")

    def test_4_bad_requests_write_nothing(self):
        self.assertTrue(self.set_grid(*GRID).success)
        blocker = os.path.join(self.out, "a_file")
        open(blocker, "w").close()
        before = sorted(os.listdir(self.out))
        cases = [
            (self.out, "a/b", "a/b"),
            (self.out, "..", ".."),
            (self.out, "../escape", "../escape"),
            (os.path.join(blocker, "sub"), "room2", blocker),
        ]
        for directory, basename, named in cases:
            response = self.save_map(directory=directory, basename=basename)
            self.assertFalse(response.success, (directory, basename))
            self.assertIn(named, response.message)
        self.assertEqual(sorted(os.listdir(self.out)), before)


if __name__ == "__main__":
    rospy.init_node("test_save_map")
    rostest.rosrun("map_builder", "save_map", SaveMapTest, sys.argv)
