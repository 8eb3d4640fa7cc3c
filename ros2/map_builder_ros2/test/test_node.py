"""The ROS 2 node against real rclpy clients, in processes of its own, on the sample world.

- set_grid builds and publishes every map; a subscriber created afterwards still receives each one
  (reliable, transient local, depth 1); the map is byte for byte map_builder_py's and the ROS 1
  node's (map_builder_cli's files of the same build: the ROS 1 node's OccupancyGrid is 100 where
  the CLI's .pgm pixel is 0), and the value fixture below;
- bad requests (grid_size 0, too many cells, no model) are answered success: false with the core's
  message, and the node answers the next good set_grid;
- every service once: static_map, octomap_binary, fit_grid (with and without build), save_map,
  map_output; probability reuse from a .map file; initial_grid; use_sim_time.
"""

import hashlib
import math
import pathlib
import subprocess

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
mb = pytest.importorskip("map_builder_py")

from geometry_msgs.msg import PointStamped  # noqa: E402
from nav_msgs.msg import MapMetaData, OccupancyGrid  # noqa: E402
from nav_msgs.srv import GetMap  # noqa: E402
from octomap_msgs.msg import Octomap  # noqa: E402
from octomap_msgs.srv import GetOctomap  # noqa: E402

from map_builder_ros2.msg import Grid3D, ProbabilityGrid  # noqa: E402
from map_builder_ros2.srv import FitGrid, MapOutput, SaveMap, SetGrid  # noqa: E402

from node_support import (SAMPLE, SAMPLE_GRID, Client, NodeProcess, cli, occupancy_from_pgm,  # noqa: E402
                          set_grid_request)

# The sample grid's maps as the ROS 1 node publishes them, a fixture for runs without the CLI
# (map_builder_cli: "occupied 3D 76739 of 549072 cells, 2D 2857 of 20336 cells"): the counts of
# its set_grid answer and the SHA-256 of its OccupancyGrid data (occupancy_from_pgm of the .pgm).
SAMPLE_OCCUPIED_3D = 76739
SAMPLE_OCCUPIED_2D = 2857
SAMPLE_MAP_SHA256 = "0889f822768e776274439be79475b8197f3329114b8c4e0b79ab09f3b0ba40e6"


@pytest.fixture(scope="module")
def sample_maps():
    return mb.build(mb.load(str(SAMPLE)), mb.GridSpec(*SAMPLE_GRID))


@pytest.fixture(scope="module")
def client():
    c = Client(rclpy)
    yield c
    c.close()


@pytest.fixture(scope="module")
def node(tmp_path_factory):
    """The node on the sample world, archives in its folder's MapData/ (the default, relative)."""
    process = NodeProcess(tmp_path_factory.mktemp("node"), "main", {"map_model": str(SAMPLE), "threads": 2})
    yield process
    assert process.stop() == 0, process.log()


@pytest.fixture(scope="module")
def built(node, client):
    """The node's answer to set_grid of the sample grid."""
    response = client.call(SetGrid, node.name("set_grid"), set_grid_request())
    assert response.success, response.message
    return response


def data_bytes(field):
    return bytes(memoryview(field).cast("B"))


def test_set_grid_answers_the_counts(built, sample_maps):
    assert built.occupied_cells_3d == sample_maps.occupied_3d
    assert built.occupied_cells_2d == sample_maps.occupied_2d
    assert not built.probability_reused
    assert built.build_seconds > 0
    assert built.message.startswith("built origin (")
    assert "%d of %d cells occupied" % (sample_maps.occupied_3d, sample_maps.spec.cell_count) in built.message


def test_a_late_subscriber_receives_the_map(node, client, built, sample_maps):
    grid = client.latest(OccupancyGrid, node.name("map"))
    assert grid.header.frame_id == "map"
    assert grid.header.stamp.sec > 0
    assert grid.info.map_load_time == grid.header.stamp
    assert grid.info.resolution == pytest.approx(0.05, rel=1e-7)
    assert grid.info.resolution == float(np.float32(0.05))
    assert (grid.info.width, grid.info.height) == (164, 124)
    origin = grid.info.origin
    assert (origin.position.x, origin.position.y, origin.position.z) == (-0.1, -0.1, 0.02)
    assert (origin.orientation.x, origin.orientation.y, origin.orientation.z, origin.orientation.w) == (0, 0, 0, 1)
    assert data_bytes(grid.data) == sample_maps.map_2d.tobytes()
    assert set(data_bytes(grid.data)) == {0, 100}

    metadata = client.latest(MapMetaData, node.name("map_metadata"))
    assert metadata == grid.info


