"""The node's parameters: doc/contract.md section 7, read from ROS 2 parameters as the ROS 1 node reads them.

Names, types and defaults are those of config/map_builder.yaml (the defaults of the core's
MapBuilderConfig; the cell limits come from map_builder_py itself). Each parameter is declared with
dynamic typing and checked here, so that a value is refused with a message naming it
("invalid parameter model_scale = -1.0: must be a finite number greater than 0") instead of rcl's
type error, and so that an integer stands for a double (`model_scale: 1`) as in ROS 1.

Where a ROS 2 parameter file cannot say what the ROS 1 file says, the value is written differently:

- `map_models`: ROS 2 parameters have no list of dictionaries. Each entry is a string, either a
  file name or a YAML mapping `"{file: shelf.stl, pose: [2, 1, 0, 0, 0, 1.5708], scale: 0.001}"`.
- `initial_grid`: a nested mapping in the file becomes the parameters `initial_grid.origin_x`, ...
  (written as the same mapping in the YAML file).
- An empty list (`exclude_models: []`) reaches the node untyped; it is read as the empty list.
- rcl refuses a list that mixes integers and doubles: write `model_pose: [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]`.
"""

import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

import map_builder_py as mb
from rcl_interfaces.msg import ParameterDescriptor

DEFAULT_MODEL_FILE = "EnvSampleWithBumpAndObstacle.wrl"
FIT_FIELDS = ("fit", "grid_size", "margin", "z_min", "z_max", "origin_z")
GRID_DOUBLES = ("origin_x", "origin_y", "origin_z", "grid_size")
GRID_COUNTS = ("grid_number_x", "grid_number_y", "grid_number_z_hi", "grid_number_z_lo")
INITIAL_GRID_FIELDS = tuple(dict.fromkeys(GRID_DOUBLES + GRID_COUNTS + FIT_FIELDS))
INT_LIMIT = 1 << 40
IDENTITY_POSE = (0.0,) * 6


class ParameterError(mb.ParameterError):
    """An invalid parameter: the message names it, its value and the reason."""


@dataclass
class Config:
    """Every setting of doc/contract.md section 7 with its default (MapBuilderConfig's)."""

    map_model: str = ""
    model_pose: Tuple[float, ...] = IDENTITY_POSE
    model_scale: float = 1.0
    # (file, pose, scale) entries; when not empty, loaded instead of map_model.
    map_models: List[Tuple[str, Tuple[float, ...], float]] = field(default_factory=list)
    exclude_models: List[str] = field(default_factory=list)
    geometry_source: str = "collision"
    strict_world: bool = False
    scene_name: str = ""
    probability_data_file: str = "MapData/"
    reuse_latest_archive: bool = False
    frame_id: str = "map"
    fill_interior: bool = False
    ground_clearance: float = 0.0
    projection_max_height: float = 0.0
    max_cells: int = mb.DEFAULT_MAX_CELLS
    max_dense_cells: int = mb.DEFAULT_MAX_DENSE_CELLS
    publish_markers: bool = True
    max_marker_cubes: int = 500000
    threads: int = 0
    load_cache: bool = True
    load_cache_dir: str = ""
    load_cache_max_mb: int = mb.DEFAULT_LOAD_CACHE_MAX_MB
    load_in_worker: bool = True
    load_memory_limit_mb: int = mb.DEFAULT_LOAD_MEMORY_LIMIT_MB
    load_time_limit: float = mb.DEFAULT_LOAD_TIME_LIMIT
    load_output_limit_mb: int = mb.DEFAULT_LOAD_OUTPUT_LIMIT_MB
    # None, a GridSpec, or a dict of Model.fit's keyword arguments ({"grid_size": g, "margin": m, ...}).
    initial_grid: Any = None


