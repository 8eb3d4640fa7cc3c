"""The node's parameters (doc/contract.md section 7) as ROS 2 parameters.

- config/map_builder_ros2.yaml holds the ROS 1 package's config/map_builder.yaml values, and both
  equal the node's defaults;
- a parameter file is read with ROS 1's types (an integer for a double, an integral double for a
  count, an empty list), map_models entries as strings, initial_grid as a nested mapping;
- each invalid value is refused with a message naming the parameter, and the node process then
  ends with exit code 1 and "map_builder not started: ..." in its log.
"""

import os
import subprocess
import sys

import pytest
import yaml

rclpy = pytest.importorskip("rclpy")
mb = pytest.importorskip("map_builder_py")

from map_builder_ros2_node import params  # noqa: E402
from map_builder_ros2_node.node import MapBuilderNode  # noqa: E402

from node_support import PACKAGE, REPO, SAMPLE, SAMPLE_GRID, module_path, write_params  # noqa: E402

ROS2_CONFIG = PACKAGE / "config" / "map_builder_ros2.yaml"
ROS1_CONFIG = REPO / "config" / "map_builder.yaml"


def ros2_config():
    return yaml.safe_load(ROS2_CONFIG.read_text())["map_builder_ros2"]["ros__parameters"]


def test_the_ros2_file_holds_the_ros1_values():
    if not ROS1_CONFIG.is_file():
        pytest.skip("not in a map_builder checkout")
    assert ros2_config() == yaml.safe_load(ROS1_CONFIG.read_text())


def test_the_file_holds_the_defaults():
    defaults = params.Config()
    file_values = ros2_config()
    assert set(file_values) == set(params.NAMES) - {"initial_grid"}
    for name, value in file_values.items():
        default = getattr(defaults, name)
        assert (list(default) if isinstance(default, tuple) else default) == value, name
    assert defaults.max_cells == mb.DEFAULT_MAX_CELLS
    assert defaults.max_dense_cells == mb.DEFAULT_MAX_DENSE_CELLS


class Nodes:
    """In-process nodes, each in a context of its own, from a parameter file."""

    def __init__(self, tmp_path):
        self.tmp_path = tmp_path
        self.made = []

    def make(self, parameters):
        path = write_params(self.tmp_path / ("params_%d.yaml" % len(self.made)), parameters)
        context = rclpy.context.Context()
        rclpy.init(args=["--ros-args", "--params-file", path], context=context)
        self.made.append((context, None))
        node = MapBuilderNode(context=context)
        self.made[-1] = (context, node)
        return node

    def close(self):
        for context, node in self.made:
            if node is not None:
                node.wait_for_start_up(60)  # the load and initial_grid, before the node goes
                node.destroy_node()
            rclpy.shutdown(context=context)


@pytest.fixture
def nodes(tmp_path):
    n = Nodes(tmp_path)
    yield n
    n.close()


def test_the_shipped_file_starts_the_node_on_the_sample_world(nodes):
    node = nodes.make(ros2_config())
    assert node.config == params.Config()
    # The installed sample (share/map_builder_ros2/models), or the checkout's when run from source.
    assert len(node.scene) == 1 and node.scene[0][0].endswith("/models/EnvSampleWithBumpAndObstacle.wrl")
    assert node.scene[0][1:] == ((0.0,) * 6, 1.0)
    assert node.wait_for_model(60).name == "EnvSampleWithBumpAndObstacle"


def test_values_are_read_with_ros1_types(nodes):
    node = nodes.make({
        "map_model": str(SAMPLE), "model_pose": [1, 2, 3, 0, 0, 0], "model_scale": 2,
        "exclude_models": ["robot", "person_*"], "geometry_source": "visual", "strict_world": True,
        "scene_name": "shop", "probability_data_file": "archive/x.map", "frame_id": "world",
        "fill_interior": True, "ground_clearance": 0.01, "projection_max_height": 1,
        "max_cells": 3.0e9, "max_dense_cells": 1000000, "publish_markers": False, "max_marker_cubes": 10,
        "threads": 2, "initial_grid": dict(zip(params.GRID_DOUBLES + params.GRID_COUNTS, SAMPLE_GRID)),
    })
    c = node.config
    assert c.model_pose == (1.0, 2.0, 3.0, 0.0, 0.0, 0.0) and c.model_scale == 2.0
    assert c.exclude_models == ["robot", "person_*"]
    assert (c.geometry_source, c.strict_world, c.scene_name, c.frame_id) == ("visual", True, "shop", "world")
    assert (c.fill_interior, c.ground_clearance, c.projection_max_height) == (True, 0.01, 1.0)
    assert (c.max_cells, c.max_dense_cells, c.max_marker_cubes, c.threads) == (3000000000, 1000000, 10, 2)
    assert c.publish_markers is False
    assert tuple(c.initial_grid) == SAMPLE_GRID
    assert node.archive_is_file and node.archive_path.endswith("/archive/x.map")


def test_map_models_entries_are_strings(nodes):
    node = nodes.make({"map_models": [str(SAMPLE), "{file: %s, pose: [1.0, 0, 0, 0, 0, 1.5], scale: 0.5}" % SAMPLE]})
    assert node.config.map_models == [(str(SAMPLE), (0.0,) * 6, 1.0), (str(SAMPLE), (1.0, 0, 0, 0, 0, 1.5), 0.5)]
    assert node.wait_for_model(60).triangle_count > 0


