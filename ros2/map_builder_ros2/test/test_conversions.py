"""conversions.py without DDS: each message filled as src/ros/msg_conversions.cpp fills the ROS 1 one.

Messages are plain objects: built from map_builder_py's maps of the sample grid, serialised and read
back with rclpy's CDR, every field checked.
"""

import array

import numpy as np
import pytest

pytest.importorskip("rclpy")
mb = pytest.importorskip("map_builder_py")

from builtin_interfaces.msg import Time  # noqa: E402
from nav_msgs.msg import OccupancyGrid  # noqa: E402
from octomap_msgs.msg import Octomap  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from map_builder_ros2.msg import Grid3D, ProbabilityGrid  # noqa: E402
from map_builder_ros2_node import conversions  # noqa: E402

from node_support import SAMPLE, SAMPLE_GRID  # noqa: E402

HEADER = Header(frame_id="map", stamp=Time(sec=1700000000, nanosec=250))


@pytest.fixture(scope="module")
def maps():
    return mb.build(mb.load(str(SAMPLE)), mb.GridSpec(*SAMPLE_GRID))


def round_trip(msg):
    return deserialize_message(serialize_message(msg), type(msg))


def test_occupancy_grid(maps):
    grid = round_trip(conversions.to_occupancy_grid(maps, HEADER))
    assert grid.header == HEADER
    assert grid.info.map_load_time == HEADER.stamp
    assert grid.info.resolution == float(np.float32(0.05))
    assert (grid.info.width, grid.info.height) == (164, 124)
    pose = grid.info.origin
    assert (pose.position.x, pose.position.y, pose.position.z) == (-0.1, -0.1, 0.02)
    assert (pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w) == (0.0, 0.0, 0.0, 1.0)
    assert grid.data.tobytes() == maps.map_2d.tobytes()
    assert len(grid.data) == 164 * 124
    assert set(grid.data) == {0, 100}
    # OccupancyGrid order: row j (y) after row j-1, x fastest; map_2d is (NY, NX).
    assert grid.data[5 * 164 + 7] == maps.map_2d[5, 7]


def test_the_data_goes_in_as_an_array_of_the_fields_type(maps):
    grid = conversions.to_occupancy_grid(maps, HEADER)
    assert isinstance(grid.data, array.array) and grid.data.typecode == "b"
    assert conversions.to_grid_3d(maps, HEADER).data.typecode == "B"
    assert conversions.to_octomap(maps, True, HEADER).data.typecode == "b"
    empty = conversions.typed_array("b", np.zeros((0, 3), dtype=np.int8))
    assert len(empty) == 0


@pytest.mark.parametrize("binary", [True, False])
def test_octomap(maps, binary):
    msg = round_trip(conversions.to_octomap(maps, binary, HEADER))
    assert isinstance(msg, Octomap)
    assert msg.header == HEADER
    assert msg.binary is binary
    assert msg.id == "OcTree"
    assert msg.resolution == maps.octomap_resolution == 0.05
    payload = maps.octomap_binary if binary else maps.octomap_full
    assert msg.data.tobytes() == payload.tobytes()


def test_grid_3d_and_map_offset(maps):
    msg = round_trip(conversions.to_grid_3d(maps, HEADER))
    assert isinstance(msg, Grid3D)
    assert msg.header == HEADER
    assert tuple(conversions.grid_values(msg.spec)) == SAMPLE_GRID
    assert msg.data.tobytes() == maps.grid_3d.tobytes()
    assert len(msg.data) == 164 * 124 * 27
    offset = round_trip(conversions.to_map_offset(maps.spec, HEADER))
    assert offset.header == HEADER
    assert (offset.point.x, offset.point.y, offset.point.z) == (-0.1, -0.1, 0.02)


def test_probability_grid(tmp_path):
    spec = mb.GridSpec(*SAMPLE_GRID)
    values = np.random.default_rng(3).random(spec.shape)
    path = mb.write_archive(str(tmp_path), "EnvSample", spec, values)
    archive = mb.read_archive(path)
    msg = round_trip(conversions.to_probability_grid(archive, path, HEADER))
    assert isinstance(msg, ProbabilityGrid)
    assert msg.header == HEADER
    assert msg.model_name == "EnvSample"
    assert msg.source_file == path
    assert tuple(conversions.grid_values(msg.spec)) == SAMPLE_GRID
    assert np.array_equal(np.frombuffer(msg.probability, dtype=np.float32), values.ravel().astype(np.float32))
    import time

    assert msg.archived.sec == int(time.mktime(tuple(archive.time) + (0, 0, -1)))
    assert msg.archived.nanosec == 0


def test_first_difference():
    a = mb.GridSpec(*SAMPLE_GRID)
    assert conversions.first_difference(a, mb.GridSpec(*SAMPLE_GRID)) == ""
    assert conversions.first_difference(a, mb.GridSpec(-0.1, -0.1, 0.02, 0.05, 164, 124, 24, 4)) == "grid_number_z_lo"
    assert conversions.first_difference(a, mb.GridSpec(-0.1, -0.2, 0.02, 0.05, 1, 124, 24, 3)) == "origin_y"
    zero = mb.GridSpec(0.0, 0.0, 0.0, 1.0, 1, 1, 1, 0)
    assert conversions.first_difference(zero, mb.GridSpec(-0.0, 0.0, 0.0, 1.0, 1, 1, 1, 0)) == ""


