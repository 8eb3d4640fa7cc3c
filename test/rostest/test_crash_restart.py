#!/usr/bin/env python3
"""Crash and restart: the node is killed with SIGKILL while it writes the archive of a large grid
(the moment it holds a file in the archive folder open). The folder must then hold only complete,
valid archives (no partial or temporary file); restarted on the same folder, the node serves again
and reuses the newest complete archive (reuse_latest_archive), and archives again.
"""
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
import unittest

import roslib.packages
import rospy
import rostest

from hostile_common import cells_of, directory_entries, parse_map_file, stop
from map_builder.msg import ProbabilityGrid
from map_builder.srv import MapOutput, SetGrid

ARCHIVE_DIR = "/tmp/map_builder_crash/archive"
NS = "/crash"
NODE = roslib.packages.find_node("map_builder", "map_builder_node")[0]
BIG = (-0.463, -0.463, 0.037, 0.05, 160, 160, 36, 4)  # 1 024 000 cells: an 8 MB archive
CELLS = cells_of(BIG)


def start():
    rospy.set_param(NS + "/map_builder/probability_data_file", ARCHIVE_DIR + "/")
    rospy.set_param(NS + "/map_builder/reuse_latest_archive", True)
    return subprocess.Popen([NODE, "__name:=map_builder", "__ns:=" + NS], stdout=subprocess.DEVNULL,
                            stderr=subprocess.STDOUT)


def holds_archive_file(pid):
    """True while the process has a file in the archive folder open (O_TMPFILE shows as '#<inode> (deleted)')."""
    try:
        for fd in os.listdir("/proc/%d/fd" % pid):
            try:
                if os.readlink("/proc/%d/fd/%s" % (pid, fd)).startswith(ARCHIVE_DIR + "/"):
                    return True
            except OSError:
                pass
    except OSError:
        pass
    return False


def values(tag):
    return [((i * 13 + tag) % 257) / 256.0 for i in range(CELLS)]


class CrashRestart(unittest.TestCase):
    def test_killed_during_map_output(self):
        node = start()
        try:
            rospy.wait_for_service(NS + "/set_grid", 60)
            set_grid = rospy.ServiceProxy(NS + "/set_grid", SetGrid)
            map_output = rospy.ServiceProxy(NS + "/map_output", MapOutput)
            built = set_grid(*BIG)
            self.assertTrue(built.success, built.message)
            first = map_output(value=values(1), num=CELLS)
            self.assertTrue(first.success, first.message)

            # The second map_output is killed in the middle of its write.
            killed_while_writing = [False]
            request = threading.Thread(target=lambda: self._call_ignoring_errors(map_output, values(2)))
            request.start()
            deadline = time.time() + 60
            while time.time() < deadline and node.poll() is None:
                if holds_archive_file(node.pid):
                    killed_while_writing[0] = True
                    break
            node.send_signal(signal.SIGKILL)
            node.wait(30)
            request.join(30)
            self.assertTrue(killed_while_writing[0], "the node never held an archive file open")
        finally:
            stop(node)

        # Only complete, valid archives: the first one, and the second only if it was complete.
        entries = directory_entries(ARCHIVE_DIR)
        self.assertIn(os.path.basename(first.archive_path), entries)
        newest = None
        for name in entries:
            path = os.path.join(ARCHIVE_DIR, name)
            self.assertTrue(name.endswith(".map") and not name.startswith("."), "left behind: " + name)
            _, _, grid, stored = parse_map_file(path)  # raises on a partial file
            self.assertEqual(grid, BIG)
            self.assertIn(list(stored[:300]), [values(1)[:300], values(2)[:300]])
            newest = path if newest is None or name > os.path.basename(newest) else newest
        print("after the kill: %s" % entries)

        # Restarted on the same folder: it serves, reuses the newest complete archive, archives again.
        received = []
        sub = rospy.Subscriber(NS + "/probability_map", ProbabilityGrid, received.append)
        node = start()
        try:
            rospy.wait_for_service(NS + "/set_grid", 60)
            set_grid = rospy.ServiceProxy(NS + "/set_grid", SetGrid)
            built = set_grid(*BIG)
            self.assertTrue(built.success, built.message)
            self.assertTrue(built.probability_reused, built.message)
            deadline = time.time() + 30
            while not received and time.time() < deadline:
                time.sleep(0.05)
            self.assertTrue(received, "no probability_map after the restart")
            self.assertEqual(received[-1].source_file, newest)
            self.assertEqual(list(received[-1].probability), list(parse_map_file(newest)[3]))
            again = rospy.ServiceProxy(NS + "/map_output", MapOutput)(value=values(3), num=CELLS)
            self.assertTrue(again.success, again.message)
            self.assertEqual(list(parse_map_file(again.archive_path)[3]), values(3))
        finally:
            sub.unregister()
            stop(node)

    @staticmethod
    def _call_ignoring_errors(call, data):
        try:
            call(value=data, num=len(data))
        except Exception:  # the node is killed under it
            pass


if __name__ == "__main__":
    shutil.rmtree(os.path.dirname(ARCHIVE_DIR), ignore_errors=True)
    rospy.init_node("test_crash_restart")
    rostest.rosrun("map_builder", "crash_restart", CrashRestart, sys.argv)
