"""The ROS 1 node and the ROS 2 node side by side on one world and one grid (see scripts/ros_nodes_compare).

The driver (this file run by /usr/bin/python3, with neither ROS imported) starts, each in a process
with an environment of its own:

  - a roscore on a free port, map_builder_node of the catkin workspace and a rospy client (this
    file, --role ros1-client): the ROS 1 side;
  - the ROS 2 node (python -m map_builder_ros2_node.node of the Jazzy venv, map_builder_py on its
    PYTHONPATH) and an rclpy client (this file, --role ros2-client) in a DDS domain of their own,
    localhost only: the ROS 2 side.

Both nodes get the same parameters (the ROS 1 node's from the master, set by its client before it
starts; the ROS 2 node's from a params YAML). Each client answers one JSON line on its standard
output per JSON command line on its standard input: fit_grid, set_grid (timed round trip),
maps (a subscription created now, after the publication, receives the latched message of each
topic; its fields and the bytes of its array go to a file).

The driver builds the grid on both (after fit_grid on both when asked, the two fitted grids
compared), has both clients receive every map as late subscribers and compares them: the
OccupancyGrid's frame, info (all but map_load_time) and data, and each OctoMap's frame, binary
flag, id, resolution and data; grid_3d's frame, spec and data too. Then it times set_grid on both,
interleaved over several rounds (alternating which goes first), prints each round, the medians and
the ratio ROS 2 / ROS 1, and compares the maps once more. Exit code 1 when a comparison differs or
a step fails; 3 with --fail-on-ratio when the median ratio is above --max-ratio.
"""

import argparse
import hashlib
import json
import os
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time

THIS_FILE = os.path.abspath(__file__)
GRID_FIELDS = ("origin_x", "origin_y", "origin_z", "grid_size",
               "grid_number_x", "grid_number_y", "grid_number_z_hi", "grid_number_z_lo")
# The topics compared and their message types (nav_msgs, octomap_msgs; Grid3D is map_builder's on
# ROS 1, map_builder_ros2's on ROS 2).
TOPICS = (("map", "OccupancyGrid"), ("octomap_binary", "Octomap"), ("octomap_full", "Octomap"),
          ("grid_3d", "Grid3D"))
# Variables of a ROS or Python environment: none of the caller's reach a child (nor does any
# ROS* variable), each side sets its own.
ENVIRONMENT_VARIABLES = ("PYTHONPATH", "PYTHONHOME", "LD_LIBRARY_PATH", "CMAKE_PREFIX_PATH", "AMENT_PREFIX_PATH",
                         "PKG_CONFIG_PATH", "VIRTUAL_ENV", "RMW_IMPLEMENTATION", "COLCON_PREFIX_PATH")


def say(text):
    print(text, flush=True)


# ------------------------------------------------------------------------------------ the clients

class Protocol:
    """JSON lines: commands from standard input, answers on the original standard output (every
    other output of the client, ROS's included, goes to standard error)."""

    def __init__(self):
        self.out = os.fdopen(os.dup(1), "w")
        os.dup2(2, 1)
        sys.stdout = sys.stderr

    def commands(self):
        for line in sys.stdin:
            if line.strip():
                yield json.loads(line)

    def answer(self, **fields):
        self.out.write(json.dumps(fields) + "\n")
        self.out.flush()

    def serve(self, handlers):
        """Answers every command with handlers[cmd](command), the answer's fields; "quit" ends."""
        for command in self.commands():
            try:
                what = command["cmd"]
                if what == "quit":
                    self.answer(ok=True)
                    return
                if what not in handlers:
                    raise ValueError("unknown command %r" % what)
                self.answer(ok=True, **handlers[what](command))
            except Exception as error:  # noqa: BLE001 (the driver reports it)
                self.answer(ok=False, error="%s: %s" % (type(error).__name__, error))


def fit_grid_request(request, command):
    """`request` (a FitGrid request of either ROS) with the command's optional bounds set."""
    for name in ("z_min", "z_max", "origin_z"):
        if command.get(name) is not None:
            setattr(request, "has_" + name, True)
            setattr(request, name, float(command[name]))
    return request


def fit_grid_answer(response):
    return dict(success=response.success, message=response.message,
                grid=[getattr(response.grid, name) for name in GRID_FIELDS])


def set_grid_answer(response, seconds):
    return dict(success=response.success, message=response.message, seconds=seconds,
                build_seconds=response.build_seconds, occupied_3d=response.occupied_cells_3d,
                occupied_2d=response.occupied_cells_2d)


