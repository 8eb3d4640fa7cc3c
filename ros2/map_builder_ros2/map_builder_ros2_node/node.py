"""map_builder's ROS 2 node: the services and latched topics of the ROS 1 node (doc/contract.md
sections 4 and 9) on rclpy, the work done in C++ by map_builder_py.

    python -m map_builder_ros2_node.node --ros-args --params-file config/map_builder_ros2.yaml
    ros2 run map_builder_ros2 map_builder_ros2 --ros-args --params-file ...   (a ROS 2 install)

Threading, as in src/ros/map_builder_server.cpp:

- The model is loaded once, on a worker thread started by the constructor (map_builder_py.load
  releases the GIL, so the executor keeps serving meanwhile); `initial_grid` is built there next.
- set_grid, fit_grid, map_output and save_map share one mutually exclusive callback group and the
  build lock (`_build_lock`, also held by the initial_grid build): they run one at a time, in the
  order they arrive. A set_grid that comes while the model is loading waits for the load.
- The builds of set_grid and fit_grid run on one long-lived thread of their own (`_builds`), the
  callback waiting for them, whichever executor thread it runs on; that thread never takes the
  build lock. A build allocates tens of MB that live only until published (rclpy's C copies of
  octomap_full and grid_3d, the markers' centres and bytes). glibc's malloc serves each thread
  from an arena of its own, so on the thread of the last build, and with the freed memory kept
  (keep_freed_heap(), called by main()), they land on pages already mapped; on whichever
  executor thread comes next, or returned to the system after each build, every 4 KiB page costs
  a page fault. On the bench's house at 0.05 m (10.2M cells) the node spent about 70 ms of CPU
  per set_grid that way, 45 ms with both.
- Within a build, the marker cubes are read from the OctoMap on a third thread (`_markers_thread`)
  while the build thread publishes the other maps, as the ROS 1 node computes its markers while it
  projects the 2D map.
- static_map and octomap_binary (the service) run in a group of their own and answer at once from
  `_published`, the last complete build, which a build replaces with one assignment after
  publishing.
"""

import ctypes
import ctypes.util
import os
import platform
import queue
import sys
import threading
import time
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Optional

import map_builder_py as mb
import numpy as np
import rclpy
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import MapMetaData, OccupancyGrid
from nav_msgs.srv import GetMap
from octomap_msgs.msg import Octomap
from octomap_msgs.srv import GetOctomap
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.logging import LoggingSeverity
from rclpy.node import Node
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from map_builder_ros2.msg import Grid3D, ProbabilityGrid
from map_builder_ros2.srv import FitGrid, MapOutput, SaveMap, SetGrid

from . import conversions, params
from .qos import latched_qos

NODE_NAME = "map_builder_ros2"


@dataclass
class Published:
    """One complete build: what static_map and octomap_binary answer, and what map_output archives."""

    maps: "mb.Maps"
    header: Header
    map: OccupancyGrid


@dataclass
class BuildResult:
    """set_grid's answer (the fields of SetGrid.Response)."""

    success: bool = False
    message: str = ""
    occupied_cells_3d: int = 0
    occupied_cells_2d: int = 0
    probability_reused: bool = False
    build_seconds: float = 0.0

    def fill(self, response):
        for name in ("success", "message", "occupied_cells_3d", "occupied_cells_2d", "probability_reused",
                     "build_seconds"):
            setattr(response, name, getattr(self, name))
        return response


try:
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy_impl
except ImportError:  # an rclpy without it: every message goes through rclpy's logger
    _rclpy_impl = None


class NodeLogger:
    """The node's rclpy logger, with plain messages written straight to rcutils.

    rclpy's logger finds the caller of every message with inspect.getframeinfo(), which reads the
    caller's source line and resolves its path: about 0.7 ms a message here, three messages a
    set_grid. A message without filters (throttle_duration_sec, once, skip_first) is written by the
    same rcutils call, with the caller's function, file and line read from its frame; one with
    filters goes through rclpy's logger.
    """

    def __init__(self, logger):
        self._logger = logger
        self._write = getattr(_rclpy_impl, "rclpy_logging_rcutils_log", None)

    @property
    def name(self):
        return self._logger.name

    def _log(self, severity, message, filters):
        if filters or self._write is None:
            return self._logger.log(message, severity, **filters)
        if not self._logger.is_enabled_for(severity):
            return False
        caller = sys._getframe(2)
        self._write(severity, self._logger.name, message, caller.f_code.co_name,
                    os.path.abspath(caller.f_code.co_filename), caller.f_lineno)
        return True

    def debug(self, message, **filters):
        return self._log(LoggingSeverity.DEBUG, message, filters)

    def info(self, message, **filters):
        return self._log(LoggingSeverity.INFO, message, filters)

    def warn(self, message, **filters):
        return self._log(LoggingSeverity.WARN, message, filters)

    warning = warn

    def error(self, message, **filters):
        return self._log(LoggingSeverity.ERROR, message, filters)

    def fatal(self, message, **filters):
        return self._log(LoggingSeverity.FATAL, message, filters)