def test_the_map_equals_the_ros1_nodes(node, client, built, tmp_path):
    """map_builder_cli of the same build writes the map the ROS 1 node publishes (contract section 9)."""
    grid = client.latest(OccupancyGrid, node.name("map"))
    subprocess.run([cli(), "--model", str(SAMPLE), "--grid", *map(str, SAMPLE_GRID), "--out", str(tmp_path),
                    "--basename", "cli"], check=True, capture_output=True)
    assert data_bytes(grid.data) == occupancy_from_pgm(tmp_path / "cli.pgm")


def test_the_map_equals_the_value_fixture(node, client, built):
    grid = client.latest(OccupancyGrid, node.name("map"))
    assert hashlib.sha256(data_bytes(grid.data)).hexdigest() == SAMPLE_MAP_SHA256
    assert (built.occupied_cells_3d, built.occupied_cells_2d) == (SAMPLE_OCCUPIED_3D, SAMPLE_OCCUPIED_2D)


def test_every_3d_topic_holds_the_core_maps(node, client, built, sample_maps):
    binary = client.latest(Octomap, node.name("octomap_binary"))
    full = client.latest(Octomap, node.name("octomap_full"))
    for msg, payload, is_binary in ((binary, sample_maps.octomap_binary, True), (full, sample_maps.octomap_full, False)):
        assert msg.header.frame_id == "map"
        assert msg.binary is is_binary
        assert msg.id == "OcTree"
        assert msg.resolution == 0.05
        assert data_bytes(msg.data) == payload.tobytes()
    grid_3d = client.latest(Grid3D, node.name("grid_3d"))
    assert tuple(getattr(grid_3d.spec, f) for f in SetGrid.Request.get_fields_and_field_types()) == SAMPLE_GRID
    assert data_bytes(grid_3d.data) == sample_maps.grid_3d.tobytes()
    offset = client.latest(PointStamped, node.name("map_offset"))
    assert (offset.point.x, offset.point.y, offset.point.z) == (-0.1, -0.1, 0.02)
    assert offset.header == binary.header == grid_3d.header


def test_static_map_and_octomap_services(node, client, built):
    grid = client.latest(OccupancyGrid, node.name("map"))
    # Compared field by field: CDR's padding bytes are not defined, so serialised copies may differ.
    assert client.call(GetMap, node.name("static_map"), GetMap.Request()).map == grid
    octomap = client.call(GetOctomap, node.name("octomap_binary"), GetOctomap.Request()).map
    assert octomap == client.latest(Octomap, node.name("octomap_binary"))


@pytest.mark.parametrize("change,expected", [
    ({"grid_size": 0.0}, "invalid grid: grid_size = 0"),
    ({"grid_size": 1e300}, "invalid grid: grid_size = 1.0000000000000001e+300: must be from 1e-9 to 1e9 m"),
    ({"grid_number_x": 32767, "grid_number_y": 32767, "grid_number_z_hi": 32767}, "max_cells"),
    ({"grid_number_x": 0}, "invalid grid: grid_number_x = 0"),
    ({"origin_x": math.nan}, "invalid grid: origin_x = nan"),
])
def test_a_bad_request_is_refused_and_the_next_good_one_served(node, client, built, change, expected):
    request = set_grid_request()
    for name, value in change.items():
        setattr(request, name, value)
    response = client.call(SetGrid, node.name("set_grid"), request)
    assert not response.success
    assert expected in response.message
    assert node.alive()
    again = client.call(SetGrid, node.name("set_grid"), set_grid_request())
    assert again.success, again.message
    assert again.occupied_cells_3d == built.occupied_cells_3d