def write_array(directory, side, topic, data: bytes):
    path = os.path.join(directory, "%s_%s.bin" % (side, topic))
    with open(path, "wb") as f:
        f.write(data)
    return path


def map_answer(directory, side, topic, fields, data: bytes):
    return dict(topic=topic, fields=fields, size=len(data),
                sha256=hashlib.sha256(data).hexdigest(), file=write_array(directory, side, topic, data))


def occupancy_fields(msg):
    info, p, o = msg.info, msg.info.origin.position, msg.info.origin.orientation
    return dict(frame_id=msg.header.frame_id, resolution=float(info.resolution), width=int(info.width),
                height=int(info.height), origin=[float(v) for v in (p.x, p.y, p.z, o.x, o.y, o.z, o.w)])


def octomap_fields(msg):
    return dict(frame_id=msg.header.frame_id, binary=bool(msg.binary), id=msg.id, resolution=float(msg.resolution))


def grid_3d_fields(msg):
    return dict(frame_id=msg.header.frame_id, spec=[getattr(msg.spec, name) for name in GRID_FIELDS])


FIELDS = {"OccupancyGrid": occupancy_fields, "Octomap": octomap_fields, "Grid3D": grid_3d_fields}


def ros1_client(options):
    import threading

    import rosgraph
    import rospy
    from rospy.numpy_msg import numpy_msg

    from map_builder.srv import FitGrid, FitGridRequest, SetGrid, SetGridRequest
    from map_builder.msg import Grid3D
    from nav_msgs.msg import OccupancyGrid
    from octomap_msgs.msg import Octomap

    protocol = Protocol()
    # init_node needs the master: wait for the roscore started just before.
    master = rosgraph.Master("/ros_nodes_compare_client")
    deadline = time.monotonic() + options.timeout
    while not master.is_online():
        if time.monotonic() > deadline:
            raise SystemExit("no ROS master at %s" % rosgraph.get_master_uri())
        time.sleep(0.1)
    rospy.init_node("ros_nodes_compare_client", disable_signals=True)
    types = {"OccupancyGrid": OccupancyGrid, "Octomap": Octomap, "Grid3D": Grid3D}
    ns = options.namespace.rstrip("/")
    proxies = {}

    def proxy(name, srv_type, timeout):
        if name not in proxies:
            rospy.wait_for_service(ns + "/" + name, timeout)
            # A persistent connection: the round trip is the node's work and one message each way.
            proxies[name] = rospy.ServiceProxy(ns + "/" + name, srv_type, persistent=True)
        return proxies[name]

    def set_params(command):
        for name, value in command["params"].items():
            rospy.set_param(command["node"] + "/" + name, value)
        return {}

    def fit_grid(command):
        request = fit_grid_request(FitGridRequest(grid_size=command["grid_size"], margin=command["margin"]), command)
        return fit_grid_answer(proxy("fit_grid", FitGrid, command["timeout"])(request))

    def set_grid(command):
        request = SetGridRequest(**dict(zip(GRID_FIELDS, command["grid"])))
        call = proxy("set_grid", SetGrid, command["timeout"])
        start = time.monotonic()
        response = call(request)
        return set_grid_answer(response, time.monotonic() - start)

    def maps(command):
        answers = []
        for topic, type_name in TOPICS:
            received = []
            arrived = threading.Event()

            def on_message(msg, received=received, arrived=arrived):
                received.append(msg)
                arrived.set()

            # Subscribed now, after the publication: only a latched message can arrive.
            subscriber = rospy.Subscriber(ns + "/" + topic, numpy_msg(types[type_name]), on_message)
            got = arrived.wait(command["timeout"])
            subscriber.unregister()
            if not got:
                raise RuntimeError("no message on %s within %s s" % (topic, command["timeout"]))
            msg = received[0]
            data = msg.data  # a NumPy array (numpy_msg), or bytes for a uint8[]
            data = bytes(data) if isinstance(data, (bytes, bytearray)) else data.tobytes()
            answers.append(map_answer(command["dir"], "ros1", topic, FIELDS[type_name](msg), data))
        return dict(maps=answers)

    protocol.serve(dict(set_params=set_params, fit_grid=fit_grid, set_grid=set_grid, maps=maps))
    rospy.signal_shutdown("done")


