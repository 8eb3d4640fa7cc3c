"""Tests of the Python module map_builder_py against the core's contract and the CLI's files.

Run by scripts/test with the module's build folder on PYTHONPATH and MAP_BUILDER_CLI naming the
map_builder_cli of the same build (the files must be byte for byte the CLI's).
"""
import gc
import os
import pathlib
import subprocess
import threading
import time

import numpy as np
import pytest

import map_builder_py as mb

REPO = pathlib.Path(__file__).resolve().parents[2]
SAMPLE = REPO / "models" / "EnvSampleWithBumpAndObstacle.wrl"
SAMPLE_GRID = (-0.1, -0.1, 0.02, 0.05, 164, 124, 24, 3)  # scripts/demo's grid


def unit_cube(path):
    """An OBJ of the closed box [0, 1]^3 (12 triangles)."""
    v = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    faces = [(1, 3, 4), (1, 4, 2), (5, 6, 8), (5, 8, 7), (1, 2, 6), (1, 6, 5),
             (3, 7, 8), (3, 8, 4), (1, 5, 7), (1, 7, 3), (2, 4, 8), (2, 8, 6)]
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in v) + "".join(f"f {a} {b} {c}\n" for a, b, c in faces))
    return str(path)


# A grid of 0.25 m cells whose planes lie off the cube's faces: cells i = 0..4 reach [0, 1] on each
# axis (cell i spans [-0.125 + 0.25 i, 0.125 + 0.25 i]), 5^3 = 125 cells meet the solid and the
# 3^3 = 27 with i, j, k in 1..3 lie strictly inside it, so the surface occupies 125 - 27 = 98.
CUBE_GRID = mb.GridSpec(-0.125, -0.125, -0.125, 0.25, 5, 5, 5, 0)


@pytest.fixture(scope="module", autouse=True)
def private_cache_home(tmp_path_factory):
    """mb.load() goes through the load cache: into a folder of this test run, never the user's ~/.cache."""
    previous = os.environ.get("XDG_CACHE_HOME")
    os.environ["XDG_CACHE_HOME"] = str(tmp_path_factory.mktemp("cache_home"))
    yield
    if previous is None:
        del os.environ["XDG_CACHE_HOME"]
    else:
        os.environ["XDG_CACHE_HOME"] = previous


@pytest.fixture(scope="module")
def sample():
    return mb.load(str(SAMPLE))


@pytest.fixture(scope="module")
def sample_maps(sample):
    return mb.build(sample, mb.GridSpec(*SAMPLE_GRID))


def test_load_reports_the_model(sample):
    assert sample.name == "EnvSampleWithBumpAndObstacle"
    assert sample.format.startswith("VRML97")
    assert sample.triangle_count > 0
    assert sample.path == str(SAMPLE)
    (lo, hi) = sample.bounds
    assert all(a < b for a, b in zip(lo, hi))
    assert "triangles" in sample.summary()
    assert sample.timing_summary().startswith("loaded in ")


def test_cube_surface_and_interior(tmp_path):
    cube = mb.load(unit_cube(tmp_path / "cube.obj"))
    assert cube.triangle_count == 12
    surface = mb.build(cube, CUBE_GRID)
    assert surface.occupied_3d == 98
    grid = surface.grid_3d
    assert grid.shape == (5, 5, 5) and grid.dtype == np.uint8
    inside = np.zeros((5, 5, 5), dtype=bool)
    inside[1:4, 1:4, 1:4] = True
    assert (grid[inside] == 0).all() and (grid[~inside] == 1).all()
    assert mb.build(cube, CUBE_GRID, fill_interior=True).occupied_3d == 125


def test_pose_and_scale_place_the_model(tmp_path):
    path = unit_cube(tmp_path / "cube.obj")
    # Scaled by 0.5, then moved by (0.5, 0.5, 0.5): the box [0.5, 1]^3. Cells 2..4 of each axis meet
    # it (3^3 = 27); only cell (3, 3, 3), spanning [0.625, 0.875]^3, lies strictly inside: 26.
    moved = mb.load(path, pose=(0.5, 0.5, 0.5, 0, 0, 0), scale=0.5)
    assert mb.build(moved, CUBE_GRID).occupied_3d == 26
    scene = mb.load([path, (path, (0.5, 0.5, 0.5, 0, 0, 0), 0.5)], scene_name="two")
    assert scene.name == "two" and scene.triangle_count == 24