class BuildThread:
    """One daemon thread running the functions given to it one after another (see the module's
    docstring for why the builds run on one thread)."""

    def __init__(self, name: str):
        self._jobs = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._serve, name=name, daemon=True)
        self._thread.start()

    def _serve(self):
        while True:
            future, function, args = self._jobs.get()
            if not future.set_running_or_notify_cancel():
                continue
            try:
                future.set_result(function(*args))
            except BaseException as error:  # noqa: BLE001 (the caller's result() raises it)
                future.set_exception(error)

    def submit(self, function, *args) -> Future:
        future = Future()
        self._jobs.put((future, function, args))
        return future

    def run(self, function, *args):
        """function(*args) on the thread; its result, or its exception raised here."""
        return self.submit(function, *args).result()


# glibc's mallopt() parameters (malloc.h) and the values keep_freed_heap() sets.
M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
KEPT_FREED_HEAP_BYTES = 64 << 20
MAPPED_ALLOCATION_BYTES = 32 << 20  # glibc's largest M_MMAP_THRESHOLD on 64-bit systems


def keep_freed_heap() -> bool:
    """Has glibc's malloc keep up to 64 MiB of freed memory at the top of an arena for the next
    allocations (M_TRIM_THRESHOLD) and serve blocks below 32 MiB from its arenas (M_MMAP_THRESHOLD),
    so that each build reuses the pages of the last one (see the module's docstring). By default
    the thresholds follow the largest block freed so far and a build's temporaries are returned to
    the system now and then. Blocks of 32 MiB and more (grids of tens of millions of cells) are
    still mapped and unmapped on their own, and map_builder_py trims every arena after loading a
    model. False, changing nothing, where the C library is not glibc."""
    if sys.platform != "linux" or platform.libc_ver()[0] != "glibc":
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        # Setting either disables glibc's dynamic thresholds: both are set.
        return bool(libc.mallopt(M_MMAP_THRESHOLD, MAPPED_ALLOCATION_BYTES)) and \
            bool(libc.mallopt(M_TRIM_THRESHOLD, KEPT_FREED_HEAP_BYTES))
    except (OSError, AttributeError):
        return False


def number_text(value: float) -> str:
    """A number as the ROS 1 node's messages print it (C++ ostream: 6 significant digits)."""
    return "%g" % value


def absolute_path(path: str) -> str:
    """absolutePath() of the ROS 1 layer: relative to the working directory, not normalised."""
    return path if not path or path.startswith("/") else os.path.join(os.getcwd(), path)