def test_fit_grid_answers_the_fitted_grid(node, client, built):
    model = mb.load(str(SAMPLE))
    expected = model.fit(0.05, margin=0.2)
    response = client.call(FitGrid, node.name("fit_grid"), FitGrid.Request(grid_size=0.05, margin=0.2))
    assert response.success, response.message
    assert tuple(getattr(response.grid, f) for f in SetGrid.Request.get_fields_and_field_types()) == tuple(expected)
    assert response.cells == expected.cell_count
    assert response.message.startswith("fitted ")
    assert response.occupied_cells_3d == 0  # not built

    refused = client.call(FitGrid, node.name("fit_grid"), FitGrid.Request(grid_size=-1.0))
    assert not refused.success
    assert "grid_size = -1" in refused.message

    built_fit = client.call(FitGrid, node.name("fit_grid"), FitGrid.Request(grid_size=0.05, margin=0.2, build=True))
    assert built_fit.success, built_fit.message
    maps = mb.build(model, expected)
    assert built_fit.occupied_cells_3d == maps.occupied_3d
    grid = client.latest(OccupancyGrid, node.name("map"), accept=lambda m: m.info.width == expected.grid_number_x)
    assert data_bytes(grid.data) == maps.map_2d.tobytes()
    # Back to the sample grid for the other tests.
    assert client.call(SetGrid, node.name("set_grid"), set_grid_request()).success