def test_grid_spec_values_and_validation():
    spec = mb.GridSpec(*SAMPLE_GRID)
    assert tuple(spec) == SAMPLE_GRID
    assert spec.shape == (27, 124, 164) and spec.cell_count == 27 * 124 * 164
    assert spec == mb.GridSpec(*SAMPLE_GRID) and not (spec == CUBE_GRID)
    with pytest.raises(mb.GridSpecError, match="grid_number_x = 40000"):
        mb.GridSpec(0, 0, 0, 0.1, 40000, 1, 1, 0)
    with pytest.raises(mb.GridSpecError, match="grid_size"):
        mb.GridSpec(0, 0, 0, 0.0, 4, 4, 4, 0).validate()
    # Finite, but inf as a float32 map resolution.
    with pytest.raises(mb.GridSpecError, match="grid_size = 1.0000000000000001e\\+300: must be from 1e-9 to 1e9 m"):
        mb.GridSpec(0, 0, 0, 1e300, 4, 4, 4, 0).validate()


def test_views_share_the_core_buffers(sample_maps):
    grid, again = sample_maps.grid_3d, sample_maps.grid_3d
    assert grid.ctypes.data == again.ctypes.data  # the same bytes, not a copy per access
    assert not grid.flags.writeable and not grid.flags.owndata
    assert grid.base is not None
    assert sample_maps.map_2d.ctypes.data == sample_maps.map_2d.ctypes.data
    assert sample_maps.octomap_binary.ctypes.data == sample_maps.octomap_binary.ctypes.data
    with pytest.raises(ValueError):
        grid[0, 0, 0] = 1


def test_views_keep_their_maps_alive(sample):
    maps = mb.build(sample, mb.GridSpec(*SAMPLE_GRID))
    expected = int(maps.occupied_3d)
    grid, map_2d = maps.grid_3d, maps.map_2d
    del maps
    gc.collect()
    _ = [np.ones(1 << 20) for _ in range(8)]  # reuse freed memory, were the buffers freed
    assert int(grid.sum()) == expected
    assert set(np.unique(map_2d)) <= {0, 100}


def test_map_2d_is_the_contract_projection(sample_maps):
    spec = sample_maps.spec
    lo = spec.grid_number_z_lo
    expected = (sample_maps.grid_3d[lo:].any(axis=0) * 100).astype(np.int8)
    assert sample_maps.map_2d.shape == (spec.grid_number_y, spec.grid_number_x)
    assert sample_maps.map_2d.dtype == np.int8
    assert np.array_equal(sample_maps.map_2d, expected)
    assert sample_maps.occupied_2d == int((expected == 100).sum())
    assert sample_maps.occupied_3d == int(sample_maps.grid_3d.sum())


def cli():
    path = os.environ.get("MAP_BUILDER_CLI")
    if not path:
        pytest.skip("MAP_BUILDER_CLI is not set (scripts/test sets it to the build's map_builder_cli)")
    return path


def test_files_equal_the_cli_files(sample_maps, tmp_path):
    written = sample_maps.write(str(tmp_path / "py"), "sample")
    subprocess.run([cli(), "--quiet", "--model", str(SAMPLE), "--grid", *map(str, SAMPLE_GRID),
                    "--out", str(tmp_path / "cli"), "--basename", "sample"], check=True)
    names = sorted(pathlib.Path(p).name for p in written)
    assert names == sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert {pathlib.Path(n).suffix for n in names} == {".pgm", ".yaml", ".bt", ".ot", ".binvox", ".png"}
    for name in names:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


def test_octomap_payload_is_the_bt_body(sample_maps, tmp_path):
    sample_maps.write(str(tmp_path), "s")
    bt = (tmp_path / "s.bt").read_bytes()
    payload = sample_maps.octomap_binary.tobytes()
    assert len(payload) > 0 and bt.endswith(payload)
    assert len(sample_maps.octomap_full) > len(payload)
    assert sample_maps.octomap_resolution == 0.05