class MapBuilderNode(Node):
    """The ROS 2 map_builder. Raises params.ParameterError for an invalid parameter."""

    def __init__(self, node_name: str = NODE_NAME, **kwargs):
        super().__init__(node_name, **kwargs)
        self._node_logger = NodeLogger(super().get_logger())
        log = self.get_logger()
        self.config = params.declare_and_read(self)
        for name in params.unknown_parameters(self):
            log.warn("unknown parameter %s (ignored)" % name)
        self.scene = params.scene_entries(self.config)
        path = absolute_path(self.config.probability_data_file)
        self.archive_path = path
        self.archive_is_file = path.endswith(".map")
        self.archive_dir = (os.path.dirname(path) or ".") if self.archive_is_file else path
        for entry in self.scene:
            log.info("model %s" % entry[0])
        log.info("archive %s %s, frame %s" % ("file" if self.archive_is_file else "directory", path,
                                               self.config.frame_id))

        self._model: Optional[mb.Model] = None
        self._model_error = ""
        self._model_ready = threading.Event()
        self._build_lock = threading.Lock()
        self._published: Optional[Published] = None

        qos = latched_qos()
        self._map_pub = self.create_publisher(OccupancyGrid, "map", qos)
        self._map_metadata_pub = self.create_publisher(MapMetaData, "map_metadata", qos)
        self._octomap_binary_pub = self.create_publisher(Octomap, "octomap_binary", qos)
        self._octomap_full_pub = self.create_publisher(Octomap, "octomap_full", qos)
        self._grid_3d_pub = self.create_publisher(Grid3D, "grid_3d", qos)
        self._map_offset_pub = self.create_publisher(PointStamped, "map_offset", qos)
        self._probability_pub = self.create_publisher(ProbabilityGrid, "probability_map", qos)
        self._markers_pub = (self.create_publisher(MarkerArray, "occupied_cells_vis_array", qos)
                             if self.config.publish_markers else None)

        build_group = MutuallyExclusiveCallbackGroup()
        read_group = ReentrantCallbackGroup()
        self.create_service(SetGrid, "set_grid", self._on_set_grid, callback_group=build_group)
        self.create_service(FitGrid, "fit_grid", self._on_fit_grid, callback_group=build_group)
        self.create_service(MapOutput, "map_output", self._on_map_output, callback_group=build_group)
        self.create_service(SaveMap, "save_map", self._on_save_map, callback_group=build_group)
        self.create_service(GetMap, "static_map", self._on_static_map, callback_group=read_group)
        self.create_service(GetOctomap, "octomap_binary", self._on_get_octomap, callback_group=read_group)

        self._builds = BuildThread("map_builder_build")
        self._markers_thread = BuildThread("map_builder_markers") if self.config.publish_markers else None
        self._worker = threading.Thread(target=self._start_up, name="map_builder_start_up", daemon=True)
        self._worker.start()

    # --- start-up -------------------------------------------------------------------------------


    def get_logger(self):
        """The node's logger (NodeLogger: rclpy's, cheaper per message)."""
        logger = getattr(self, "_node_logger", None)
        return logger if logger is not None else super().get_logger()
    def _start_up(self):
        log = self.get_logger()
        config = self.config
        try:
            model = mb.load(self.scene, exclude_models=config.exclude_models,
                            geometry_source=config.geometry_source, strict_world=config.strict_world,
                            scene_name=config.scene_name, load_cache=config.load_cache,
                            load_cache_dir=config.load_cache_dir, load_cache_max_mb=config.load_cache_max_mb,
                            reuse_model_files=False, load_in_worker=config.load_in_worker,
                            load_memory_limit_mb=config.load_memory_limit_mb,
                            load_time_limit=config.load_time_limit,
                            load_output_limit_mb=config.load_output_limit_mb)
            log.info("loaded " + model.summary())
            log.info(model.timing_summary())
            for warning in model.warnings:
                log.warn(warning)
            if model.warnings:
                log.warn("%d load warning(s) above; every set_grid answer lists them" % len(model.warnings))
            self._model = model
        except Exception as error:  # noqa: BLE001 (every failure is served as set_grid's answer)
            self._model_error = "model not loaded: %s" % error
            log.error("%s (every set_grid will answer with this error)" % self._model_error)
        self._model_ready.set()

        if self._model is None or config.initial_grid is None:
            return
        with self._build_lock:
            spec = config.initial_grid
            if isinstance(spec, dict):
                try:
                    spec, summary = self._model.fit_with_summary(
                        ground_clearance=config.ground_clearance, max_cells=config.max_cells, **spec)
                    log.info("initial_grid " + summary)
                except Exception as error:  # noqa: BLE001
                    log.error("initial_grid failed: %s" % error)
                    return
            result = self._build_and_publish(spec)
        if result.success:
            log.info("initial_grid built: " + result.message)
        else:
            log.error("initial_grid failed: " + result.message)

    def wait_for_start_up(self, timeout: Optional[float] = None) -> bool:
        """Waits for the start-up worker (the load, then initial_grid); True when it has ended."""
        self._worker.join(timeout)
        return not self._worker.is_alive()

    def wait_for_model(self, timeout: Optional[float] = None) -> "mb.Model":
        """The loaded model, once the load is over; raises ModelLoadError with the load's error."""
        if not self._model_ready.wait(timeout):
            raise mb.ModelLoadError("model not loaded yet")
        if self._model is None:
            raise mb.ModelLoadError(self._model_error)
        return self._model

    # --- building -------------------------------------------------------------------------------

    def _header(self) -> Header:
        # The node's clock: ROS time under use_sim_time.
        return Header(frame_id=self.config.frame_id, stamp=self.get_clock().now().to_msg())

    def _build_and_publish(self, values) -> BuildResult:
        """Builds every map of the grid `values` (a GridSpec or the eight values) and publishes them.

        Everything a request can be refused for, and the build itself, happens before the first
        publish, so a refused or failed request leaves the published maps as they were; only running
        out of memory while the messages are written and published (the marker cubes are computed
        meanwhile, on the markers thread) can stop part way. Called with the build lock held.
        """
        start = time.monotonic()
        result = BuildResult()
        config = self.config
        log = self.get_logger()
        spec = None
        try:
            spec = values if isinstance(values, mb.GridSpec) else mb.GridSpec(*values)
            spec.validate(config.max_cells)
            model = self.wait_for_model()
            if not spec.lattice_aligned:
                log.warn("origin is not a multiple of grid_size %s: the OctoMap lattice is shifted from the grid "
                         "by less than half a cell; grid_3d is exact" % number_text(spec.grid_size))
            tiled = spec.cell_count > config.max_dense_cells
            if tiled:
                log.info("%d cells, more than max_dense_cells = %d: building tile by tile" %
                         (spec.cell_count, config.max_dense_cells))
            header = self._header()
            maps = mb.build(model, spec, fill_interior=config.fill_interior,
                            ground_clearance=config.ground_clearance,
                            projection_max_height=config.projection_max_height, threads=config.threads,
                            max_cells=config.max_cells, max_dense_cells=config.max_dense_cells)
            # The marker cubes are read from the OctoMap on a thread of their own (occupied_cubes
            # releases the GIL) while this one writes and publishes the other messages.
            cubes = (self._markers_thread.submit(maps.occupied_cubes, config.max_marker_cubes)
                     if self._markers_pub is not None else None)
            grid_msg = conversions.to_occupancy_grid(maps, header)
            # The large messages hold the core's buffers: publish() copies each once into its C message.
            octomap_binary = conversions.octomap_to_publish(maps, True, header)
            octomap_full = conversions.octomap_to_publish(maps, False, header)
            grid_3d = None if maps.tiled else conversions.grid_3d_to_publish(maps, header)
            offset = conversions.to_map_offset(spec, header)
            # No archive holds a tiled grid (map_output refuses them).
            probability = None if maps.tiled else self._find_reusable_archive(
                spec, mb.sanitize_model_name(model.name), header)

            self._map_pub.publish(grid_msg)
            self._map_metadata_pub.publish(grid_msg.info)
            self._octomap_binary_pub.publish(octomap_binary)
            self._octomap_full_pub.publish(octomap_full)
            # A grid built in tiles has no dense grid: grid_3d keeps its last message.
            if grid_3d is not None:
                self._grid_3d_pub.publish(grid_3d)
            self._map_offset_pub.publish(offset)
            if cubes is not None:
                self._markers_pub.publish(self._markers(maps, cubes.result(), header))  # already serialised
            if probability is not None:
                self._probability_pub.publish(probability)
            self._published = Published(maps=maps, header=header, map=grid_msg)

            reused = probability is not None
            result.success = True
            result.occupied_cells_3d = maps.occupied_3d
            result.occupied_cells_2d = maps.occupied_2d
            result.probability_reused = reused
            result.build_seconds = time.monotonic() - start
            message = ("built %s: %d of %d cells occupied, %d of %d in 2D; voxelise %s s, 2D %s s, octomap %s s, "
                       "total %s s" % (spec, maps.occupied_3d, spec.cell_count, maps.occupied_2d,
                                       spec.grid_number_x * spec.grid_number_y, number_text(maps.voxelize_seconds),
                                       number_text(maps.project_seconds), number_text(maps.octomap_seconds),
                                       number_text(result.build_seconds)))
            if reused:
                message += "; archived probabilities reused"
            if maps.tiled:
                message += ("; built tile by tile (%d cells, more than max_dense_cells = %d): grid_3d not published, "
                            "no probabilities reused, map_output refused for this grid" %
                            (spec.cell_count, config.max_dense_cells))
            log.info(message)
            # The load warnings say what the map lacks: every answer carries them.
            if model.warnings:
                message += "; %d load warning(s): %s" % (len(model.warnings), " | ".join(model.warnings))
            result.message = message
        except MemoryError:
            result.message = "out of memory building %s; lower the cell count or raise the memory" % (
                spec if spec is not None else "the grid")
        except Exception as error:  # noqa: BLE001 (the core's message is the answer)
            result.message = str(error)
        return result

    def _markers(self, maps, cubes, header) -> bytes:
        """occupied_cells_vis_array, serialised, from the cubes of the OctoMap's occupied leaves."""
        if cubes.min_level > 0:
            self.get_logger().info(
                "occupied_cells_vis_array: %d occupied OctoMap leaves merged into %d cubes of at least %s m to fit "
                "max_marker_cubes = %d" % (cubes.leaf_count, cubes.count, number_text(maps.spec.grid_size *
                                                                                       2 ** cubes.min_level),
                                           self.config.max_marker_cubes))
        return conversions.serialize_occupied_cells_markers(cubes, header)

    def _find_reusable_archive(self, spec, model_name: str, header: Header) -> Optional[ProbabilityGrid]:
        """doc/contract.md section 6: the archive to publish on probability_map, or None."""
        log = self.get_logger()
        candidates = []
        if self.archive_is_file:
            candidates = [self.archive_path]
        elif self.config.reuse_latest_archive and os.path.exists(self.archive_dir):
            try:
                names = sorted(e.name for e in os.scandir(self.archive_dir)
                               if len(e.name) > 4 and e.name.endswith(".map") and e.is_file())
            except OSError as error:
                log.warn('no archive reused: "%s": cannot list the archive directory: %s' %
                         (self.archive_dir, error.strerror))
                return None
            candidates = [os.path.join(self.archive_dir, name) for name in names]
        found = None
        newest = -1.0
        for path in candidates:
            try:
                archive = mb.read_archive(path)
            except mb.ArchiveError as error:
                log.warn("archive not reused: %s" % error)
                continue
            difference = ""
            if archive.model_name != model_name:
                difference = "model name '%s' (this model is '%s')" % (archive.model_name, model_name)
            elif not archive.spec == spec:
                difference = "%s (archive grid %s, requested %s)" % (
                    conversions.first_difference(archive.spec, spec), archive.spec, spec)
            if difference:
                if self.archive_is_file:
                    log.warn("archive %s not reused: it differs in %s" % (path, difference))
                continue
            # Later files win ties: names sort by time, then by the _N suffix.
            seconds = conversions.archive_unix_seconds(archive.time)
            if seconds >= newest:
                newest = seconds
                found = (archive, path)
        if found is None:
            if not self.archive_is_file and self.config.reuse_latest_archive:
                log.warn("no archive in %s matches model '%s' and grid %s" % (self.archive_dir, model_name, spec))
            return None
        return conversions.to_probability_grid(found[0], found[1], header)

    # --- build services -------------------------------------------------------------------------

    def _on_set_grid(self, request, response):
        with self._build_lock:
            result = self._builds.run(self._build_and_publish, conversions.grid_values(request))
        if not result.success:
            self.get_logger().warn("set_grid refused: " + result.message)
        return result.fill(response)

    def _on_fit_grid(self, request, response):
        with self._build_lock:
            response.success = False
            try:
                fit = dict(grid_size=request.grid_size, margin=request.margin,
                           z_min=request.z_min if request.has_z_min else None,
                           z_max=request.z_max if request.has_z_max else None,
                           origin_z=request.origin_z if request.has_origin_z else None)
                mb.check_fit_request(**fit)  # before waiting for a model, so a bad request is answered at once
                spec, summary = self.wait_for_model().fit_with_summary(
                    ground_clearance=self.config.ground_clearance, max_cells=self.config.max_cells, **fit)
                response.grid = conversions.to_grid_spec_msg(spec)
                response.cells = spec.cell_count
                response.message = summary
                if request.build:
                    built = self._builds.run(self._build_and_publish, spec)
                    response.success = built.success
                    response.message += "; " + built.message
                    response.occupied_cells_3d = built.occupied_cells_3d
                    response.occupied_cells_2d = built.occupied_cells_2d
                    response.probability_reused = built.probability_reused
                    response.build_seconds = built.build_seconds
                else:
                    response.success = True
                    self.get_logger().info(response.message)
            except Exception as error:  # noqa: BLE001
                response.message = str(error)
        if not response.success:
            self.get_logger().warn("fit_grid refused: " + response.message)
        return response

    def _on_map_output(self, request, response):
        with self._build_lock:
            response.success = False
            try:
                response.archive_path, count = self._archive(request)
                response.success = True
                response.message = "archived %d probabilities" % count
                self.get_logger().info("%s in %s" % (response.message, response.archive_path))
            except MemoryError:
                response.message = "map_output refused: out of memory"
            except Exception as error:  # noqa: BLE001
                response.message = str(error)
                self.get_logger().warn(response.message)
        return response

    def _archive(self, request):
        """map_output's checks, in the ROS 1 node's order and with its messages, then the new archive."""
        current = self._published
        if current is None:
            raise mb.ArchiveError("map_output refused: no grid has been built yet (call set_grid first)")
        spec = current.maps.spec
        if current.maps.tiled:
            raise mb.ArchiveError(
                "map_output refused: the current grid %s has %d cells, more than max_dense_cells = %d, so it was "
                "built tile by tile and has no dense grid to archive probabilities for" %
                (spec, spec.cell_count, self.config.max_dense_cells))
        values = np.frombuffer(request.value, dtype=np.float32) if len(request.value) else np.zeros(0, np.float32)
        if request.num < 0 or request.num != values.size:
            raise mb.ArchiveError("map_output refused: num = %d but value has %d entries" % (request.num, values.size))
        if values.size != spec.cell_count:
            raise mb.ArchiveError("map_output refused: value has %d entries but the current grid %s has %d cells" %
                                  (values.size, spec, spec.cell_count))
        bad = np.flatnonzero(~(np.isfinite(values) & (values >= 0.0) & (values <= 1.0)))
        if bad.size:
            i = int(bad[0])
            raise mb.ArchiveError("map_output refused: value[%d] = %f is not a probability in [0, 1]" %
                                  (i, float(values[i])))
        # float32 to float64 is exact: the archive holds the values as sent.
        path = mb.write_archive(self.archive_dir, mb.sanitize_model_name(self.wait_for_model().name), spec,
                                values.astype(np.float64))
        return path, values.size

    def _on_save_map(self, request, response):
        with self._build_lock:
            response.success = False
            try:
                current = self._published
                if current is None:
                    raise mb.Error("save_map refused: no grid has been built yet (call set_grid first)")
                # map_saver's defaults: the working directory, and here the model's name.
                directory = absolute_path(request.directory) if request.directory else absolute_path(".")
                basename = request.basename or mb.sanitize_model_name(self.wait_for_model().name)
                response.files = current.maps.write(directory, basename)
                response.success = True
                response.message = "saved %d files of %s to %s" % (len(response.files), current.maps.spec, directory)
                self.get_logger().info(response.message)
            except Exception as error:  # noqa: BLE001
                response.message = str(error)
                self.get_logger().warn(response.message)
        return response

    # --- read services --------------------------------------------------------------------------

    def _on_static_map(self, request, response):
        current = self._published
        if current is None:
            # ROS 1 fails the call; a ROS 2 service always answers: an empty map (width 0) says "none yet".
            self.get_logger().warn("static_map called before any set_grid succeeded", throttle_duration_sec=5.0)
            response.map.header = self._header()
            return response
        response.map = current.map
        return response

    def _on_get_octomap(self, request, response):
        current = self._published
        if current is None:
            self.get_logger().warn("octomap_binary called before any set_grid succeeded", throttle_duration_sec=5.0)
            response.map.header = self._header()
            response.map.binary = True
            response.map.id = conversions.OCTOMAP_TREE_ID
            return response
        response.map = conversions.to_octomap(current.maps, True, current.header)
        return response


def main(args=None) -> int:
    keep_freed_heap()
    rclpy.init(args=args if args is not None else sys.argv)
    try:
        node = MapBuilderNode()
    except params.ParameterError as error:
        rclpy.logging.get_logger(NODE_NAME).error("map_builder not started: %s" % error)
        rclpy.try_shutdown()
        return 1
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown(timeout_sec=10)
        # Destroying the node's services can crash rclpy now and then (a segmentation fault in
        # Service.destroy, seen after a Ctrl-C whether or not the context was already shut down), and
        # so can the handles' finalizers at interpreter exit: the context is shut down, which ends
        # every DDS entity, and the process ends without Python's teardown.
        rclpy.try_shutdown()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