def ros2_client(options):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    from map_builder_ros2.msg import Grid3D
    from map_builder_ros2.srv import FitGrid, SetGrid
    from nav_msgs.msg import OccupancyGrid
    from octomap_msgs.msg import Octomap

    protocol = Protocol()
    rclpy.init()
    node = rclpy.create_node("ros_nodes_compare_client")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    types = {"OccupancyGrid": OccupancyGrid, "Octomap": Octomap, "Grid3D": Grid3D}
    # What a late subscriber asks for (Nav2's map profile): reliable, transient local, the last one.
    latched = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    ns = options.namespace.rstrip("/")
    clients = {}

    def spin_until(done, timeout):
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                return False
            executor.spin_once(timeout_sec=0.01)
        return True

    def call(name, srv_type, request, timeout):
        """The answer and the round trip's seconds. The first call of a client waits for the service
        and then a little (a request sent at once after discovery can lose its answer in Fast DDS),
        and an unanswered request is sent again (every request here may be repeated)."""
        client = clients.get(name)
        if client is None:
            client = node.create_client(srv_type, ns + "/" + name)
            if not client.wait_for_service(timeout_sec=timeout):
                raise RuntimeError("no service %s/%s within %s s" % (ns, name, timeout))
            spin_until(lambda: False, 0.5)
            clients[name] = client
        for attempt in range(3):
            start = time.monotonic()
            future = client.call_async(request)
            if spin_until(future.done, timeout):
                return future.result(), time.monotonic() - start
            client.remove_pending_request(future)
        raise RuntimeError("no answer from %s/%s (3 requests of %s s each)" % (ns, name, timeout))

    def fit_grid(command):
        request = fit_grid_request(
            FitGrid.Request(grid_size=float(command["grid_size"]), margin=float(command["margin"])), command)
        return fit_grid_answer(call("fit_grid", FitGrid, request, command["timeout"])[0])

    def set_grid(command):
        values = command["grid"]
        request = SetGrid.Request(**dict(zip(GRID_FIELDS, [float(v) for v in values[:4]] + values[4:])))
        return set_grid_answer(*call("set_grid", SetGrid, request, command["timeout"]))

    def maps(command):
        answers = []
        for topic, type_name in TOPICS:
            received = []
            # Created now, after the publication: only the transient-local history can deliver.
            subscription = node.create_subscription(types[type_name], ns + "/" + topic, received.append, latched)
            got = spin_until(lambda: received, command["timeout"])
            node.destroy_subscription(subscription)
            if not got:
                raise RuntimeError("no message on %s within %s s" % (topic, command["timeout"]))
            msg = received[0]
            answers.append(map_answer(command["dir"], "ros2", topic, FIELDS[type_name](msg),
                                      bytes(memoryview(msg.data).cast("B"))))
        return dict(maps=answers)

    protocol.serve(dict(fit_grid=fit_grid, set_grid=set_grid, maps=maps))
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()


# ----------------------------------------------------------------------------------- the driver

class Failure(Exception):
    pass


def base_environment():
    """The caller's environment without anything of ROS 1, ROS 2 or a venv; Debian's tools first."""
    env = {k: v for k, v in os.environ.items() if k not in ENVIRONMENT_VARIABLES and not k.startswith("ROS")}
    env["PATH"] = "/usr/bin:/bin:/usr/sbin:/sbin:" + os.environ.get("PATH", "")
    return env


def environment_of(script, env):
    """The environment after `bash -c SCRIPT` run in `env` (SCRIPT sources a setup file)."""
    out = subprocess.run(["bash", "-c", script + ' && env -0'], env=env, stdout=subprocess.PIPE, check=True).stdout
    return dict(entry.split("=", 1) for entry in out.decode().split("\0") if "=" in entry)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Child:
    """A process with its log file; stopped with SIGINT, then SIGKILL."""

    def __init__(self, name, argv, env, cwd, log_dir, protocol=False):
        self.name = name
        self.log_path = os.path.join(log_dir, name + ".log")
        self.log_file = open(self.log_path, "w")
        self.process = subprocess.Popen(argv, env=env, cwd=cwd, stderr=self.log_file, text=True,
                                        stdin=subprocess.PIPE if protocol else subprocess.DEVNULL,
                                        stdout=subprocess.PIPE if protocol else self.log_file)

    def request(self, **command):
        """Sends one command to a client, returns its answer; Failure when it fails or ended."""
        if self.process.poll() is not None:
            raise Failure("%s ended (exit code %s); log %s" % (self.name, self.process.returncode, self.log_path))
        self.process.stdin.write(json.dumps(command) + "\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise Failure("%s ended without answering %s (exit code %s); log %s:\n%s" %
                          (self.name, command["cmd"], self.process.wait(), self.log_path, self.tail()))
        answer = json.loads(line)
        if not answer.get("ok"):
            raise Failure("%s: %s failed: %s" % (self.name, command["cmd"], answer.get("error")))
        return answer

    def tail(self, lines=20):
        with open(self.log_path, errors="replace") as f:
            return "".join(f.readlines()[-lines:])

    def alive(self):
        return self.process.poll() is None

    def cpu_seconds(self):
        """User + system CPU time of the process so far, its ended threads' included (/proc)."""
        try:
            with open("/proc/%d/stat" % self.process.pid) as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            return float("nan")
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    def stop(self):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.log_file.close()