# The YAML file's order (config/map_builder.yaml); each parameter's reader is named by its kind.
PARAMETERS = (
    ("map_model", "string"), ("model_pose", "pose"), ("model_scale", "double"), ("map_models", "map_models"),
    ("exclude_models", "string_list"), ("geometry_source", "string"), ("strict_world", "bool"),
    ("scene_name", "string"), ("probability_data_file", "string"), ("reuse_latest_archive", "bool"),
    ("frame_id", "string"), ("fill_interior", "bool"), ("ground_clearance", "double"),
    ("projection_max_height", "double"), ("max_cells", "count"), ("max_dense_cells", "count"),
    ("publish_markers", "bool"), ("max_marker_cubes", "count"), ("threads", "threads"),
    ("load_cache", "bool"), ("load_cache_dir", "string"), ("load_cache_max_mb", "cache_size"),
    ("load_in_worker", "bool"), ("load_memory_limit_mb", "memory_limit"), ("load_time_limit", "double"),
    ("load_output_limit_mb", "output_limit"),
)
LOAD_CACHE_MAX_MB_LIMIT = 1 << 20  # the core's MAX_LOAD_CACHE_MAX_MB
LOAD_LIMIT_MB_LIMIT = 1 << 20  # the core's MAX_LOAD_LIMIT_MB
LOAD_TIME_LIMIT_LIMIT = 7 * 24 * 3600.0  # the core's MAX_LOAD_TIME_LIMIT
NAMES = tuple(name for name, _ in PARAMETERS) + ("initial_grid",)


def describe(value) -> str:
    """A value as the messages print it: strings quoted, lists in brackets."""
    if isinstance(value, str):
        return '"%s"' % value
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "(unset)"
    if isinstance(value, dict):
        return "{" + ", ".join("%s: %s" % (k, describe(v)) for k, v in value.items()) + "}"
    if not isinstance(value, (int, float)) and hasattr(value, "__len__"):
        return "[" + ", ".join(describe(v) for v in value) + "]"
    return repr(value)


def number_text(value: float) -> str:
    """A double as the core prints it in parameter messages (C++ ostream: 6 significant digits)."""
    return "%g" % value


def wrong_type(name, value, expected):
    raise ParameterError("invalid parameter %s = %s: expected %s" % (name, describe(value), expected))


def refuse(name, value_text, reason):
    raise ParameterError("invalid parameter %s = %s: %s" % (name, value_text, reason))


def is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def is_list(value) -> bool:
    return value is not None and not isinstance(value, (str, bytes, dict)) and hasattr(value, "__len__")


def read_double(name, value):
    if not is_number(value):
        wrong_type(name, value, "a number")
    return float(value)


def read_bool(name, value):
    if not isinstance(value, bool):
        wrong_type(name, value, "true or false")
    return value


def read_string(name, value):
    if not isinstance(value, str):
        wrong_type(name, value, "a string")
    return value


def read_integer(name, value, min_value, max_value):
    """An integer, or a double with an integral value (as ROS 1 reads counts beyond 32 bits)."""
    if not is_number(value):
        wrong_type(name, value, "an integer")
    if (not math.isfinite(value) or math.floor(value) != value or value < min_value or value > max_value):
        wrong_type(name, value, "an integer from %d to %d" % (min_value, max_value))
    return int(value)


def read_pose(name, value):
    expected = "a list of 6 numbers [x, y, z, roll, pitch, yaw]"
    if not is_list(value) or len(value) != 6 or not all(is_number(v) for v in value):
        wrong_type(name, value, expected)
    return tuple(float(v) for v in value)


def read_string_list(name, value):
    if value is None:  # "[]" in a parameter file arrives untyped
        return []
    if not is_list(value) or not all(isinstance(v, str) for v in value):
        wrong_type(name, value, "a list of strings")
    return list(value)


