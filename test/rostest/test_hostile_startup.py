#!/usr/bin/env python3
"""Hostile configuration: nodes started with invalid parameters, bad models and archive folders
that cannot be written.

- An invalid parameter: the node exits with a non-zero code and a message naming the parameter.
- A bad model: the node stays up, every set_grid answers with an error naming the model file and
  the reason, static_map has no map, map_output has no grid.
- An archive folder that is a file, lies below a file, is read-only, is full or exceeds the
  process's file-size limit: map_output answers with the reason, the node keeps serving, the
  published map stays as it was and no file (partial or temporary) is left.
"""
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

import roslib.packages
import rospkg
import rospy
import rostest
from nav_msgs.srv import GetMap

from hostile_common import cells_of, directory_entries, parse_map_file, stop
from map_builder.srv import MapOutput, SetGrid

try:
    from map_builder.srv import SaveMap
except ImportError:
    SaveMap = None

GRID = (-0.463, -0.463, 0.037, 0.1, 30, 20, 10, 2)  # 7200 cells: an archive of 57 652 bytes
CELLS = cells_of(GRID)
NODE = roslib.packages.find_node("map_builder", "map_builder_node")[0]
DATA = os.path.join(rospkg.RosPack().get_path("map_builder"), "test", "data")
GOOD_MODEL = os.path.join(rospkg.RosPack().get_path("map_builder"), "models", "EnvSampleWithBumpAndObstacle.wrl")
NAN, INF = float("nan"), float("inf")

GOOD_GRID_DICT = {"origin_x": 0.0, "origin_y": 0.0, "origin_z": 0.0, "grid_size": 0.1,
                  "grid_number_x": 10, "grid_number_y": 10, "grid_number_z_hi": 5, "grid_number_z_lo": 0}

# (case, parameters, the words the start-up error must contain)
BAD_PARAMETERS = [
    ("max_cells -1", {"max_cells": -1}, ["max_cells", "-1"]),
    ("max_cells 0", {"max_cells": 0}, ["max_cells"]),
    ("max_cells 1.5", {"max_cells": 1.5}, ["max_cells"]),
    ("max_cells text", {"max_cells": "many"}, ["max_cells", "many"]),
    # What rosparam makes of "max_cells: 3.0e9" (YAML 1.1 needs the exponent's sign for a float).
    ("max_cells 3.0e9 read as text", {"max_cells": "3.0e9"}, ["max_cells", "3.0e9", "write 3.0e+9"]),
    ("threads -1", {"threads": -1}, ["threads", "-1"]),
    ("threads 5000", {"threads": 5000}, ["threads", "5000"]),
    ("model_scale 0", {"model_scale": 0.0}, ["model_scale"]),
    ("model_scale -2", {"model_scale": -2.0}, ["model_scale", "-2"]),
    ("model_scale NaN", {"model_scale": NAN}, ["model_scale", "nan"]),
    ("model_scale inf", {"model_scale": INF}, ["model_scale", "inf"]),
    ("model_scale text", {"model_scale": "big"}, ["model_scale", "big"]),
    ("model_pose 3 values", {"model_pose": [1.0, 2.0, 3.0]}, ["model_pose"]),
    ("model_pose 7 values", {"model_pose": [0.0] * 7}, ["model_pose"]),
    ("model_pose NaN", {"model_pose": [0.0, NAN, 0.0, 0.0, 0.0, 0.0]}, ["model_pose[1]", "nan"]),
    ("model_pose inf yaw", {"model_pose": [0.0, 0.0, 0.0, 0.0, 0.0, -INF]}, ["model_pose[5]", "inf"]),
    ("model_pose text", {"model_pose": "up"}, ["model_pose"]),
    ("ground_clearance -0.1", {"ground_clearance": -0.1}, ["ground_clearance", "-0.1"]),
    ("ground_clearance NaN", {"ground_clearance": NAN}, ["ground_clearance", "nan"]),
    ("projection_max_height -1", {"projection_max_height": -1.0}, ["projection_max_height", "-1"]),
    ("projection_max_height under ground_clearance", {"projection_max_height": 0.1, "ground_clearance": 0.2},
     ["projection_max_height", "ground_clearance"]),
    ("fill_interior 2", {"fill_interior": 2}, ["fill_interior", "true or false"]),
    ("publish_markers text", {"publish_markers": "maybe"}, ["publish_markers", "maybe"]),
    ("reuse_latest_archive 1", {"reuse_latest_archive": 1}, ["reuse_latest_archive"]),
    ("frame_id empty", {"frame_id": ""}, ["frame_id"]),
    ("frame_id number", {"frame_id": 7}, ["frame_id", "7"]),
    ("probability_data_file empty", {"probability_data_file": ""}, ["probability_data_file"]),
    ("probability_data_file number", {"probability_data_file": 5}, ["probability_data_file"]),
    ("map_model number", {"map_model": 5}, ["map_model"]),
    ("map_model unknown package", {"map_model": "package://no_such_package_here/world.wrl"},
     ["map_model", "no_such_package_here"]),
    ("initial_grid text", {"initial_grid": "now"}, ["initial_grid"]),
    ("initial_grid missing a field", {"initial_grid": {k: v for k, v in GOOD_GRID_DICT.items() if k != "grid_size"}},
     ["initial_grid", "grid_size"]),
    ("initial_grid grid_size 0", {"initial_grid": dict(GOOD_GRID_DICT, grid_size=0.0)}, ["initial_grid", "grid_size"]),
    ("initial_grid count over int16", {"initial_grid": dict(GOOD_GRID_DICT, grid_number_x=40000)},
     ["initial_grid", "grid_number_x"]),
    ("initial_grid over max_cells", {"initial_grid": GOOD_GRID_DICT, "max_cells": 499}, ["initial_grid", "max_cells"]),
    ("max_dense_cells 0", {"max_dense_cells": 0}, ["max_dense_cells"]),
    ("max_dense_cells text", {"max_dense_cells": "lots"}, ["max_dense_cells", "lots"]),
    ("initial_grid in tiles with fill_interior",
     {"initial_grid": GOOD_GRID_DICT, "max_dense_cells": 499, "fill_interior": True},
     ["initial_grid", "max_dense_cells = 499", "fill_interior"]),
]


