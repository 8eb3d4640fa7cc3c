"""map_builder_ros2's interfaces over DDS, between two processes (ros2_peer.py is the other).

- an rclpy SetGrid server answers an rclpy client, every request and response field intact;
- a latched (reliable, transient local, depth 1) OccupancyGrid and Octomap reach a subscriber
  created after they were published, as Nav2's map_server's /map reaches a late rviz, also when
  published as serialised bytes.
"""

import os
import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip("rclpy")

from nav_msgs.msg import OccupancyGrid  # noqa: E402
from octomap_msgs.msg import Octomap  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from map_builder_ros2.srv import SetGrid  # noqa: E402
from map_builder_ros2_node.qos import latched_qos  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import ros2_peer  # noqa: E402

TIMEOUT = 20.0


@pytest.fixture
def node():
    context = rclpy.context.Context()
    rclpy.init(context=context)
    test_node = rclpy.create_node("map_builder_ros2_test", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(test_node)
    test_node.executor_for_test = executor
    yield test_node
    executor.shutdown()
    test_node.destroy_node()
    rclpy.shutdown(context=context)


@pytest.fixture
def peer():
    """Starts ros2_peer.py MODE; waits for its "ready"; ends it when the test ends."""
    processes = []

    def start(mode):
        process = subprocess.Popen([sys.executable, os.path.join(HERE, "ros2_peer.py"), mode],
                                   stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        processes.append(process)
        line = process.stdout.readline()
        assert line.strip() == "ready", "ros2_peer.py %s did not start (exit code %s)" % (mode, process.poll())
        return process

    yield start
    for process in processes:
        process.stdin.close()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def spin_until(node, done, what):
    deadline = time.monotonic() + TIMEOUT
    while not done():
        assert time.monotonic() < deadline, "timed out waiting for " + what
        node.executor_for_test.spin_once(timeout_sec=0.1)


def test_set_grid_service_answers_a_client(node, peer):
    peer("serve")
    client = node.create_client(SetGrid, "set_grid")
    assert client.wait_for_service(timeout_sec=TIMEOUT), "no set_grid service"
    request = SetGrid.Request(origin_x=-0.1, origin_y=0.2, origin_z=0.02, grid_size=0.05, grid_number_x=200,
                              grid_number_y=150, grid_number_z_hi=40, grid_number_z_lo=4)
    future = client.call_async(request)
    spin_until(node, future.done, "the set_grid answer")
    response = future.result()
    expected = ros2_peer.expected_set_grid_answer(request, SetGrid.Response())
    assert response == expected
    assert response.occupied_cells_3d == 200 * 150 * 44
    assert response.message == "grid -0.100 0.200 0.020 0.050"


def test_latched_maps_reach_a_late_subscriber(node, peer):
    peer("publish")  # returns after both messages were published
    received = {}
    node.create_subscription(OccupancyGrid, "map", lambda msg: received.setdefault("map", msg), latched_qos())
    node.create_subscription(Octomap, "octomap_binary", lambda msg: received.setdefault("octomap", msg),
                             latched_qos())
    node.create_subscription(Octomap, "octomap_full", lambda msg: received.setdefault("octomap_full", msg),
                             latched_qos())
    spin_until(node, lambda: len(received) == 3, "the latched map and octomaps")
    # Compared as sent: the float32 resolution of a received OccupancyGrid is rounded, that of the
    # Python message built here not yet.
    assert serialize_message(received["map"]) == serialize_message(ros2_peer.occupancy_grid())
    assert list(received["map"].data) == list(ros2_peer.occupancy_grid().data)
    assert received["octomap"] == ros2_peer.octomap()
    assert received["octomap_full"] == ros2_peer.octomap(binary=False)


def test_octomap_serialisation_round_trips():
    tree = ros2_peer.octomap()
    tree.header.stamp.sec = 1700000000
    tree.header.stamp.nanosec = 123456789
    data = serialize_message(tree)
    # CDR: 4 encapsulation bytes, stamp 8, frame_id 4+4 ("map\0"), binary 1 (+3 padding),
    # id 4+7 ("OcTree\0") (+1 padding), resolution 8, data 4+256.
    assert len(data) == 4 + 8 + 8 + 4 + 12 + 8 + 4 + 256
    assert deserialize_message(data, Octomap) == tree