def read_map_models(name, value):
    """File names, or YAML mappings {file, pose, scale} written as strings."""
    import yaml

    entries = []
    for e, item in enumerate(read_string_list(name, value)):
        entry_name = "%s[%d]" % (name, e)
        text = item.strip()
        if not text.startswith("{"):
            entries.append((item, IDENTITY_POSE, 1.0))
            continue
        try:
            entry = yaml.safe_load(text)
        except yaml.YAMLError as error:
            wrong_type(entry_name, item, "a file name or a YAML mapping {file, pose, scale} (%s)" %
                       str(error).replace("\n", " "))
        if not isinstance(entry, dict):
            wrong_type(entry_name, item, "a file name or a YAML mapping {file, pose, scale}")
        for key in entry:
            if key not in ("file", "pose", "scale"):
                wrong_type(entry_name, item, "only the keys file, pose and scale (not '%s')" % key)
        if not isinstance(entry.get("file"), str):
            wrong_type(entry_name, item, "a string in field file")
        pose = read_pose(entry_name + ".pose", entry["pose"]) if "pose" in entry else IDENTITY_POSE
        scale = read_double(entry_name + ".scale", entry["scale"]) if "scale" in entry else 1.0
        entries.append((entry["file"], pose, scale))
    return entries


def read_initial_grid(values: Dict[str, Any], unknown: List[str]):
    """`initial_grid.*`: the eight set_grid fields, or fit: true with grid_size and optional fields."""
    given = {k: v for k, v in values.items() if v is not None}
    if not given and not unknown:
        return None
    shown = dict(given, **{k: "?" for k in unknown})
    fit = given.get("fit", False)
    if not isinstance(fit, bool):
        wrong_type("initial_grid", shown, "true or false in field fit")
    if fit:
        for key in list(given) + unknown:
            if key not in FIT_FIELDS:
                wrong_type("initial_grid", shown, "with fit: true, only the fields grid_size, margin, z_min, z_max "
                           "and origin_z (not '%s')" % key)
        if not is_number(given.get("grid_size")):
            wrong_type("initial_grid", shown, "a number in field grid_size")
        request = {"grid_size": float(given["grid_size"])}
        for key in ("margin", "z_min", "z_max", "origin_z"):
            if key in given:
                if not is_number(given[key]):
                    wrong_type("initial_grid", shown, "a number in field " + key)
                request[key] = float(given[key])
        return request
    if unknown:
        wrong_type("initial_grid", shown, "only the eight set_grid fields, or fit: true (not '%s')" % unknown[0])
    for key in GRID_DOUBLES:
        if not is_number(given.get(key)):
            wrong_type("initial_grid", shown, "a number in field " + key)
    for key in GRID_COUNTS:
        count = given.get(key)
        if not isinstance(count, int) or isinstance(count, bool) or not -32768 <= count <= 32767:
            wrong_type("initial_grid", shown, "an int16 in field " + key)
    return mb.GridSpec(*(float(given[k]) for k in GRID_DOUBLES), *(int(given[k]) for k in GRID_COUNTS))


