#!/usr/bin/env python3
"""Load and concurrency: 8 clients mix set_grid, map_output, static_map and octomap_binary for 60 s
(after a 20 s warm-up of the same mix).

Each grid below has its own resolution and cell count, so every answer tells which grid it is
for; it must then equal what that grid gave when asked alone (sequentially, before the load).
Every successful map_output must be a complete archive, parsed independently, holding exactly
the grid its cell count names and the values sent. The node must not crash, and its resident
size after the last call must be within 10 % of that after the first ten calls.
"""
import os
import random
import shutil
import sys
import threading
import time
import unittest

import rospy
import rostest
from nav_msgs.srv import GetMap
from octomap_msgs.srv import GetOctomap

from hostile_common import cells_of, directory_entries, node_pid, parse_map_file, rss_kib
from map_builder.srv import MapOutput, SetGrid

NS = "/load"
ARCHIVE_DIR = "/tmp/map_builder_load/archive"
DURATION_S = 60.0
WARM_UP_S = 20.0
CLIENTS = 8
GRIDS = [
    (-0.463, -0.463, 0.037, 0.1, 60, 50, 12, 2),   # 42 000 cells
    (-1.0, -1.0, 0.0, 0.2, 30, 25, 6, 1),          # 5 250
    (-0.51, -0.37, 0.013, 0.05, 80, 60, 20, 4),    # 115 200
    (0.0, 0.0, 0.0, 0.25, 20, 20, 4, 0),           # 1 600
]
BY_RESOLUTION = {grid[3]: k for k, grid in enumerate(GRIDS)}
BY_CELLS = {cells_of(grid): k for k, grid in enumerate(GRIDS)}


def values_for(cells, tag):
    # float32-exact probabilities, different for every call.
    return [((i * 7 + tag) % 129) / 128.0 for i in range(cells)]


