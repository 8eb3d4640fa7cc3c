"""Helpers shared by the hostile-input, load and crash rostests (not a test itself).

Everything here is written from the contract, independently of the node's code: the .map parser
follows the byte table of doc/contract.md section 5, the expected cell counts are worked out per request.
"""
import math
import os
import struct
import subprocess
import time
import xmlrpc.client

import rosgraph
import rospy

ARCHIVE_NAME_LIMIT = 256


def parse_map_file(path):
    """Reads and validates a .map archive; returns (name, date, grid8, probabilities) or raises ValueError."""
    data = open(path, "rb").read()
    nul = data.find(b"\0", 0, ARCHIVE_NAME_LIMIT)
    if nul < 0:
        raise ValueError("%s: model name not terminated within 256 bytes" % path)
    name = data[:nul].decode("ascii")
    pos = nul + 1
    if len(data) < pos + 52:
        raise ValueError("%s: %d bytes, shorter than its header" % (path, len(data)))
    date = struct.unpack_from("<6H", data, pos)
    pos += 12
    origin_and_size = struct.unpack_from("<4d", data, pos)
    pos += 32
    counts = struct.unpack_from("<4H", data, pos)
    pos += 8
    if not (1 <= date[1] <= 12 and 1 <= date[2] <= 31 and date[3] <= 23 and date[4] <= 59 and date[5] <= 60):
        raise ValueError("%s: date %s out of range" % (path, date))
    if not all(math.isfinite(v) for v in origin_and_size) or origin_and_size[3] <= 0:
        raise ValueError("%s: bad grid %s" % (path, origin_and_size))
    cells = counts[0] * counts[1] * (counts[2] + counts[3])
    if cells == 0 or len(data) != pos + 8 * cells:
        raise ValueError("%s: %d bytes, header says %d" % (path, len(data), pos + 8 * cells))
    values = struct.unpack_from("<%dd" % cells, data, pos)
    if not all(0.0 <= v <= 1.0 for v in values):
        raise ValueError("%s: a probability outside [0, 1]" % path)
    return name, date, origin_and_size + counts, values


def directory_entries(path):
    """Every entry of a directory (hidden and temporary files included); [] when it does not exist."""
    return sorted(os.listdir(path)) if os.path.isdir(path) else []


def cells_of(grid):
    return grid[4] * grid[5] * (grid[6] + grid[7])


def node_pid(node_name):
    """The process id of a ROS node, asked through the node's own XML-RPC API (getPid)."""
    master = rosgraph.Master("/hostile_test")
    uri = master.lookupNode(node_name)
    code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/hostile_test")
    if code != 1:
        raise RuntimeError("getPid failed for " + node_name)
    return pid


def status_kib(pid, field):
    """A memory figure of /proc/<pid>/status in KiB: VmRSS (resident now), VmHWM (its peak), ..."""
    with open("/proc/%d/status" % pid) as status:
        for line in status:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    raise RuntimeError("no %s for pid %d" % (field, pid))


def rss_kib(pid):
    return status_kib(pid, "VmRSS")


def stop(process, timeout=20):
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


class LatchedWatch:
    """Counts the messages arriving on a node's latched map topics, keeping the last of each."""

    def __init__(self, namespace, topics):
        self.count = {}
        self.last = {}
        self.subscribers = []
        for topic, msg_type in topics:
            name = namespace + "/" + topic
            self.count[topic] = 0
            self.subscribers.append(rospy.Subscriber(name, msg_type, self._callback, callback_args=topic))

    def _callback(self, msg, topic):
        self.last[topic] = msg
        self.count[topic] += 1

    def wait_for(self, counts, timeout=30):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if all(self.count[t] >= n for t, n in counts.items()):
                return True
            time.sleep(0.05)
        return False

    def snapshot(self):
        return dict(self.count)