def validate(config: Config):
    """MapBuilderConfig::validate(): every value's range, with the core's messages."""
    for i, v in enumerate(config.model_pose):
        if not math.isfinite(v):
            refuse("model_pose[%d]" % i, number_text(v), "must be a finite number")
    if not math.isfinite(config.model_scale) or not config.model_scale > 0.0:
        refuse("model_scale", number_text(config.model_scale), "must be a finite number greater than 0")
    if config.map_models:
        if config.map_model:
            refuse("map_model", '"%s"' % config.map_model, "set either map_model or map_models, not both")
        for i, v in enumerate(config.model_pose):
            if v != 0.0:
                refuse("model_pose[%d]" % i, number_text(v),
                       "applies to map_model only; give each map_models entry its own pose")
        if config.model_scale != 1.0:
            refuse("model_scale", number_text(config.model_scale),
                   "applies to map_model only; give each map_models entry its own scale")
    for e, (file, pose, scale) in enumerate(config.map_models):
        name = "map_models[%d]" % e
        if not file:
            refuse(name + ".file", '""', "must name a model file")
        for i, v in enumerate(pose):
            if not math.isfinite(v):
                refuse("%s.pose[%d]" % (name, i), number_text(v), "must be a finite number")
        if not math.isfinite(scale) or not scale > 0.0:
            refuse(name + ".scale", number_text(scale), "must be a finite number greater than 0")
    for p, pattern in enumerate(config.exclude_models):
        if not pattern:
            refuse("exclude_models[%d]" % p, '""', "must be a model name or glob pattern")
    if config.geometry_source not in ("collision", "visual"):
        raise ParameterError('invalid parameter geometry_source = %s: expected "collision" or "visual"' %
                             config.geometry_source)
    if not config.probability_data_file:
        refuse("probability_data_file", '""', "must name a directory or a .map file")
    if not config.frame_id:
        refuse("frame_id", '""', "must not be empty")
    if not math.isfinite(config.ground_clearance) or config.ground_clearance < 0.0:
        refuse("ground_clearance", number_text(config.ground_clearance), "must be a finite number >= 0")
    if not math.isfinite(config.projection_max_height) or config.projection_max_height < 0.0:
        refuse("projection_max_height", number_text(config.projection_max_height),
               "must be a finite number >= 0 (0 means none)")
    if 0.0 < config.projection_max_height <= config.ground_clearance:
        refuse("projection_max_height", number_text(config.projection_max_height),
               "must be greater than ground_clearance = %s (or 0 for none)" % number_text(config.ground_clearance))
    if not 1.0 <= config.load_time_limit <= LOAD_TIME_LIMIT_LIMIT:
        raise ParameterError("invalid parameter load_time_limit = %s: must be 1 to %s seconds" %
                             (number_text(config.load_time_limit), number_text(LOAD_TIME_LIMIT_LIMIT)))
    grid = config.initial_grid
    try:
        if isinstance(grid, dict):
            mb.check_fit_request(**grid)
        elif grid is not None:
            grid.validate(config.max_cells)
            if config.fill_interior and grid.cell_count > config.max_dense_cells:
                raise mb.GridSpecError(
                    "it has %d cells, more than max_dense_cells = %d, so it is built tile by tile, and "
                    "fill_interior needs the whole grid at once" % (grid.cell_count, config.max_dense_cells))
    except mb.GridSpecError as error:
        raise ParameterError("invalid parameter initial_grid: %s" % error) from None


def declare_and_read(node) -> Config:
    """Declares every parameter on `node` (defaults from Config) and reads them; raises ParameterError."""
    dynamic = ParameterDescriptor(dynamic_typing=True, read_only=True)
    config = Config()
    for name, kind in PARAMETERS:
        default = getattr(config, name)
        if kind == "map_models":
            default = [f for f, _, _ in default]
        elif kind == "pose":
            default = list(default)
        value = node.declare_parameter(name, default if default != [] else None, dynamic).value
        if kind == "string":
            value = read_string(name, value)
        elif kind == "double":
            value = read_double(name, value)
        elif kind == "bool":
            value = read_bool(name, value)
        elif kind == "count":
            value = read_integer(name, value, 1, INT_LIMIT)
        elif kind == "threads":
            value = read_integer(name, value, 0, 1024)
        elif kind == "cache_size":
            value = read_integer(name, value, 1, LOAD_CACHE_MAX_MB_LIMIT)
        elif kind == "memory_limit":
            value = read_integer(name, value, 256, LOAD_LIMIT_MB_LIMIT)
        elif kind == "output_limit":
            value = read_integer(name, value, 1, LOAD_LIMIT_MB_LIMIT)
        elif kind == "pose":
            value = read_pose(name, value)
        elif kind == "string_list":
            value = read_string_list(name, value)
        elif kind == "map_models":
            value = read_map_models(name, value)
        setattr(config, name, value)
    overrides = overridden_names(node)
    if any(name.startswith("map_models.") for name in overrides):
        raise ParameterError("invalid parameter map_models: ROS 2 parameters hold no list of mappings; write each "
                             'entry as a string, a file name or "{file: ..., pose: [x, y, z, roll, pitch, yaw], '
                             'scale: s}"')
    if "initial_grid" in overrides:
        wrong_type("initial_grid", override_value(node, "initial_grid"),
                   "a mapping of the eight set_grid fields, or {fit: true, grid_size: ...}")
    initial = {key: node.declare_parameter("initial_grid." + key, None, dynamic).value for key in INITIAL_GRID_FIELDS}
    unknown = sorted(n[len("initial_grid."):] for n in overrides
                     if n.startswith("initial_grid.") and n[len("initial_grid."):] not in INITIAL_GRID_FIELDS)
    config.initial_grid = read_initial_grid(initial, unknown)
    validate(config)
    return config