def yaml_text(value):
    """JSON is YAML: a parameter file written without needing the yaml module."""
    return json.dumps(value)


def parse_param(text):
    name, _, value = text.partition("=")
    if not name or not _:
        raise argparse.ArgumentTypeError("--param wants NAME=VALUE (VALUE as JSON/YAML), not %r" % text)
    try:
        return name, json.loads(value)
    except ValueError:
        return name, value  # a plain string


def compare_maps(ros1, ros2):
    """Lines describing each topic's comparison, and whether every one is equal."""
    lines, equal = [], True
    by_topic = {m["topic"]: m for m in ros2}
    for one in ros1:
        two = by_topic[one["topic"]]
        differences = [name for name in one["fields"] if one["fields"][name] != two["fields"].get(name)]
        data_equal = one["size"] == two["size"] and one["sha256"] == two["sha256"]
        if data_equal:
            with open(one["file"], "rb") as a, open(two["file"], "rb") as b:
                data_equal = a.read() == b.read()
        where = ""
        if not data_equal:
            with open(one["file"], "rb") as a, open(two["file"], "rb") as b:
                x, y = a.read(), b.read()
            first = next((i for i in range(min(len(x), len(y))) if x[i] != y[i]), min(len(x), len(y)))
            where = " (first difference at byte %d of %d and %d)" % (first, len(x), len(y))
        ok = data_equal and not differences
        equal = equal and ok
        lines.append("  %-15s %s: data %d bytes, sha256 %s%s%s" % (
            "/" + one["topic"], "EQUAL" if ok else "DIFFERENT", one["size"], one["sha256"][:16],
            "" if data_equal else " vs %d bytes, sha256 %s%s" % (two["size"], two["sha256"][:16], where),
            "" if not differences else "; fields differ: " + ", ".join(
                "%s %r vs %r" % (name, one["fields"][name], two["fields"].get(name)) for name in differences)))
    return lines, equal


def late_subscriber_check(ros1_client, ros2_client, ros1_answer, ros2_answer, directory, timeout, label):
    maps1 = ros1_client.request(cmd="maps", dir=directory, timeout=timeout)["maps"]
    maps2 = ros2_client.request(cmd="maps", dir=directory, timeout=timeout)["maps"]
    say("%s: the maps received by subscribers created after set_grid answered (ROS 1 latched, ROS 2 "
        "transient local):" % label)
    lines, equal = compare_maps(maps1, maps2)
    for line in lines:
        say(line)
    fields = maps1[0]["fields"]
    say("  /map info: %d x %d, resolution %r, origin %r, frame %r" % (
        fields["width"], fields["height"], fields["resolution"], fields["origin"][:3], fields["frame_id"]))
    if (ros1_answer["occupied_3d"], ros1_answer["occupied_2d"]) != (ros2_answer["occupied_3d"],
                                                                    ros2_answer["occupied_2d"]):
        say("  set_grid answers DIFFER: occupied 3D/2D %d/%d (ROS 1) vs %d/%d (ROS 2)" % (
            ros1_answer["occupied_3d"], ros1_answer["occupied_2d"], ros2_answer["occupied_3d"],
            ros2_answer["occupied_2d"]))
        equal = False
    return equal