def test_a_large_map_converts_quickly():
    """10M cells: the array.array path copies memory once (rclpy would check each element of a list)."""
    import time

    class Big:
        spec = mb.GridSpec(0.0, 0.0, 0.0, 0.01, 4000, 2500, 1, 0)
        map_2d = np.zeros((2500, 4000), dtype=np.int8)

    start = time.perf_counter()
    grid = conversions.to_occupancy_grid(Big, HEADER)
    data = serialize_message(grid)
    elapsed = time.perf_counter() - start
    assert len(data) > 10_000_000
    assert elapsed < 2.0, "%.2f s for 10M cells" % elapsed
    assert isinstance(grid, OccupancyGrid)


@pytest.mark.parametrize("max_cubes", [500000, 50])
def test_markers_fast_bytes_equal_the_message(maps, max_cubes):
    from visualization_msgs.msg import Marker, MarkerArray

    cubes = maps.occupied_cubes(max_cubes)
    slow = conversions.to_occupied_cells_markers(cubes, HEADER)
    fast = deserialize_message(conversions.serialize_occupied_cells_markers(cubes, HEADER), MarkerArray)
    assert fast == slow
    assert fast.markers[0].action == Marker.DELETEALL and fast.markers[0].header == HEADER
    lists = fast.markers[1:]
    assert len(lists) == len(cubes.slabs)
    assert sum(len(m.points) for m in lists) == cubes.count
    for marker, (level, z, count, size, _) in zip(lists, cubes.slabs):
        assert (marker.ns, marker.id, marker.type, marker.action) == ("occupied_cells", 65536 * level + z,
                                                                      Marker.CUBE_LIST, Marker.ADD)
        assert marker.scale.x == marker.scale.y == marker.scale.z == size == 0.05 * 2 ** level
        assert marker.color.a == 1.0 and marker.pose.orientation.w == 1.0 and marker.header == HEADER
    # Blue at the lowest layer, towards red at the highest (the sample's top is a layer below the grid's).
    assert (lists[0].color.r, lists[0].color.b) == (0.0, 1.0)
    assert lists[-1].color.r > 0.9 and lists[-1].color.b == 0.0
    if max_cubes == 50:
        assert cubes.min_level > 0 and cubes.count <= 50 < cubes.leaf_count


@pytest.mark.parametrize("binary", [True, False])
def test_serialised_octomaps_and_grid_3d_equal_the_messages(maps, binary):
    assert deserialize_message(conversions.serialize_octomap(maps, binary, HEADER), Octomap) == \
        conversions.to_octomap(maps, binary, HEADER)
    assert deserialize_message(conversions.serialize_grid_3d(maps, HEADER), Grid3D) == \
        conversions.to_grid_3d(maps, HEADER)


@pytest.mark.parametrize("size", range(0, 10))
def test_a_byte_array_appended_to_the_serialised_message(size):
    values = np.arange(size, dtype=np.int8)
    msg = Octomap(header=HEADER, id="OcTree", binary=True, resolution=0.05)
    spliced = deserialize_message(conversions.serialized_ending_with(msg, "data", values), Octomap)
    msg.data = conversions.typed_array("b", values)
    assert spliced == msg


@pytest.mark.parametrize("binary", [True, False])
def test_a_published_octomap_holds_the_core_payload(maps, binary):
    """octomap_to_publish(): no copy in Python (the message's field is the core's buffer), and what
    rclpy publishes is to_octomap()'s message (compared read back: rclpy leaves CDR's padding bytes
    as they happen to be)."""
    payload = maps.octomap_binary if binary else maps.octomap_full
    msg = conversions.octomap_to_publish(maps, binary, HEADER)
    assert isinstance(msg, Octomap)
    assert np.shares_memory(msg.data, payload)
    assert round_trip(msg) == conversions.to_octomap(maps, binary, HEADER)
    assert deserialize_message(serialize_message(msg), Octomap).data.tobytes() == payload.tobytes()


def test_a_published_grid_3d_holds_the_core_grid(maps):
    msg = conversions.grid_3d_to_publish(maps, HEADER)
    assert isinstance(msg, Grid3D)
    assert np.shares_memory(msg.data, maps.grid_3d)
    assert round_trip(msg) == conversions.to_grid_3d(maps, HEADER)
    assert round_trip(msg).data.tobytes() == maps.grid_3d.tobytes()

    class Tiled:
        grid_3d = None

    assert conversions.grid_3d_to_publish(Tiled, HEADER) is None


def test_a_message_class_without_the_slot_is_serialised_instead(maps, monkeypatch):
    """holding_array() only takes a field the generated class keeps in its slot `_<field>`; where it
    cannot, octomap_to_publish() and grid_3d_to_publish() give the serialised bytes."""

    class Plain:
        __slots__ = ("data",)

    assert conversions.holding_array(Plain(), "data", maps.octomap_binary) is None
    assert conversions.holding_array(Octomap(), "data", np.zeros((2, 3), np.int8)) is None
    assert conversions.holding_array(Octomap(), "data", np.zeros(3, np.float32)) is None
    monkeypatch.setattr(conversions, "holding_array", lambda msg, field, values: None)
    serialised = conversions.octomap_to_publish(maps, False, HEADER)
    assert isinstance(serialised, bytes)
    assert deserialize_message(serialised, Octomap) == conversions.to_octomap(maps, False, HEADER)
    serialised = conversions.grid_3d_to_publish(maps, HEADER)
    assert isinstance(serialised, bytes)
    assert deserialize_message(serialised, Grid3D) == conversions.to_grid_3d(maps, HEADER)