def overridden_names(node) -> List[str]:
    """The names the parameter files and --ros-args -p set (rclpy keeps them in the node)."""
    return list(getattr(node, "_parameter_overrides", {}) or {})


def override_value(node, name):
    parameter = (getattr(node, "_parameter_overrides", {}) or {}).get(name)
    return None if parameter is None else parameter.value


def unknown_parameters(node) -> List[str]:
    """Overrides that are no parameter of this node (typos), for a warning."""
    known = set(NAMES) | {"use_sim_time", "start_type_description_service"}
    return sorted(n for n in overridden_names(node)
                  if n.split(".", 1)[0] not in known and not n.startswith("qos_overrides."))


def package_share(package: str) -> Optional[str]:
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:
        return None
    try:
        return get_package_share_directory(package)
    except (PackageNotFoundError, ValueError):
        return None


def default_models_directory() -> Optional[str]:
    """The sample models: installed into share/map_builder_ros2/models, or the checkout's models/."""
    share = package_share("map_builder_ros2")
    candidates = [os.path.join(share, "models")] if share else []
    # Run from a checkout (ros2/map_builder_ros2/map_builder_ros2_node/params.py): the repository's models/.
    here = os.path.dirname(os.path.abspath(__file__))
    candidates.append(os.path.normpath(os.path.join(here, "..", "..", "..", "models")))
    for candidate in candidates:
        if os.path.isfile(os.path.join(candidate, DEFAULT_MODEL_FILE)):
            return candidate
    return candidates[0]


def resolve_model_path(name: str, parameter: str = "map_model") -> str:
    """map_model as ROS 1 resolves it: empty is the sample world, package:// through the ament index
    (the ROS 1 package's name, map_builder, means this package's installed models/ folder's parent);
    a relative name that does not exist is left to the core, which looks it up as gzserver does."""
    if not name:
        return os.path.join(default_models_directory(), DEFAULT_MODEL_FILE)
    scheme = "package://"
    if name.startswith(scheme):
        package, _, rest = name[len(scheme):].partition("/")
        share = package_share(package)
        if share is None and package == "map_builder":
            share = os.path.dirname(default_models_directory())
        if share is None:
            raise ParameterError("invalid parameter %s = %s: ROS package '%s' not found in the ament index "
                                 "(AMENT_PREFIX_PATH)" % (parameter, name, package))
        return os.path.join(share, rest) if rest else share
    if name.startswith("file://"):
        name = name[len("file://"):]
    return os.path.abspath(name) if os.path.exists(name) else name


def scene_entries(config: Config) -> List[Tuple[str, Tuple[float, ...], float]]:
    """The scene to load, with package:// and the default resolved."""
    if config.map_models:
        return [(resolve_model_path(f, "map_models[%d]" % e), pose, scale)
                for e, (f, pose, scale) in enumerate(config.map_models)]
    return [(resolve_model_path(config.map_model), config.model_pose, config.model_scale)]
