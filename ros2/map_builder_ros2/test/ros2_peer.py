"""The other process of test_communication.py: a SetGrid server, or a latched publisher.

  python ros2_peer.py serve      answers map_builder_ros2/srv/SetGrid on /set_grid
  python ros2_peer.py publish    publishes one OccupancyGrid on /map and one Octomap on
                                 /octomap_binary and on /octomap_full (the latter as serialised
                                 bytes), latched (reliable, transient local, depth 1)

Prints "ready" once serving or published, then runs until its standard input closes.
"""

import sys
import threading

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


def expected_set_grid_answer(request, response):
    """The answer the server gives, from every request field (so a lost field shows)."""
    cells_2d = request.grid_number_x * request.grid_number_y
    response.success = True
    response.message = "grid %.3f %.3f %.3f %.3f" % (request.origin_x, request.origin_y, request.origin_z,
                                                     request.grid_size)
    response.occupied_cells_2d = cells_2d
    response.occupied_cells_3d = cells_2d * (request.grid_number_z_hi + request.grid_number_z_lo)
    response.probability_reused = request.grid_number_z_lo == 4
    response.build_seconds = 0.25
    return response


def occupancy_grid():
    from nav_msgs.msg import OccupancyGrid

    grid = OccupancyGrid()
    grid.header.frame_id = "map"
    grid.info.resolution = 0.05
    grid.info.width = 7
    grid.info.height = 5
    grid.info.origin.position.x = -0.1
    grid.data = [(-1, 0, 100)[i % 3] for i in range(7 * 5)]
    return grid


def octomap(binary=True):
    from octomap_msgs.msg import Octomap

    tree = Octomap()
    tree.header.frame_id = "map"
    tree.binary = binary
    tree.id = "OcTree"
    tree.resolution = 0.05
    tree.data = list(range(-128, 128))
    return tree


def main(mode):
    rclpy.init()
    node = rclpy.create_node("map_builder_ros2_test_peer")
    if mode == "serve":
        from map_builder_ros2.srv import SetGrid

        node.create_service(SetGrid, "set_grid", expected_set_grid_answer)
    elif mode == "publish":
        from nav_msgs.msg import OccupancyGrid
        from octomap_msgs.msg import Octomap

        from map_builder_ros2_node.qos import latched_qos

        from rclpy.serialization import serialize_message

        node.create_publisher(OccupancyGrid, "map", latched_qos()).publish(occupancy_grid())
        node.create_publisher(Octomap, "octomap_binary", latched_qos()).publish(octomap())
        # Already serialised (CDR) bytes, as a C++ core can hand them over without a Python copy
        # of every cell: rclpy publishes them as they are.
        node.create_publisher(Octomap, "octomap_full", latched_qos()).publish(serialize_message(octomap(False)))
    else:
        raise SystemExit("usage: ros2_peer.py serve|publish")
    executor = SingleThreadedExecutor()
    executor.add_node(node)

    def shut_down_when_told():
        sys.stdin.read()
        rclpy.shutdown()  # wakes the executor, which then returns

    threading.Thread(target=shut_down_when_told, daemon=True).start()
    print("ready", flush=True)
    try:
        executor.spin()
    except ExternalShutdownException:
        pass


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "")