def write(path, data):
    with open(path, "wb") as f:
        f.write(data)
    return path


def bad_models(folder):
    """(case, model path, extra parameters, words the set_grid error must contain besides the path)."""
    import random
    rng = random.Random(7)
    garbage = bytes(rng.randrange(256) for _ in range(4096))
    binary_stl = b"truncated".ljust(80, b" ") + (1000).to_bytes(4, "little") + b"\0" * 100
    fifo = os.path.join(folder, "pipe.stl")
    os.mkfifo(fifo)
    write(os.path.join(folder, "self.wrl"), b"#VRML V2.0 utf8\nInline { url \"self.wrl\" }\nShape { geometry Box { } }\n")
    return [
        ("empty VRML", os.path.join(DATA, "empty.wrl"), {}, ["empty"]),
        ("empty STL", write(os.path.join(folder, "empty.stl"), b""), {}, ["empty"]),
        ("truncated VRML", os.path.join(DATA, "truncated.wrl"), {}, ["parse"]),
        ("garbled VRML", os.path.join(DATA, "garbled.wrl"), {}, ["parse"]),
        ("truncated binary STL", write(os.path.join(folder, "truncated.stl"), binary_stl), {}, ["binary STL"]),
        ("garbage STL", os.path.join(DATA, "garbage.stl"), {}, ["binary STL"]),
        ("garbage COLLADA", write(os.path.join(folder, "garbage.dae"), garbage), {}, ["assimp"]),
        ("garbage VRML", write(os.path.join(folder, "garbage.wrl"), garbage), {}, ["VRML"]),
        ("coordinate 1e30", os.path.join(DATA, "huge_coordinate.obj"), {}, ["e+30", "1e9"]),
        ("coordinate NaN", os.path.join(DATA, "nan_coordinate.obj"), {}, ["finite"]),
        ("scaled to 1e30", os.path.join(DATA, "cube_quads.obj"), {"model_scale": 1e30}, ["1e9"]),
        ("placed at 1e30", os.path.join(DATA, "cube_quads.obj"), {"model_pose": [1e30, 0.0, 0.0, 0.0, 0.0, 0.0]},
         ["1e9"]),
        ("a directory", os.path.join(DATA, "inline"), {}, ["directory"]),
        ("missing", os.path.join(folder, "no_such_model.wrl"), {}, ["does not exist"]),
        ("a FIFO", fifo, {}, ["not a regular file"]),
        ("a device", "/dev/zero", {}, ["not a regular file"]),
        ("an Inline of itself", os.path.join(folder, "self.wrl"), {}, ["cycle"]),
        ("no geometry", os.path.join(DATA, "no_geometry.wrl"), {}, ["no geometry"]),
    ]