def test_fit_matches_the_cli(sample, tmp_path):
    spec = sample.fit(0.05, margin=0.2)
    for value in (spec.origin_x, spec.origin_y, spec.origin_z):
        assert abs(value / 0.05 - round(value / 0.05)) < 1e-9  # on the cell lattice
    (lo, hi) = sample.bounds
    assert spec.origin_x <= lo[0] - 0.2 and spec.origin_x + spec.grid_number_x * 0.05 >= hi[0] + 0.2
    out = subprocess.run([cli(), "--model", str(SAMPLE), "--fit", "0.05", "--margin", "0.2", "--out",
                          str(tmp_path), "--basename", "fit"], check=True, capture_output=True, text=True)
    fitted = mb.build(sample, spec)
    assert f"{fitted.occupied_3d}" in out.stdout
    fitted.write(str(tmp_path / "py"), "fit")
    assert (tmp_path / "py" / "fit.pgm").read_bytes() == (tmp_path / "fit.pgm").read_bytes()
    with pytest.raises(mb.GridSpecError, match="grid_size"):
        sample.fit(0.0)


def test_fit_with_summary_and_its_checks(sample):
    spec, summary = sample.fit_with_summary(0.05, margin=0.2)
    assert spec == sample.fit(0.05, margin=0.2)
    assert summary.startswith("fitted " + str(spec) + " (%d cells) to x [" % spec.cell_count)
    assert spec.lattice_aligned and not mb.GridSpec(*SAMPLE_GRID).lattice_aligned
    mb.check_fit_request(0.05, margin=0.2, z_min=0.0, z_max=1.0)
    with pytest.raises(mb.GridSpecError, match="cannot fit a grid: z_max = 0: must not be below z_min = 1"):
        mb.check_fit_request(0.05, z_min=1.0, z_max=0.0)
    with pytest.raises(mb.GridSpecError, match="cannot fit a grid: margin = 1.0000000000000001e\\+300"):
        mb.check_fit_request(0.05, margin=1e300)
    assert mb.sanitize_model_name("my world/ü.1") == "my_world___.1"


def test_occupied_cubes_cover_the_occupied_cells(sample):
    maps = mb.build(sample, mb.GridSpec(0.0, 0.0, 0.0, 0.25, 8, 8, 8, 0))  # on the OctoMap lattice
    cubes = maps.occupied_cubes()
    assert cubes.min_level == 0 and cubes.count == cubes.leaf_count > 0
    assert sum(count for _, _, count, _, _ in cubes.slabs) == cubes.count == cubes.centres.shape[0]
    assert cubes.centres.shape[1] == 3 and not cubes.centres.flags.writeable
    sizes = {level: size for level, _, _, size, _ in cubes.slabs}
    assert all(size == 0.25 * 2 ** level for level, size in sizes.items())
    merged = maps.occupied_cubes(3)
    assert merged.count <= 3 and merged.min_level > 0
    with pytest.raises(mb.Error):
        maps.occupied_cubes(0)


def test_errors_carry_the_core_messages(sample, tmp_path):
    missing = tmp_path / "nowhere.wrl"
    with pytest.raises(mb.ModelLoadError, match="nowhere.wrl") as error:
        mb.load(str(missing))
    assert isinstance(error.value, mb.Error) and isinstance(error.value, RuntimeError)
    with pytest.raises(mb.GridSpecError, match="grid_size"):
        mb.build(sample, mb.GridSpec(0, 0, 0, -1.0, 4, 4, 4, 0))
    with pytest.raises(mb.GridSpecError):
        mb.build(sample, mb.GridSpec(0, 0, 0, 0.01, 30000, 30000, 100, 0))  # over max_cells
    with pytest.raises(mb.ParameterError, match="geometry_source"):
        mb.load(str(SAMPLE), geometry_source="both")
    with pytest.raises(mb.Error, match="basename"):
        mb.build(sample, CUBE_GRID).write(str(tmp_path), "a/b")


