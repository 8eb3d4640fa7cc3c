"""Messages from map_builder_py's maps: the ROS 2 form of src/ros/msg_conversions.cpp.

Plain functions of plain values (no node), so the tests can check them without DDS. Every field is
filled as the ROS 1 node fills it: the header given (frame_id, stamp of the build), the
OccupancyGrid's resolution as float32, its origin (origin_x, origin_y, origin_z) with identity
orientation and map_load_time equal to the stamp, data 100 occupied / 0 free in OccupancyGrid order.

Large arrays go into the messages as array.array, filled from the core's buffers with one memory
copy: rclpy checks every element of a list or NumPy array it is given (about 1 s for 10M cells),
while an array.array of the field's type code is taken as it is and copied by the C type support
with memcpy.
"""

import array
import time

import numpy as np

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import MapMetaData, OccupancyGrid
from octomap_msgs.msg import Octomap

from map_builder_ros2.msg import Grid3D, GridSpec, ProbabilityGrid

OCTOMAP_TREE_ID = "OcTree"  # core::OCTOMAP_TREE_ID: what octomap_msgs' conversions expect for an OcTree
GRID_FIELDS = ("origin_x", "origin_y", "origin_z", "grid_size",
               "grid_number_x", "grid_number_y", "grid_number_z_hi", "grid_number_z_lo")


def typed_array(typecode: str, values) -> array.array:
    """array.array(typecode) holding the bytes of the contiguous NumPy array `values` (one copy)."""
    out = array.array(typecode)
    values = np.ascontiguousarray(values)
    if values.size:
        out.frombytes(memoryview(values).cast("B"))
    return out


def grid_values(source):
    """The eight SetGrid values of a request, a GridSpec message or a map_builder_py.GridSpec."""
    return tuple(getattr(source, name) for name in GRID_FIELDS)


def to_grid_spec_msg(spec) -> GridSpec:
    return GridSpec(**dict(zip(GRID_FIELDS, grid_values(spec))))


def float32(value: float) -> float:
    """The float32 a message's float32 field carries (rclpy keeps a double until serialised)."""
    return float(np.float32(value))


def to_map_metadata(spec, stamp: Time) -> MapMetaData:
    info = MapMetaData()
    info.map_load_time = stamp
    info.resolution = float32(spec.grid_size)
    info.width = int(spec.grid_number_x)
    info.height = int(spec.grid_number_y)
    info.origin.position.x = float(spec.origin_x)
    info.origin.position.y = float(spec.origin_y)
    info.origin.position.z = float(spec.origin_z)
    info.origin.orientation.w = 1.0
    return info


def to_occupancy_grid(maps, header) -> OccupancyGrid:
    """The 2D map: map_builder_py's map_2d already holds OccupancyGrid values (100 / 0) in its order."""
    grid = OccupancyGrid()
    grid.header = header
    grid.info = to_map_metadata(maps.spec, header.stamp)
    grid.data = typed_array("b", maps.map_2d)
    return grid


def to_octomap(maps, binary: bool, header) -> Octomap:
    payload = maps.octomap_binary if binary else maps.octomap_full
    if payload.size == 0:
        raise RuntimeError("the %s OctoMap payload was not built" % ("binary" if binary else "full"))
    msg = Octomap()
    msg.header = header
    msg.binary = binary
    msg.id = OCTOMAP_TREE_ID
    msg.resolution = float(maps.octomap_resolution)
    msg.data = typed_array("b", payload)
    return msg


def to_grid_3d(maps, header) -> Grid3D:
    """The dense grid, data[i + NX*(j + NY*k)] 1 occupied; None for a grid built tile by tile."""
    cells = maps.grid_3d
    if cells is None:
        return None
    msg = Grid3D()
    msg.header = header
    msg.spec = to_grid_spec_msg(maps.spec)
    msg.data = typed_array("B", cells)
    return msg


def to_map_offset(spec, header) -> PointStamped:
    offset = PointStamped()
    offset.header = header
    offset.point.x = float(spec.origin_x)
    offset.point.y = float(spec.origin_y)
    offset.point.z = float(spec.origin_z)
    return offset


def archive_unix_seconds(archive_time) -> int:
    """ArchiveTime::toUnixSeconds(): the header's local time, DST by the time zone's rules."""
    year, month, day, hour, minute, second = archive_time
    return int(time.mktime((year, month, day, hour, minute, second, 0, 0, -1)))


def to_probability_grid(archive, source_file: str, header) -> ProbabilityGrid:
    msg = ProbabilityGrid()
    msg.header = header
    msg.spec = to_grid_spec_msg(archive.spec)
    msg.model_name = archive.model_name
    msg.archived = Time(sec=archive_unix_seconds(archive.time), nanosec=0)
    msg.source_file = source_file
    msg.probability = typed_array("f", np.asarray(archive.probability, dtype=np.float32))
    return msg


def first_difference(a, b) -> str:
    """GridSpec::firstDifference(): the first of the eight fields that differs ("" when equal)."""
    for name, x, y in zip(GRID_FIELDS, grid_values(a), grid_values(b)):
        if not x == y:  # as numbers: -0.0 equals 0.0, NaN differs from everything
            return name
    return ""