class Load(unittest.TestCase):
    def test_concurrent_clients(self):
        rospy.wait_for_service(NS + "/set_grid", 60)
        pid = node_pid(NS + "/map_builder")
        set_grid = rospy.ServiceProxy(NS + "/set_grid", SetGrid)
        static_map = rospy.ServiceProxy(NS + "/static_map", GetMap)
        get_octomap = rospy.ServiceProxy(NS + "/octomap_binary", GetOctomap)

        # Each grid alone: its counts, 2D map and OctoMap are the references.
        reference = []
        for grid in GRIDS:
            built = set_grid(*grid)
            self.assertTrue(built.success, built.message)
            served = static_map().map
            self.assertEqual(sum(1 for v in served.data if v == 100), built.occupied_cells_2d)
            self.assertEqual((served.info.width, served.info.height), (grid[4], grid[5]))
            reference.append({"3d": built.occupied_cells_3d, "2d": built.occupied_cells_2d, "map": served.data,
                              "octomap": get_octomap().map.data})

        failures, archives = [], []
        calls = [0]
        rss = {}
        lock = threading.Lock()
        # The 60 s start when every client has warmed up.
        warm_up_end = time.time() + WARM_UP_S
        stop_at = [time.time() + 3600]
        warmed_up = threading.Barrier(CLIENTS, action=lambda: stop_at.__setitem__(0, time.time() + DURATION_S))

        def count_call():
            with lock:
                calls[0] += 1
                if calls[0] == 10:
                    rss["first_ten"] = rss_kib(pid)

        def client(seed):
            rng = random.Random(seed)
            # Persistent connections, as a long-running client keeps them: tens of thousands of
            # short-lived TCP connections a minute would test the kernel's port reuse instead.
            proxies = {"set_grid": rospy.ServiceProxy(NS + "/set_grid", SetGrid, persistent=True),
                       "map_output": rospy.ServiceProxy(NS + "/map_output", MapOutput, persistent=True),
                       "static_map": rospy.ServiceProxy(NS + "/static_map", GetMap, persistent=True),
                       "octomap": rospy.ServiceProxy(NS + "/octomap_binary", GetOctomap, persistent=True)}
            tag = seed * 100000
            # Warm-up, not counted: the same mix for WARM_UP_S, so that the node's per-connection
            # buffers and malloc arenas have reached their working size before the first ten calls.
            for phase_end, counted in ((warm_up_end, False), (None, True)):
                if counted:
                    warmed_up.wait()
                    phase_end = stop_at[0]
                tag = mixed_calls(rng, proxies, tag, phase_end, counted)

        def mixed_calls(rng, proxies, tag, phase_end, counted):
            while time.time() < phase_end:
                op = rng.choice(["set_grid"] * 3 + ["map_output"] * 2 + ["static_map"] * 3 + ["octomap"] * 2)
                k = rng.randrange(len(GRIDS))
                try:
                    if op == "set_grid":
                        r = proxies["set_grid"](*GRIDS[k])
                        if not r.success or (r.occupied_cells_3d, r.occupied_cells_2d) != (
                                reference[k]["3d"], reference[k]["2d"]):
                            failures.append("set_grid %d: %s %d %d" % (k, r.message, r.occupied_cells_3d,
                                                                      r.occupied_cells_2d))
                    elif op == "map_output":
                        tag += 1
                        values = values_for(cells_of(GRIDS[k]), tag)
                        r = proxies["map_output"](value=values, num=len(values))
                        if r.success:
                            archives.append((r.archive_path, k, tag))
                        elif "cells" not in r.message:
                            # Refused only because another client had set another grid.
                            failures.append("map_output %d refused: %s" % (k, r.message))
                    elif op == "static_map":
                        m = proxies["static_map"]().map
                        j = BY_RESOLUTION.get(round(m.info.resolution, 6))
                        if j is None or m.data != reference[j]["map"] or m.info.width != GRIDS[j][4]:
                            failures.append("static_map of resolution %g differs" % m.info.resolution)
                    else:
                        o = proxies["octomap"]().map
                        j = BY_RESOLUTION.get(round(o.resolution, 6))
                        if j is None or o.data != reference[j]["octomap"]:
                            failures.append("octomap_binary of resolution %g differs" % o.resolution)
                except Exception as e:  # a crashed or hung node shows up here
                    failures.append("%s %d: %r" % (op, k, e))
                if counted:
                    count_call()
            return tag

        samples = []  # (s, KiB) every 5 s: shows a leak's slope if the check fails

        def monitor():
            while stop_at[0] > time.time() + DURATION_S + 1:  # not warmed up yet
                time.sleep(0.05)
            warmed_up_at = stop_at[0] - DURATION_S
            while time.time() < stop_at[0]:
                samples.append((round(time.time() - warmed_up_at), rss_kib(pid)))
                time.sleep(5)

        threads = [threading.Thread(target=client, args=(seed,)) for seed in range(1, CLIENTS + 1)]
        threads.append(threading.Thread(target=monitor))
        for t in threads:
            t.start()
        for t in threads:
            t.join(DURATION_S + 120)
        rss["last"] = rss_kib(pid)
        print("%d calls, %d archives, RSS after ten calls %d KiB, after the last %d KiB, samples %s" %
              (calls[0], len(archives), rss["first_ten"], rss["last"], samples))

        self.assertFalse(any(t.is_alive() for t in threads), "a client hung")
        self.assertEqual(failures[:10], [])
        self.assertGreater(calls[0], 8 * 20, "too few calls to call this load")
        self.assertTrue(os.path.exists("/proc/%d" % pid), "the node died")
        self.assertGreater(len(archives), 0)
        self.assertLessEqual(abs(rss["last"] - rss["first_ten"]), 0.10 * rss["first_ten"],
                             "resident size %d KiB after the first ten calls, %d KiB after the last (%s)" %
                             (rss["first_ten"], rss["last"], samples))

        # Every archive is complete, holds the grid of its values and the values sent, nothing else.
        for path, k, tag in archives:
            name, _, grid, values = parse_map_file(path)
            self.assertEqual(grid, GRIDS[BY_CELLS[len(values)]], path)
            self.assertEqual(grid, GRIDS[k], path)
            self.assertEqual(list(values), values_for(cells_of(GRIDS[k]), tag), path)
        self.assertEqual(sorted(directory_entries(ARCHIVE_DIR)), sorted(os.path.basename(a[0]) for a in archives))


if __name__ == "__main__":
    shutil.rmtree(os.path.dirname(ARCHIVE_DIR), ignore_errors=True)
    rospy.init_node("test_load")
    rostest.rosrun("map_builder", "load", Load, sys.argv)