def test_initial_grid_fit(nodes):
    node = nodes.make({"initial_grid": {"fit": True, "grid_size": 0.05, "margin": 0.5}})
    assert node.config.initial_grid == {"grid_size": 0.05, "margin": 0.5}


@pytest.mark.parametrize("parameters,message", [
    ({"model_scale": -1.0}, "invalid parameter model_scale = -1: must be a finite number greater than 0"),
    ({"model_scale": "big"}, 'invalid parameter model_scale = "big": expected a number'),
    ({"model_pose": [0.0, 0.0, 0.0]}, "invalid parameter model_pose = [0.0, 0.0, 0.0]: expected a list of 6 numbers"),
    ({"geometry_source": "mesh"}, 'invalid parameter geometry_source = mesh: expected "collision" or "visual"'),
    ({"strict_world": 1}, "invalid parameter strict_world = 1: expected true or false"),
    ({"frame_id": ""}, 'invalid parameter frame_id = "": must not be empty'),
    ({"probability_data_file": ""}, 'invalid parameter probability_data_file = "": must name a directory'),
    ({"ground_clearance": -0.5}, "invalid parameter ground_clearance = -0.5: must be a finite number >= 0"),
    ({"ground_clearance": 0.2, "projection_max_height": 0.1},
     "invalid parameter projection_max_height = 0.1: must be greater than ground_clearance = 0.2"),
    ({"max_cells": 0}, "invalid parameter max_cells = 0: expected an integer from 1 to 1099511627776"),
    ({"max_dense_cells": 1.5}, "invalid parameter max_dense_cells = 1.5: expected an integer from 1"),
    ({"threads": 2000}, "invalid parameter threads = 2000: expected an integer from 0 to 1024"),
    ({"exclude_models": ["robot", ""]}, 'invalid parameter exclude_models[1] = "": must be a model name'),
    ({"map_model": "a.wrl", "map_models": ["b.wrl"]}, 'invalid parameter map_model = "a.wrl": set either'),
    ({"map_models": ["{file: b.wrl, colour: red}"]}, "only the keys file, pose and scale (not 'colour')"),
    ({"map_models": [{"file": "b.wrl"}]}, "invalid parameter map_models: ROS 2 parameters hold no list of mappings"),
    ({"map_model": "package://no_such_package/x.wrl"}, "ROS package 'no_such_package' not found"),
    ({"initial_grid": {"origin_x": 0.0, "grid_size": 0.05}}, "expected a number in field origin_y"),
    ({"initial_grid": dict(zip(params.GRID_DOUBLES + params.GRID_COUNTS, (0.0, 0.0, 0.0, 0.0, 10, 10, 1, 0)))},
     "invalid parameter initial_grid: invalid grid: grid_size = 0"),
    ({"initial_grid": {"fit": True, "grid_size": 0.05, "colour": 1}}, "(not 'colour')"),
    ({"initial_grid": {"fit": True, "grid_size": -0.05}}, "invalid parameter initial_grid: cannot fit a grid: grid_size"),
])
def test_an_invalid_value_is_refused_naming_it(nodes, parameters, message):
    with pytest.raises(params.ParameterError) as raised:
        nodes.make(parameters)
    assert message in str(raised.value)


def test_an_invalid_parameter_stops_the_process(tmp_path):
    path = write_params(tmp_path / "params.yaml", {"model_scale": 0.0})
    python_path = [module_path("map_builder_ros2_node"), module_path("map_builder_py"), os.environ.get("PYTHONPATH", "")]
    result = subprocess.run([sys.executable, "-m", "map_builder_ros2_node.node", "--ros-args", "--params-file", path,
                             "-r", "__ns:=/invalid"], capture_output=True, text=True, timeout=60,
                            env=dict(os.environ, PYTHONPATH=os.pathsep.join(python_path)))
    assert result.returncode == 1, result.stdout + result.stderr
    assert ("map_builder not started: invalid parameter model_scale = 0: must be a finite number greater than 0"
            in result.stdout + result.stderr)


def test_the_installed_executable_runs_the_node(tmp_path):
    """lib/map_builder_ros2/map_builder_ros2, where `ros2 run map_builder_ros2 map_builder_ros2` looks."""
    packages = pytest.importorskip("ament_index_python.packages")
    try:
        prefix = packages.get_package_prefix("map_builder_ros2")
    except packages.PackageNotFoundError:
        pytest.skip("map_builder_ros2 is not installed")
    executable = os.path.join(prefix, "lib", "map_builder_ros2", "map_builder_ros2")
    assert os.access(executable, os.X_OK), executable
    path = write_params(tmp_path / "params.yaml", {"threads": -1})
    python_path = [module_path("map_builder_py"), os.environ.get("PYTHONPATH", "")]
    result = subprocess.run([executable, "--ros-args", "--params-file", path, "-r", "__ns:=/installed"],
                            capture_output=True, text=True, timeout=60,
                            env=dict(os.environ, PYTHONPATH=os.pathsep.join(python_path)))
    assert result.returncode == 1, result.stdout + result.stderr
    assert "map_builder not started: invalid parameter threads = -1" in result.stdout + result.stderr