def can_mount_tmpfs(folder):
    try:
        subprocess.check_call(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", folder],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except (OSError, subprocess.CalledProcessError):
        return False
    subprocess.call(["umount", folder])
    return True


class Node:
    """One map_builder_node process in its own namespace, its parameters set on the master first."""

    count = 0

    def __init__(self, tag, params, limit_file_size=None):
        Node.count += 1
        self.ns = "/%s_%d" % (tag, Node.count)
        for key, value in params.items():
            rospy.set_param(self.ns + "/map_builder/" + key, value)
        self.log = tempfile.NamedTemporaryFile(prefix="map_builder_hostile_", suffix=".log", delete=False)

        def limits():
            if limit_file_size is not None:
                resource.setrlimit(resource.RLIMIT_FSIZE, (limit_file_size, limit_file_size))

        self.process = subprocess.Popen([NODE, "__name:=map_builder", "__ns:=" + self.ns], stdout=self.log,
                                        stderr=subprocess.STDOUT, preexec_fn=limits)

    def output(self):
        self.log.flush()
        return open(self.log.name, errors="replace").read()

    def wait_for_service(self, name, timeout=60):
        deadline = time.time() + timeout
        while time.time() < deadline and self.process.poll() is None:
            try:
                rospy.wait_for_service(self.ns + "/" + name, 0.5)
                return True
            except rospy.ROSException:
                pass
        return False

    def proxy(self, name, srv):
        return rospy.ServiceProxy(self.ns + "/" + name, srv)

    def close(self):
        stop(self.process)
        self.log.close()
        os.unlink(self.log.name)


class HostileStartup(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="map_builder_hostile_startup_")

    @classmethod
    def tearDownClass(cls):
        subprocess.call(["umount", "-l", os.path.join(cls.tmp, "small")], stderr=subprocess.DEVNULL)
        subprocess.call(["umount", "-l", os.path.join(cls.tmp, "readonly")], stderr=subprocess.DEVNULL)
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_invalid_parameters_stop_the_node(self):
        # Started a few at a time: each is a whole process on a small machine. Every case is
        # checked before the test fails, so one report lists them all.
        problems = []
        for first in range(0, len(BAD_PARAMETERS), 6):
            batch = [(case, words, Node("bad_param", params)) for case, params, words in BAD_PARAMETERS[first:first + 6]]
            for case, words, node in batch:
                try:
                    code = node.process.wait(30)
                except subprocess.TimeoutExpired:
                    code = None
                output = node.output()
                node.close()
                if code is None:
                    problems.append("%s: the node did not exit (output: %s)" % (case, output[-300:]))
                elif code == 0:
                    problems.append("%s: exit code 0" % case)
                problems += ["%s: the start-up error does not name %r: %s" % (case, word, output[-300:])
                             for word in words if word not in output]
        self.assertEqual(problems, [])

    def test_bad_models_are_answered_with_the_error(self):
        folder = os.path.join(self.tmp, "models")
        os.makedirs(folder)
        nodes = [(case, path, words, Node("bad_model", dict(extra, map_model=path)))
                 for case, path, extra, words in bad_models(folder)]
        try:
            for case, path, words, node in nodes:
                self.assertTrue(node.wait_for_service("set_grid"), case + ": no set_grid: " + node.output()[-400:])
                for _ in range(2):  # the same answer every time
                    response = node.proxy("set_grid", SetGrid)(*GRID)
                    self.assertFalse(response.success, case)
                    for word in [path] + words:
                        self.assertIn(word, response.message, case)
                with self.assertRaises(rospy.ServiceException, msg=case):
                    node.proxy("static_map", GetMap)()
                refused = node.proxy("map_output", MapOutput)(value=[0.5] * CELLS, num=CELLS)
                self.assertFalse(refused.success, case)
                self.assertIn("no grid", refused.message, case)
                self.assertIsNone(node.process.poll(), case + ": the node exited")
        finally:
            for _, _, _, node in nodes:
                node.close()

    def check_unwritable_archive(self, case, archive, folder, words, limit_file_size=None):
        """map_output into `archive` is refused with `words`; nothing in `folder` changes; the node serves on."""
        node = Node("bad_archive", {"probability_data_file": archive}, limit_file_size)
        try:
            self.assertTrue(node.wait_for_service("set_grid"), case + ": " + node.output()[-400:])
            built = node.proxy("set_grid", SetGrid)(*GRID)
            self.assertTrue(built.success, case + ": " + built.message)
            served = node.proxy("static_map", GetMap)().map
            before = directory_entries(folder)
            for attempt in range(2):
                response = node.proxy("map_output", MapOutput)(value=[0.5] * CELLS, num=CELLS)
                self.assertFalse(response.success, "%s: archived %s" % (case, response.archive_path))
                for word in words:
                    self.assertIn(word, response.message, case)
                self.assertEqual(directory_entries(folder), before, case + ": a file was left behind")
            self.assertIsNone(node.process.poll(), case + ": the node died (output: %s)" % node.output()[-400:])
            again = node.proxy("static_map", GetMap)().map
            self.assertEqual(again.header.stamp, served.header.stamp, case)
            self.assertEqual(again.data, served.data, case)
            self.assertTrue(node.proxy("set_grid", SetGrid)(*GRID).success, case + ": set_grid after the fault")
            if SaveMap is not None and node.wait_for_service("save_map", 2):
                response = node.proxy("save_map", SaveMap)(directory=folder, basename="saved")
                if not os.access(folder, os.W_OK) or words[0] in ("No space left", "File too large"):
                    self.assertFalse(response.success, case + ": save_map")
                    self.assertEqual(directory_entries(folder), before, case + ": save_map left a file")
        finally:
            node.close()

    def test_archive_folder_is_a_file(self):
        blocker = write(os.path.join(self.tmp, "not_a_folder"), b"keep me")
        self.check_unwritable_archive("archive is a file", blocker, self.tmp, [blocker, "not a directory"])
        self.check_unwritable_archive("archive below a file", blocker + "/sub/", self.tmp, [blocker])
        self.check_unwritable_archive("archive .map below a file", blocker + "/x.map", self.tmp, [blocker])
        self.assertEqual(open(blocker, "rb").read(), b"keep me")

    def test_archive_on_a_full_disk(self):
        small = os.path.join(self.tmp, "small")
        os.makedirs(small)
        if not can_mount_tmpfs(small):
            self.skipTest("cannot mount a tmpfs here (no CAP_SYS_ADMIN); the file-size limit case covers it")
        subprocess.check_call(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", small])
        try:
            # Fill it up to the last byte: unbuffered 4 KiB writes, then single bytes.
            filler = os.open(os.path.join(small, "filler"), os.O_WRONLY | os.O_CREAT)
            for chunk in (4096, 1):
                try:
                    while True:
                        os.write(filler, b"\xff" * chunk)
                except OSError:
                    pass
            os.close(filler)
            self.check_unwritable_archive("full disk", small + "/", small, ["No space left"])
        finally:
            subprocess.call(["umount", small])

    def test_archive_on_a_read_only_filesystem(self):
        # Root ignores permission bits, so an unwritable folder needs a read-only mount.
        readonly = os.path.join(self.tmp, "readonly")
        os.makedirs(readonly)
        if not can_mount_tmpfs(readonly):
            self.skipTest("cannot mount a tmpfs here (no CAP_SYS_ADMIN)")
        subprocess.check_call(["mount", "-t", "tmpfs", "-o", "size=64k,ro", "tmpfs", readonly])
        try:
            self.check_unwritable_archive("read-only", readonly + "/", readonly, ["Read-only file system"])
        finally:
            subprocess.call(["umount", readonly])

    def test_archive_over_the_file_size_limit(self):
        # RLIMIT_FSIZE of 16 KiB (ulimit -f): the 57 652-byte archive cannot be written.
        folder = os.path.join(self.tmp, "limited")
        os.makedirs(folder)
        self.check_unwritable_archive("file-size limit", folder + "/", folder, ["File too large"],
                                      limit_file_size=16384)

    def test_a_bad_archive_to_reuse_is_a_warning_only(self):
        folder = os.path.join(self.tmp, "reuse")
        os.makedirs(folder)
        cases = [("garbage .map", write(os.path.join(folder, "garbage.map"), b"\x01" * 1000)),
                 ("empty .map", write(os.path.join(folder, "empty.map"), b"")),
                 ("a folder named .map", os.path.join(folder, "folder.map"))]
        os.makedirs(cases[-1][1])
        for case, archive in cases:
            node = Node("bad_reuse", {"probability_data_file": archive})
            try:
                self.assertTrue(node.wait_for_service("set_grid"), case + ": " + node.output()[-400:])
                response = node.proxy("set_grid", SetGrid)(*GRID)
                self.assertTrue(response.success, case + ": " + response.message)
                self.assertFalse(response.probability_reused, case)
                # map_output still archives next to the named file.
                written = node.proxy("map_output", MapOutput)(value=[0.75] * CELLS, num=CELLS)
                self.assertTrue(written.success, case + ": " + written.message)
                self.assertEqual(os.path.dirname(written.archive_path), folder)
                self.assertEqual(parse_map_file(written.archive_path)[2], GRID)
                os.unlink(written.archive_path)
            finally:
                node.close()


if __name__ == "__main__":
    rospy.init_node("test_hostile_startup")
    rostest.rosrun("map_builder", "hostile_startup", HostileStartup, sys.argv)