def run(options):
    repo = os.path.abspath(options.repo)
    ws = os.path.abspath(options.ws or os.path.join(repo, ".ws"))
    venv = os.path.abspath(options.ros2_venv or os.path.join(ws, "ros2_venv"))
    install = os.path.abspath(options.ros2_install or os.path.join(ws, "ros2_install"))
    module_dir = os.path.abspath(options.map_builder_py or os.path.join(ws, "build", "python"))
    model = os.path.abspath(options.model)
    node_binary = os.path.join(ws, "devel", "lib", "map_builder", "map_builder_node")
    for path, what in ((model, "the model"), (node_binary, "map_builder_node (build the catkin workspace)"),
                       (os.path.join(venv, "bin", "python"), "the ROS 2 venv (scripts/lib/build_ros2.sh)"),
                       (install, "the ROS 2 install space (scripts/lib/build_ros2.sh)"),
                       (os.path.join(module_dir, "map_builder_py"), "map_builder_py")):
        if not os.path.exists(path):
            raise Failure("no %s at %s" % (what, path))

    work = os.path.abspath(options.work_dir) if options.work_dir else tempfile.mkdtemp(prefix="ros_nodes_compare.")
    os.makedirs(work, exist_ok=True)
    for side in ("ros1", "ros2"):
        os.makedirs(os.path.join(work, side), exist_ok=True)
    say("work folder (logs, received arrays): %s" % work)

    params = {"map_model": model}
    if options.threads is not None:
        params["threads"] = options.threads
    params.update(dict(options.param))
    say("model %s; parameters of both nodes: %s" % (model, json.dumps(params)))

    base = base_environment()
    port = free_port()
    ros1_env = environment_of('set +u; source "%s/devel/setup.bash"' % ws, base)
    ros1_env.update(ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_HOSTNAME="127.0.0.1",
                    ROS_LOG_DIR=os.path.join(work, "ros1", "ros_log"), PYTHONUNBUFFERED="1")
    # ros2_env.sh's own exports (what scripts/test's ROS 2 tests use), for this venv and install space.
    ros2_env = environment_of(
        'export MAP_BUILDER_WS="%s"; source "%s/scripts/lib/ros2_env.sh"; ROS2_VENV="%s"; ROS2_INSTALL="%s"; '
        'eval "$(ros2_env_exports)"; set +eu' % (ws, repo, venv, install), base)
    domain = options.domain_id if options.domain_id is not None else 150 + os.getpid() % 80
    node_source = [os.path.join(repo, "ros2", "map_builder_ros2")] if options.node_source else []
    ros2_env.update(PYTHONPATH=os.pathsep.join(node_source + [module_dir, ros2_env.get("PYTHONPATH", "")]),
                    ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                    ROS_LOG_DIR=os.path.join(work, "ros2", "ros_log"), PYTHONUNBUFFERED="1",
                    RCUTILS_LOGGING_BUFFERED_STREAM="0")
    say("ROS 1: roscore on port %d, %s; ROS 2: %s, domain %d, %s%s" % (
        port, node_binary, os.path.join(venv, "bin", "python"), domain, install,
        ", the node from " + node_source[0] if node_source else ""))

    children = []

    def start(name, argv, env, cwd, protocol=False):
        child = Child(name, argv, env, cwd, work, protocol)
        children.append(child)
        return child

    timeout = options.timeout
    try:
        roscore = start("roscore", ["roscore", "-p", str(port)], ros1_env, os.path.join(work, "ros1"))
        ros1_client = start("ros1_client", ["/usr/bin/python3", THIS_FILE, "--role", "ros1-client"], ros1_env,
                            os.path.join(work, "ros1"), protocol=True)
        # The client's init_node waits for the master; set_params answers once it is there.
        ros1_client.request(cmd="set_params", node="/map_builder", params=params)
        if not roscore.alive():
            raise Failure("roscore ended; log %s:\n%s" % (roscore.log_path, roscore.tail()))
        ros1_node = start("ros1_node", [node_binary, "__name:=map_builder"], ros1_env, os.path.join(work, "ros1"))

        params_file = os.path.join(work, "ros2", "params.yaml")
        with open(params_file, "w") as f:
            f.write(yaml_text({"/**": {"ros__parameters": params}}) + "\n")
        ros2_python = os.path.join(venv, "bin", "python")
        ros2_node = start("ros2_node", [ros2_python, "-m", "map_builder_ros2_node.node", "--ros-args",
                                        "--params-file", params_file], ros2_env, os.path.join(work, "ros2"))
        ros2_client = start("ros2_client", [ros2_python, THIS_FILE, "--role", "ros2-client"], ros2_env,
                            os.path.join(work, "ros2"), protocol=True)

        if options.grid is not None:
            grid = [float(v) for v in options.grid[:4]] + [int(v) for v in options.grid[4:]]
        else:
            fit = dict(grid_size=options.fit, margin=options.margin, z_min=options.z_min, z_max=options.z_max,
                       origin_z=options.origin_z)
            fitted1 = ros1_client.request(cmd="fit_grid", timeout=timeout, **fit)
            fitted2 = ros2_client.request(cmd="fit_grid", timeout=timeout, **fit)
            for side, answer in (("ROS 1", fitted1), ("ROS 2", fitted2)):
                if not answer["success"]:
                    raise Failure("%s fit_grid failed: %s" % (side, answer["message"]))
            say("fit_grid %s on both: %s" % (json.dumps(fit), fitted1["message"]))
            if fitted1["grid"] != fitted2["grid"]:
                raise Failure("the fitted grids differ: %r (ROS 1) vs %r (ROS 2)" % (fitted1["grid"], fitted2["grid"]))
            grid = fitted1["grid"]
        cells = grid[4] * grid[5] * (grid[6] + grid[7])
        say("grid: %s (%d cells)" % (" ".join(repr(v) for v in grid), cells))

        # The first set_grid of each node (it may wait for the model's load): the maps compared.
        first1 = ros1_client.request(cmd="set_grid", grid=grid, timeout=timeout)
        first2 = ros2_client.request(cmd="set_grid", grid=grid, timeout=timeout)
        for side, answer in (("ROS 1", first1), ("ROS 2", first2)):
            if not answer["success"]:
                raise Failure("%s set_grid failed: %s" % (side, answer["message"]))
        say("first set_grid (with the model's load): ROS 1 %.3f s, ROS 2 %.3f s; ROS 1 answer: %s" % (
            first1["seconds"], first2["seconds"], first1["message"]))
        equal = late_subscriber_check(ros1_client, ros2_client, first1, first2, work, timeout, "first build")

        say("set_grid round trips, %d rounds, interleaved (seconds; build = the node's build_seconds); load "
            "average %.2f:" % (options.rounds, os.getloadavg()[0]))
        say("  %5s %10s %10s %10s %10s %8s" % ("round", "ROS 1", "build", "ROS 2", "build", "ROS2/1"))
        times = {"ROS 1": [], "ROS 2": []}
        builds = {"ROS 1": [], "ROS 2": []}
        cpu = {"ROS 1": 0.0, "ROS 2": 0.0}
        last = {}
        for r in range(options.rounds):
            order = (("ROS 1", ros1_client, ros1_node), ("ROS 2", ros2_client, ros2_node))
            for side, client, node in (order if r % 2 == 0 else order[::-1]):
                before = node.cpu_seconds()
                answer = client.request(cmd="set_grid", grid=grid, timeout=timeout)
                cpu[side] += node.cpu_seconds() - before
                if not answer["success"]:
                    raise Failure("%s set_grid failed: %s" % (side, answer["message"]))
                times[side].append(answer["seconds"])
                builds[side].append(answer["build_seconds"])
                last[side] = answer
            say("  %5d %10.4f %10.4f %10.4f %10.4f %7.2fx" % (
                r + 1, times["ROS 1"][-1], builds["ROS 1"][-1], times["ROS 2"][-1], builds["ROS 2"][-1],
                times["ROS 2"][-1] / times["ROS 1"][-1]))
        median = {side: statistics.median(values) for side, values in times.items()}
        median_build = {side: statistics.median(values) for side, values in builds.items()}
        ratio = median["ROS 2"] / median["ROS 1"]
        round_ratios = [b / a for a, b in zip(times["ROS 1"], times["ROS 2"])]
        say("  median %9.4f %10.4f %10.4f %10.4f %7.2fx  (median of the rounds' ratios %.2fx; of build_seconds "
            "%.2fx)" % (median["ROS 1"], median_build["ROS 1"], median["ROS 2"], median_build["ROS 2"], ratio,
                        statistics.median(round_ratios), median_build["ROS 2"] / median_build["ROS 1"]))
        say("  CPU time of the node process per set_grid (all its threads, in 1/%d s ticks): ROS 1 %.4f s, ROS 2 "
            "%.4f s, %.2fx; load average %.2f" % (
                os.sysconf("SC_CLK_TCK"), cpu["ROS 1"] / options.rounds, cpu["ROS 2"] / options.rounds,
                cpu["ROS 2"] / cpu["ROS 1"] if cpu["ROS 1"] else float("nan"), os.getloadavg()[0]))
        ratio_ok = ratio <= options.max_ratio
        say("set_grid ROS 2 / ROS 1 (medians of the round trips): %.2fx, target at most %.2fx: %s" % (
            ratio, options.max_ratio, "PASS" if ratio_ok else "FAIL"))

        equal = late_subscriber_check(ros1_client, ros2_client, last["ROS 1"], last["ROS 2"], work, timeout,
                                      "after the rounds") and equal
        for name, child in (("ROS 1 node", ros1_node), ("ROS 2 node", ros2_node)):
            if not child.alive():
                raise Failure("the %s ended (log %s)" % (name, child.log_path))
        ros1_client.request(cmd="quit")
        ros2_client.request(cmd="quit")
    finally:
        for child in reversed(children):
            child.stop()

    say("maps: %s" % ("EQUAL byte for byte" if equal else "DIFFERENT"))
    if equal and not options.keep and not options.work_dir:
        shutil.rmtree(work, ignore_errors=True)
    elif not options.work_dir:
        say("kept %s" % work)
    if not equal:
        return 1
    if not ratio_ok and options.fail_on_ratio:
        return 3
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--role", choices=("driver", "ros1-client", "ros2-client"), default="driver",
                        help=argparse.SUPPRESS)
    parser.add_argument("--namespace", default="/", help=argparse.SUPPRESS)
    parser.add_argument("--repo", default=os.path.dirname(os.path.dirname(os.path.dirname(THIS_FILE))),
                        help="the checkout (its scripts/lib/ros2_env.sh gives the ROS 2 environment)")
    parser.add_argument("--ws", help="the catkin workspace (default REPO/.ws): devel/lib/map_builder/map_builder_node")
    parser.add_argument("--ros2-venv", help="the Jazzy venv (default WS/ros2_venv)")
    parser.add_argument("--ros2-install", help="the install space of ros2/'s packages (default WS/ros2_install)")
    parser.add_argument("--map-builder-py", help="the folder holding map_builder_py (default WS/build/python)")
    parser.add_argument("--node-source", action="store_true",
                        help="run the ROS 2 node's Python package from REPO/ros2/map_builder_ros2 rather than the "
                             "install space's (its interfaces still come from there): a change to the node's "
                             "Python files needs no build")
    parser.add_argument("--model", help="map_model of both nodes (a world, a mesh, ...)")
    grid = parser.add_mutually_exclusive_group()
    grid.add_argument("--grid", nargs=8, metavar="V", help="the eight set_grid values")
    grid.add_argument("--fit", type=float, metavar="G", help="the grid fit_grid answers for cells of G m")
    parser.add_argument("--margin", type=float, default=0.5, help="fit_grid's margin [m] (default 0.5)")
    parser.add_argument("--z-min", type=float, help="fit_grid's z_min")
    parser.add_argument("--z-max", type=float, help="fit_grid's z_max")
    parser.add_argument("--origin-z", type=float, help="fit_grid's origin_z")
    parser.add_argument("--param", type=parse_param, action="append", default=[], metavar="NAME=VALUE",
                        help="another parameter of both nodes (VALUE as JSON, else a string); repeatable")
    parser.add_argument("--threads", type=int, help="the nodes' threads parameter (default: theirs, 0)")
    parser.add_argument("--rounds", type=int, default=7, help="timed set_grid rounds (default 7)")
    parser.add_argument("--max-ratio", type=float, default=1.5, help="target of ROS 2 / ROS 1 (default 1.5)")
    parser.add_argument("--fail-on-ratio", action="store_true", help="exit 3 when the ratio misses the target")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds for each call or message")
    parser.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID of the ROS 2 side (default 150 + pid %% 80)")
    parser.add_argument("--work-dir", help="keep logs and received arrays here (default a temporary folder, "
                                           "removed when the maps are equal)")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folder")
    options = parser.parse_args()
    if options.role == "ros1-client":
        return ros1_client(options)
    if options.role == "ros2-client":
        return ros2_client(options)
    if not options.model or (options.grid is None and options.fit is None):
        parser.error("--model and one of --grid or --fit are required")
    try:
        return run(options)
    except Failure as error:
        say("FAILED: %s" % error)
        return 1


if __name__ == "__main__":
    sys.exit(main())
