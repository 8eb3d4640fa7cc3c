"""map_builder's core from Python: exact maps of a world from its 3D model.

Five lines from a Gazebo world to its maps::

    import map_builder_py as mb
    world = mb.load("bookstore.world")            # SDF, URDF/xacro, VRML97 or any assimp mesh
    grid = world.fit(0.05, margin=0.2)            # as the fit_grid service fits it
    maps = mb.build(world, grid, ground_clearance=0.1, projection_max_height=0.3)
    maps.write("maps", "bookstore")               # .pgm .yaml .bt .ot .binvox .png

``maps.grid_3d`` (uint8, shape (NZ, NY, NX)) and ``maps.map_2d`` (int8, shape (NY, NX), 100 occupied,
0 free, OccupancyGrid order) are read-only NumPy views of the core's buffers: no copy is made, and
each view keeps its maps alive. The maps are byte for byte those of the ROS 1 node and the CLI for
the same model and grid (doc/contract.md section 9).
"""

from typing import Iterable, Optional, Sequence, Tuple, Union

from ._core import (  # noqa: F401  (the module's public names)
    DEFAULT_LOAD_CACHE_MAX_MB,
    DEFAULT_LOAD_MEMORY_LIMIT_MB,
    DEFAULT_LOAD_OUTPUT_LIMIT_MB,
    DEFAULT_LOAD_TIME_LIMIT,
    DEFAULT_MAX_CELLS,
    DEFAULT_MAX_DENSE_CELLS,
    Archive,
    ArchiveError,
    Error,
    GridSpec,
    GridSpecError,
    Maps,
    Model,
    ModelLoadError,
    OccupiedCubes,
    ParameterError,
    check_fit_request,
    default_load_cache_dir,
    read_archive,
    release_model_files,
    sanitize_model_name,
    write_archive,
)
from . import _core

__all__ = [
    "load", "build", "GridSpec", "Model", "Maps", "OccupiedCubes", "Archive", "read_archive", "write_archive",
    "check_fit_request", "sanitize_model_name", "default_load_cache_dir", "release_model_files",
    "Error", "ModelLoadError", "GridSpecError", "ParameterError", "ArchiveError",
    "DEFAULT_MAX_CELLS", "DEFAULT_MAX_DENSE_CELLS", "DEFAULT_LOAD_CACHE_MAX_MB",
    "DEFAULT_LOAD_MEMORY_LIMIT_MB", "DEFAULT_LOAD_TIME_LIMIT", "DEFAULT_LOAD_OUTPUT_LIMIT_MB",
]

Pose = Sequence[float]
SceneEntry = Union[str, Tuple[str, Pose], Tuple[str, Pose, float]]


def _entry(entry: SceneEntry):
    if isinstance(entry, str):
        return (entry, (0.0,) * 6, 1.0)
    file, pose, *rest = entry
    pose = tuple(float(v) for v in pose)
    if len(pose) != 6:
        raise ParameterError(f"pose of {file!r}: {len(pose)} values, expected 6 (x y z roll pitch yaw)")
    return (str(file), pose, float(rest[0]) if rest else 1.0)


def load(model: Union[str, Sequence[SceneEntry]], pose: Pose = (0, 0, 0, 0, 0, 0), scale: float = 1.0, *,
         exclude_models: Iterable[str] = (), geometry_source: str = "collision", strict_world: bool = False,
         scene_name: str = "", load_cache: bool = True, load_cache_dir: str = "",
         load_cache_max_mb: int = DEFAULT_LOAD_CACHE_MAX_MB, reuse_model_files: bool = True,
         load_in_worker: bool = True, load_memory_limit_mb: int = DEFAULT_LOAD_MEMORY_LIMIT_MB,
         load_time_limit: float = DEFAULT_LOAD_TIME_LIMIT,
         load_output_limit_mb: int = DEFAULT_LOAD_OUTPUT_LIMIT_MB) -> Model:
    """Loads a model file as map_model (with pose and scale), or a composed scene as map_models.

    ``model`` is a file name or a list of entries ``file``, ``(file, pose)`` or ``(file, pose, scale)``.
    The options are the node's parameters of the same name. Load warnings are in ``Model.warnings``.
    With ``load_cache`` (the default, as for the node and the CLI) a model whose files are all
    unchanged comes from the load cache in ``load_cache_dir`` (empty: ``default_load_cache_dir()``);
    ``Model.timing_summary()`` says whether it did. With ``reuse_model_files`` the model files a world
    includes stay parsed for the next loads in this process (while their text and the model folders
    are the same): a batch of worlds that share their models parses each once.
    ``release_model_files()`` frees them.
    Without ``reuse_model_files``, and with ``load_in_worker`` (the default, as for the nodes and
    the CLI), the parsers run in a worker process with the ``load_memory_limit_mb``,
    ``load_time_limit`` and ``load_output_limit_mb`` limits: a file that crashes or hangs them is a
    ModelLoadError, never the end of this interpreter. Kept parses need this process, so with
    ``reuse_model_files`` the parsers run here: pass ``reuse_model_files=False`` for files you do
    not trust (doc/robustness.md). Raises ModelLoadError with the core's message.
    """
    if isinstance(model, (str, bytes)) or hasattr(model, "__fspath__"):
        entries = [(str(model), tuple(float(v) for v in pose), float(scale))]
        if len(entries[0][1]) != 6:
            raise ParameterError(f"model_pose: {len(entries[0][1])} values, expected 6 (x y z roll pitch yaw)")
    else:
        entries = [_entry(e) for e in model]
    return _core._load(entries, list(exclude_models), geometry_source, bool(strict_world), scene_name,
                       bool(load_cache), str(load_cache_dir), int(load_cache_max_mb), bool(reuse_model_files),
                       bool(load_in_worker), int(load_memory_limit_mb), float(load_time_limit),
                       int(load_output_limit_mb))


def build(model: Model, spec: GridSpec, *, fill_interior: bool = False, ground_clearance: float = 0.0,
          projection_max_height: float = 0.0, threads: int = 0, max_cells: int = DEFAULT_MAX_CELLS,
          max_dense_cells: int = DEFAULT_MAX_DENSE_CELLS) -> Maps:
    """Builds every map of ``spec`` from ``model`` as set_grid does (the GIL is released meanwhile)."""
    return _core._build(model, spec, bool(fill_interior), float(ground_clearance), float(projection_max_height),
                        int(threads), int(max_cells), int(max_dense_cells))
