"""What the node tests share: the sample world and grid, parameter files, node processes, a client node.

The node runs as `python -m map_builder_ros2_node.node` in a process of its own, in a namespace of
its own (so several nodes of one test run never answer each other's clients), with the
ROS_DOMAIN_ID and localhost-only discovery of conftest.py.
"""

import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest
import yaml

HERE = pathlib.Path(__file__).resolve().parent
PACKAGE = HERE.parent
REPO = PACKAGE.parents[1]
SAMPLE = REPO / "models" / "EnvSampleWithBumpAndObstacle.wrl"
SAMPLE_GRID = (-0.1, -0.1, 0.02, 0.05, 164, 124, 24, 3)  # scripts/demo's grid
GRID_FIELDS = ("origin_x", "origin_y", "origin_z", "grid_size",
               "grid_number_x", "grid_number_y", "grid_number_z_hi", "grid_number_z_lo")
TIMEOUT = 60.0


def write_params(path, parameters, node_name="/**"):
    path = pathlib.Path(path)
    path.write_text(yaml.safe_dump({node_name: {"ros__parameters": parameters}}, default_flow_style=None))
    return str(path)


def module_path(name):
    """The folder holding the importable package `name` (for a child's PYTHONPATH)."""
    module = __import__(name)
    return str(pathlib.Path(module.__file__).resolve().parents[1])


class NodeProcess:
    """The node in a child process, in namespace /NAMESPACE, with PARAMETERS; its log in DIR/node.log."""

    def __init__(self, directory, namespace, parameters, extra_args=()):
        self.directory = pathlib.Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.namespace = namespace
        self.params_file = write_params(self.directory / "params.yaml", parameters)
        self.log_path = self.directory / "node.log"
        env = dict(os.environ)
        paths = [module_path("map_builder_ros2_node"), module_path("map_builder_py")]
        env["PYTHONPATH"] = os.pathsep.join(paths + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
        env["PYTHONUNBUFFERED"] = "1"
        env["PYTHONFAULTHANDLER"] = "1"  # a crash prints every thread's stack into the log
        env["RCUTILS_LOGGING_BUFFERED_STREAM"] = "0"
        with open(self.log_path, "w") as log:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "map_builder_ros2_node.node", "--ros-args", "--params-file", self.params_file,
                 "-r", "__ns:=/" + namespace, *extra_args],
                cwd=str(self.directory), env=env, stdout=log, stderr=subprocess.STDOUT)

    def name(self, relative):
        return "/%s/%s" % (self.namespace, relative)

    def log(self):
        return self.log_path.read_text(errors="replace")

    def wait_for_log(self, text, timeout=TIMEOUT):
        deadline = time.monotonic() + timeout
        while text not in self.log():
            assert self.process.poll() is None, "the node ended (exit code %s):\n%s" % (self.process.returncode,
                                                                                         self.log())
            assert time.monotonic() < deadline, "no %r in the node's log:\n%s" % (text, self.log())
            time.sleep(0.1)

    def alive(self):
        return self.process.poll() is None

    def stop(self):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        return self.process.returncode


class Client:
    """A test node with one executor: service calls and subscriptions, spun until done."""

    def __init__(self, rclpy, name="map_builder_ros2_test_client"):
        from rclpy.executors import SingleThreadedExecutor

        self.rclpy = rclpy
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.clients = {}

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.context)

    def spin_until(self, done, what, timeout=TIMEOUT):
        deadline = time.monotonic() + timeout
        while not done():
            assert time.monotonic() < deadline, "timed out waiting for " + what
            self.executor.spin_once(timeout_sec=0.05)

    def spin_for(self, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)

    def call(self, srv_type, name, request, timeout=TIMEOUT, attempts=4):
        """The answer of service `name`. A request sent just after the client discovered the server
        can lose its answer (Fast DDS: the server's response writer has not matched the client's
        reader yet, and the answer is dropped), so an unanswered request is sent again; the
        requests of these tests may be repeated."""
        client = self.clients.get(name)
        if client is None:
            client = self.clients[name] = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=timeout), "no service " + name
        for attempt in range(attempts):
            future = client.call_async(request)
            try:
                self.spin_until(future.done, "the answer of " + name, timeout / attempts)
                return future.result()
            except AssertionError:
                client.remove_pending_request(future)
                if attempt == attempts - 1:
                    raise

    def latest(self, msg_type, topic, timeout=TIMEOUT, accept=lambda msg: True):
        """The latched message on `topic`, from a subscription created now (a late subscriber)."""
        from map_builder_ros2_node.qos import latched_qos

        received = []
        subscription = self.node.create_subscription(
            msg_type, topic, lambda msg: received.append(msg) if accept(msg) else None, latched_qos())
        try:
            self.spin_until(lambda: received, "a message on " + topic, timeout)
        finally:
            self.node.destroy_subscription(subscription)
        return received[-1]


def set_grid_request(values=SAMPLE_GRID):
    from map_builder_ros2.srv import SetGrid

    return SetGrid.Request(**dict(zip(GRID_FIELDS, values)))


def cli():
    path = os.environ.get("MAP_BUILDER_CLI")
    if not path or not os.access(path, os.X_OK):
        pytest.skip("MAP_BUILDER_CLI does not name map_builder_cli (scripts/test sets it to the build's)")
    return path


def read_pgm(path):
    """(width, height, pixels as bytes) of a binary PGM (P5) with maxval 255."""
    data = pathlib.Path(path).read_bytes()
    fields, position = [], 0
    while len(fields) < 4:
        while data[position:position + 1].isspace():
            position += 1
        if data[position:position + 1] == b"#":
            position = data.index(b"\n", position) + 1
            continue
        end = position
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[position:end])
        position = end
    position += 1  # the single whitespace after maxval
    assert fields[0] == b"P5" and fields[3] == b"255", fields
    width, height = int(fields[1]), int(fields[2])
    pixels = data[position:position + width * height]
    assert len(pixels) == width * height
    return width, height, pixels


def occupancy_from_pgm(path):
    """The OccupancyGrid data the ROS 1 node publishes for the map map_builder_cli wrote as `path`:
    100 where the pixel is 0 (occupied), else 0, rows from the lowest y up (the PGM's top row is the
    highest y, as map_saver writes it)."""
    width, height, pixels = read_pgm(path)
    rows = [pixels[r * width:(r + 1) * width] for r in range(height)]
    return bytes(100 if p == 0 else 0 for row in reversed(rows) for p in row)