def test_save_map_writes_the_cli_files(node, client, built, tmp_path):
    response = client.call(SaveMap, node.name("save_map"), SaveMap.Request(directory=str(tmp_path / "maps"),
                                                                           basename="sample"))
    assert response.success, response.message
    names = sorted(pathlib.Path(f).name for f in response.files)
    assert names == sorted("sample." + e for e in ("pgm", "yaml", "bt", "ot", "binvox", "png"))
    subprocess.run([cli(), "--model", str(SAMPLE), "--grid", *map(str, SAMPLE_GRID), "--out", str(tmp_path / "cli"),
                    "--basename", "sample"], check=True, capture_output=True)
    for name in names:
        assert (tmp_path / "maps" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


def test_save_map_refuses_a_bad_basename(node, client, built, tmp_path):
    response = client.call(SaveMap, node.name("save_map"), SaveMap.Request(directory=str(tmp_path), basename="a/b"))
    assert not response.success
    assert "a/b" in response.message


def test_map_output_archives_and_refuses(node, client, built):
    cells = int(np.prod(mb.GridSpec(*SAMPLE_GRID).shape))
    wrong_num = client.call(MapOutput, node.name("map_output"), MapOutput.Request(value=[0.5] * 3, num=4))
    assert not wrong_num.success
    assert wrong_num.message == "map_output refused: num = 4 but value has 3 entries"
    wrong_size = client.call(MapOutput, node.name("map_output"), MapOutput.Request(value=[0.5] * 3, num=3))
    assert not wrong_size.success
    assert "value has 3 entries but the current grid" in wrong_size.message
    values = np.linspace(0.0, 1.0, cells, dtype=np.float32)
    values[7] = 1.5
    out_of_range = client.call(MapOutput, node.name("map_output"), MapOutput.Request(value=values, num=cells))
    assert out_of_range.message == "map_output refused: value[7] = 1.500000 is not a probability in [0, 1]"
    values[7] = 0.25
    response = client.call(MapOutput, node.name("map_output"), MapOutput.Request(value=values, num=cells))
    assert response.success, response.message
    path = pathlib.Path(response.archive_path)
    assert path.parent == node.directory / "MapData"
    assert path.name.startswith("EnvSampleWithBumpAndObstacle_") and path.suffix == ".map"
    archive = mb.read_archive(str(path))
    assert archive.model_name == "EnvSampleWithBumpAndObstacle"
    assert tuple(archive.spec) == SAMPLE_GRID
    assert np.array_equal(archive.probability.ravel(), values.astype(np.float64))


# --- nodes of their own ---------------------------------------------------------------------------


def test_no_model_answers_every_set_grid_with_the_load_error(client, tmp_path):
    process = NodeProcess(tmp_path, "no_model", {"map_model": str(tmp_path / "missing.wrl")})
    try:
        for _ in range(2):
            response = client.call(SetGrid, process.name("set_grid"), set_grid_request())
            assert not response.success
            assert response.message.startswith("model not loaded: "), response.message
            assert "missing.wrl" in response.message
            assert process.alive()
        # An invalid grid is refused for what it is, before the model is asked for.
        bad = set_grid_request()
        bad.grid_size = 0.0
        assert "grid_size = 0" in client.call(SetGrid, process.name("set_grid"), bad).message
        # Before any build, static_map answers an empty map.
        assert client.call(GetMap, process.name("static_map"), GetMap.Request()).map.info.width == 0
    finally:
        assert process.stop() == 0, process.log()
    assert "model not loaded" in process.log()


def test_archive_reuse_initial_grid_and_sim_time(client, tmp_path):
    """probability_data_file a .map of the sample grid: set_grid of that grid publishes it; a different
    grid does not; initial_grid builds at start-up; with use_sim_time the stamps are the /clock's."""
    from rosgraph_msgs.msg import Clock

    spec = mb.GridSpec(*SAMPLE_GRID)
    probability = np.random.default_rng(1).random(spec.shape)
    archive_path = mb.write_archive(str(tmp_path / "archives"), "EnvSampleWithBumpAndObstacle", spec, probability)
    initial = dict(zip(SetGrid.Request.get_fields_and_field_types(), SAMPLE_GRID))
    clock_pub = client.node.create_publisher(Clock, "/clock", 10)
    clock_time = Clock()
    clock_time.clock.sec = 1234
    clock_time.clock.nanosec = 500000000
    timer = client.node.create_timer(0.05, lambda: clock_pub.publish(clock_time))
    process = NodeProcess(tmp_path / "node", "reuse", {"map_model": str(SAMPLE), "probability_data_file": archive_path,
                                                       "use_sim_time": True, "initial_grid": initial})
    try:
        # initial_grid: the map is there without a set_grid.
        first = client.latest(OccupancyGrid, process.name("map"))
        assert (first.info.width, first.info.height) == (164, 124)
        initial_probability = client.latest(ProbabilityGrid, process.name("probability_map"))
        assert initial_probability.source_file == archive_path

        # The node's clock follows /clock once it has heard it.
        response = None
        for _ in range(50):
            response = client.call(SetGrid, process.name("set_grid"), set_grid_request())
            assert response.success, response.message
            stamp = client.latest(OccupancyGrid, process.name("map")).header.stamp
            if stamp.sec == 1234:
                break
            client.spin_for(0.1)
        assert (stamp.sec, stamp.nanosec) == (1234, 500000000)
        assert response.probability_reused
        assert "archived probabilities reused" in response.message
        reused = client.latest(ProbabilityGrid, process.name("probability_map"),
                               accept=lambda m: m.header.stamp.sec == 1234)
        assert reused.model_name == "EnvSampleWithBumpAndObstacle"
        assert reused.source_file == archive_path
        assert tuple(getattr(reused.spec, f) for f in initial) == SAMPLE_GRID
        assert np.array_equal(np.frombuffer(reused.probability, dtype=np.float32),
                              probability.ravel().astype(np.float32))

        other = set_grid_request()
        other.grid_number_x = 100
        response = client.call(SetGrid, process.name("set_grid"), other)
        assert response.success and not response.probability_reused
        process.wait_for_log("differs in grid_number_x")
    finally:
        client.node.destroy_timer(timer)
        client.node.destroy_publisher(clock_pub)
        assert process.stop() == 0, process.log()


def test_markers_reach_a_late_subscriber(node, client, built, sample_maps):
    from visualization_msgs.msg import Marker, MarkerArray

    markers = client.latest(MarkerArray, node.name("occupied_cells_vis_array"))
    cubes = sample_maps.occupied_cubes(500000)
    assert markers.markers[0].action == Marker.DELETEALL
    assert [m.id for m in markers.markers[1:]] == [65536 * level + z for level, z, _, _, _ in cubes.slabs]
    points = np.array([(p.x, p.y, p.z) for m in markers.markers[1:] for p in m.points])
    assert np.array_equal(points, cubes.centres)
    assert markers.markers[1].header == client.latest(OccupancyGrid, node.name("map")).header


def test_without_markers(client, tmp_path):
    """publish_markers: false: no occupied_cells_vis_array (and no markers thread); the rest as ever."""
    process = NodeProcess(tmp_path / "node", "no_markers", {"map_model": str(SAMPLE), "publish_markers": False})
    try:
        response = client.call(SetGrid, process.name("set_grid"), set_grid_request())
        assert response.success, response.message
        assert len(client.latest(OccupancyGrid, process.name("map")).data) == 164 * 124
        assert client.node.count_publishers(process.name("occupied_cells_vis_array")) == 0
        assert client.node.count_publishers(process.name("octomap_full")) == 1
    finally:
        assert process.stop() == 0, process.log()


def test_latest_archive_reuse_and_a_tiled_grid(client, tmp_path):
    """reuse_latest_archive in a directory: the newest matching archive (equal times: the later name)
    is reused; a grid over max_dense_cells is built tile by tile, without grid_3d, with the same map."""
    small = (-0.1, -0.1, 0.02, 0.05, 164, 124, 2, 1)
    spec = mb.GridSpec(*small)
    archives = tmp_path / "archives"
    mb.write_archive(str(archives), "OtherWorld", spec, np.full(spec.shape, 0.5))
    older = mb.write_archive(str(archives), "EnvSampleWithBumpAndObstacle", spec, np.full(spec.shape, 0.25))
    newer = mb.write_archive(str(archives), "EnvSampleWithBumpAndObstacle", spec, np.full(spec.shape, 0.75))
    if mb.read_archive(older).time != mb.read_archive(newer).time:
        newer = max(older, newer, key=lambda p: mb.read_archive(p).time)
    process = NodeProcess(tmp_path / "node", "latest", {
        "map_model": str(SAMPLE), "probability_data_file": str(archives), "reuse_latest_archive": True,
        "max_dense_cells": 549072 - 1})
    try:
        response = client.call(SetGrid, process.name("set_grid"), set_grid_request(small))
        assert response.success and response.probability_reused, response.message
        reused = client.latest(ProbabilityGrid, process.name("probability_map"))
        assert reused.source_file == newer
        assert np.all(np.frombuffer(reused.probability, dtype=np.float32) == np.float32(0.75))
        grid_3d = client.latest(Grid3D, process.name("grid_3d"))

        tiled = client.call(SetGrid, process.name("set_grid"), set_grid_request())
        assert tiled.success, tiled.message
        assert not tiled.probability_reused
        assert "built tile by tile (549072 cells, more than max_dense_cells = 549071)" in tiled.message
        dense = mb.build(mb.load(str(SAMPLE)), mb.GridSpec(*SAMPLE_GRID))
        grid = client.latest(OccupancyGrid, process.name("map"), accept=lambda m: len(m.data) == 164 * 124 and
                             m.header.stamp != grid_3d.header.stamp)
        assert data_bytes(grid.data) == dense.map_2d.tobytes()
        # grid_3d keeps the last dense grid's message; map_output refuses the tiled grid.
        assert client.latest(Grid3D, process.name("grid_3d")) == grid_3d
        refused = client.call(MapOutput, process.name("map_output"), MapOutput.Request(value=[0.5], num=1))
        assert not refused.success and "built tile by tile" in refused.message
    finally:
        assert process.stop() == 0, process.log()


def test_builds_run_on_one_thread_of_their_own():
    """BuildThread: every function on the same thread (not the caller's), results and exceptions
    handed back to the caller (the node's set_grid and fit_grid builds go through it)."""
    import threading

    from map_builder_ros2_node.node import BuildThread

    builds = BuildThread("test_build_thread")
    threads = {builds.run(threading.get_ident) for _ in range(5)}
    assert len(threads) == 1 and threading.get_ident() not in threads
    assert builds.run(sum, [1, 2, 3]) == 6
    with pytest.raises(ValueError):
        builds.run(int, "not a number")
    assert builds.run(threading.get_ident) in threads  # still serving after an exception


def test_freed_heap_is_kept_on_glibc():
    """keep_freed_heap() (main() calls it): mallopt accepts both thresholds where glibc is the C
    library, and nothing is tried elsewhere."""
    import platform
    import sys

    from map_builder_ros2_node.node import keep_freed_heap

    glibc = sys.platform == "linux" and platform.libc_ver()[0] == "glibc"
    assert keep_freed_heap() is glibc