def test_load_cache_keywords(tmp_path):
    cube = unit_cube(tmp_path / "cube.obj")
    folder = tmp_path / "cache"
    first = mb.load(cube, load_cache_dir=str(folder))
    assert "cache" in first.timing_summary() and "miss: no entry; stored" in first.timing_summary()
    again = mb.load(cube, load_cache_dir=str(folder))
    assert "hit: 1 file unchanged" in again.timing_summary()
    assert (again.triangle_count, again.bounds, again.warnings, again.format) == \
        (first.triangle_count, first.bounds, first.warnings, first.format)
    assert "cache" not in mb.load(cube, load_cache=False).timing_summary()
    # Without a folder of its own the cache lives below XDG_CACHE_HOME (this test run's).
    assert mb.default_load_cache_dir() == os.environ["XDG_CACHE_HOME"] + "/map_builder/load_cache"
    pathlib.Path(cube).write_text(pathlib.Path(cube).read_text().replace("v 1 1 1", "v 1 1 2"))
    edited = mb.load(cube, load_cache_dir=str(folder))
    assert "changed" in edited.timing_summary() and edited.bounds[1][2] == 2.0
    with pytest.raises(mb.ParameterError, match="load_cache_max_mb"):
        mb.load(cube, load_cache_max_mb=0)


def test_a_parser_that_crashes_is_an_error_and_the_interpreter_goes_on(tmp_path):
    # Coin3D recurses once per nested Transform: 100 000 of them overflow its stack. In a load
    # worker (reuse_model_files=False) that is a ModelLoadError naming the file and the signal.
    deep = tmp_path / "deep.wrl"
    deep.write_text("#VRML V2.0 utf8\n" + "Transform { children [ " * 100000 + "Shape { geometry Box { } }" +
                    " ] }" * 100000)
    with pytest.raises(mb.ModelLoadError, match=r"deep\.wrl.*the parser crashed \(signal 11 \(SIGSEGV\)\)"):
        mb.load(str(deep), reuse_model_files=False, load_cache=False)
    cube = unit_cube(tmp_path / "cube.obj")
    worked = mb.load(cube, reuse_model_files=False, load_cache=False)
    assert worked.triangle_count == 12 and "worker" in worked.timing_summary()
    # Kept parses need this process: reuse_model_files (the default) loads here, as does load_in_worker=False.
    assert "worker" not in mb.load(cube, load_cache=False).timing_summary()
    assert "worker" not in mb.load(cube, reuse_model_files=False, load_in_worker=False,
                                   load_cache=False).timing_summary()
    with pytest.raises(mb.ParameterError, match="load_memory_limit_mb = 100"):
        mb.load(cube, reuse_model_files=False, load_memory_limit_mb=100)
    with pytest.raises(mb.ModelLoadError, match="load_time_limit = 1 s"):
        # Three heightmap-sized loads cannot finish in a second: a 2049 x 2049 OBJ grid would be large to
        # write, so the VRML ElevationGrid of 2000 x 2000 heights (8 million triangles) stands in.
        grid = tmp_path / "grid.wrl"
        grid.write_text("#VRML V2.0 utf8\nShape { geometry ElevationGrid { xDimension 2000 zDimension 2000 "
                        "xSpacing 0.01 zSpacing 0.01 height [ " + "0 " * 4000000 + "] } }\n")
        mb.load([str(grid)] * 3, reuse_model_files=False, load_cache=False, load_time_limit=1)


def test_archive_round_trip_and_refusals(tmp_path):
    spec = mb.GridSpec(0.5, -1.0, 0.0, 0.1, 4, 3, 2, 1)
    values = np.linspace(0.0, 1.0, spec.cell_count).reshape(spec.shape)
    path = mb.write_archive(str(tmp_path), "room 1", spec, values)
    assert pathlib.Path(path).name.startswith("room_1_") and path.endswith(".map")
    data = pathlib.Path(path).read_bytes()
    # doc/contract.md section 5: name + NUL, 6 uint16, 4 float64, 4 uint16, float64 per cell.
    assert len(data) == len("room 1") + 1 + 12 + 32 + 8 + 8 * spec.cell_count
    archive = mb.read_archive(path)
    assert archive.model_name == "room 1" and archive.spec == spec
    assert archive.probability.shape == spec.shape and np.array_equal(archive.probability, values)
    assert not archive.probability.flags.writeable
    assert len(archive.time) == 6 and archive.time[0] >= 2024
    second = mb.write_archive(str(tmp_path), "room 1", spec, values)
    assert second != path  # never overwritten
    with pytest.raises(mb.ArchiveError):
        mb.write_archive(str(tmp_path), "room", spec, np.full(spec.cell_count, 1.5))
    bad = tmp_path / "bad.map"
    bad.write_bytes(data[:-3])
    with pytest.raises(mb.ArchiveError, match="bad.map"):
        mb.read_archive(str(bad))


def test_build_releases_the_gil(tmp_path):
    cube = mb.load(unit_cube(tmp_path / "cube.obj"))
    # 125M cells on one thread: a tenth of a second or more on any machine, so a main thread that
    # sleeps 1 ms a tick ticks dozens of times while the GIL is free, and not at all if it were held.
    spec = mb.GridSpec(-0.0011, -0.0011, -0.0011, 0.0021, 500, 500, 500, 0)
    done = threading.Event()
    result = {}

    def work():
        result["maps"] = mb.build(cube, spec, threads=1)
        done.set()

    ticks = 0
    worker = threading.Thread(target=work)
    start = time.monotonic()
    worker.start()
    while not done.is_set():
        ticks += 1  # runs only while the worker holds no GIL
        time.sleep(0.001)
    worker.join()
    elapsed = time.monotonic() - start
    assert result["maps"].occupied_3d > 0
    assert ticks > 10, (elapsed, ticks)


def _variant_world(models, seed):
    """A world of wrapped includes (as the AWS RoboMaker worlds write them), each model moved by `seed`."""
    rng = np.random.default_rng(seed)
    body = ""
    for i, name in enumerate(models * 2):
        x, y, yaw = rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3.1, 3.1)
        body += (f"<model name='{name}_{i}'><include><uri>model://{name}</uri></include>"
                 f"<pose frame=''>{x!r} {y!r} 0 0 0 {yaw!r}</pose></model>\n")
    return f"<?xml version='1.0'?>\n<sdf version='1.6'><world name='w'>{body}</world></sdf>\n"


def test_a_batch_of_worlds_reuses_their_model_files(tmp_path, monkeypatch):
    models = tmp_path / "models"
    for name, size in (("crate", "1 1 1"), ("shelf", "0.4 2 1.8"), ("post", "0.1 0.1 2")):
        (models / name).mkdir(parents=True)
        (models / name / "model.config").write_text(
            f"<?xml version='1.0'?><model><name>{name}</name><sdf version='1.6'>model.sdf</sdf></model>")
        (models / name / "model.sdf").write_text(
            f"<?xml version='1.0'?><sdf version='1.6'><model name='{name}'><pose>0 0 0.5 0 0 0</pose>"
            f"<link name='l'><collision name='c'><geometry><box><size>{size}</size></box></geometry></collision>"
            "</link></model></sdf>")
    monkeypatch.setenv("GAZEBO_MODEL_PATH", str(models))
    names = ["crate", "shelf", "post"]
    worlds = []
    for seed in range(4):
        worlds.append(tmp_path / f"v{seed}.world")
        worlds[-1].write_text(_variant_world(names, seed))
    spec = mb.GridSpec(-5, -5, 0, 0.1, 100, 100, 25, 0)
    try:
        for world in worlds:
            reused = mb.load(str(world))
            fresh = mb.load(str(world), reuse_model_files=False)
            assert "6 of 6 includes placed by map_builder" in reused.timing_summary()
            assert reused.triangle_count == fresh.triangle_count == 6 * 12
            assert reused.bounds == fresh.bounds
            assert np.array_equal(mb.build(reused, spec).map_2d, mb.build(fresh, spec).map_2d)
        # An edited model file is read again: the crates grow to 3 m.
        (models / "crate" / "model.sdf").write_text(
            (models / "crate" / "model.sdf").read_text().replace("<size>1 1 1</size>", "<size>1 1 3</size>"))
        grown = mb.load(str(worlds[0]))
        assert grown.bounds[1][2] == pytest.approx(2.0)
        assert grown.bounds == mb.load(str(worlds[0]), reuse_model_files=False).bounds
    finally:
        mb.release_model_files()
