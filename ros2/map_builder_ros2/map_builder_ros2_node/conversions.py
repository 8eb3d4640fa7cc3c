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
import struct
import time

import numpy as np

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PointStamped
from nav_msgs.msg import MapMetaData, OccupancyGrid
from octomap_msgs.msg import Octomap
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from rclpy.serialization import serialize_message

from map_builder_ros2.msg import Grid3D, GridSpec, ProbabilityGrid

OCTOMAP_TREE_ID = "OcTree"  # core::OCTOMAP_TREE_ID: what octomap_msgs' conversions expect for an OcTree
CDR_LITTLE_ENDIAN = b"\x00\x01"  # the encapsulation header of little-endian CDR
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


def serialized_ending_with(msg, field: str, values) -> bytes:
    """The CDR bytes of `msg` whose last field, the byte array `field` (empty in `msg`), holds the
    contiguous NumPy array `values`: rclpy serialises the rest, the array's bytes are appended once.

    The message ends with the array's uint32 length, and a byte array needs no alignment: this is
    what rclpy would write for the whole message (up to padding bytes), without the two copies and
    the C conversion of tens of MB that publishing a message object costs.
    """
    assert list(msg.get_fields_and_field_types())[-1] == field and len(getattr(msg, field)) == 0
    data = serialize_message(msg)
    values = np.ascontiguousarray(values)
    if data[:2] != CDR_LITTLE_ENDIAN or data[-4:] != b"\0\0\0\0":
        setattr(msg, field, typed_array("b" if values.dtype == np.int8 else "B", values))
        return serialize_message(msg)
    return b"".join((data[:-4], struct.pack("<I", values.size), memoryview(values).cast("B")))


def octomap_payload(maps, binary: bool):
    payload = maps.octomap_binary if binary else maps.octomap_full
    if payload.size == 0:
        raise RuntimeError("the %s OctoMap payload was not built" % ("binary" if binary else "full"))
    return payload


def octomap_without_data(maps, binary: bool, header) -> Octomap:
    return Octomap(header=header, binary=binary, id=OCTOMAP_TREE_ID, resolution=float(maps.octomap_resolution))


def to_octomap(maps, binary: bool, header) -> Octomap:
    payload = octomap_payload(maps, binary)
    msg = octomap_without_data(maps, binary, header)
    msg.data = typed_array("b", payload)
    return msg


def serialize_octomap(maps, binary: bool, header) -> bytes:
    """to_octomap(), serialised."""
    return serialized_ending_with(octomap_without_data(maps, binary, header), "data", octomap_payload(maps, binary))


def to_grid_3d(maps, header) -> Grid3D:
    """The dense grid, data[i + NX*(j + NY*k)] 1 occupied; None for a grid built tile by tile."""
    cells = maps.grid_3d
    if cells is None:
        return None
    msg = Grid3D(header=header, spec=to_grid_spec_msg(maps.spec))
    msg.data = typed_array("B", cells)
    return msg


def serialize_grid_3d(maps, header) -> bytes:
    """to_grid_3d(), serialised; None for a grid built tile by tile."""
    cells = maps.grid_3d
    if cells is None:
        return None
    return serialized_ending_with(Grid3D(header=header, spec=to_grid_spec_msg(maps.spec)), "data", cells)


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


def to_occupied_cells_markers(cubes, header, points_per_slab=None) -> MarkerArray:
    """occupied_cells_vis_array as serializeOccupiedCellsMarkers() writes it: a DELETEALL marker, then
    one CUBE_LIST per slab of map_builder_py's OccupiedCubes (namespace "occupied_cells", id
    65536 * level + z, cubes of the slab's size at OctoMap node centres, one colour by height).

    A message of Point objects costs about 4 us a cube in rclpy; serialize_occupied_cells_markers()
    publishes the same bytes in a fraction of that. `points_per_slab` keeps only that many points
    per marker (its helper's template)."""
    markers = MarkerArray()
    markers.markers.append(Marker(header=header, action=Marker.DELETEALL))
    centres = cubes.centres
    start = 0
    for level, z, count, size, (r, g, b) in cubes.slabs:
        marker = Marker(header=header, ns="occupied_cells", id=65536 * level + z, type=Marker.CUBE_LIST,
                        action=Marker.ADD)
        marker.pose.orientation.w = 1.0
        marker.scale.x = marker.scale.y = marker.scale.z = size
        marker.color = ColorRGBA(r=r, g=g, b=b, a=1.0)
        kept = count if points_per_slab is None else min(count, points_per_slab)
        marker.points = [Point(x=x, y=y, z=z_) for x, y, z_ in centres[start:start + kept].tolist()]
        start += count
        markers.markers.append(marker)
    return markers


ONE = struct.pack("<I", 1)


def serialize_occupied_cells_markers(cubes, header) -> bytes:
    """The serialised (CDR) occupied_cells_vis_array of to_occupied_cells_markers(), built fast.

    rclpy serialises the array with one point per marker (its first cube); then each marker's point
    sequence gets its other points spliced in after that one and its length set. A Marker's fields
    from `pose` (8-aligned) to `points` have fixed sizes, so its points' uint32 length always sits
    right before the first point, and inserting 24 bytes a point keeps every later field's 8-byte
    alignment: the bytes are those rclpy would write for the whole message (up to padding bytes).
    """
    data = serialize_message(to_occupied_cells_markers(cubes, header, points_per_slab=1))
    if data[:2] != CDR_LITTLE_ENDIAN:
        return serialize_message(to_occupied_cells_markers(cubes, header))
    centres = np.ascontiguousarray(cubes.centres, dtype="<f8")
    pieces = []
    position = 0
    start = 0
    for _, _, count, _, _ in cubes.slabs:
        at = data.find(ONE + centres[start].tobytes(), position)
        point = at + 4
        # A point starts 8-aligned in the payload, which follows the 4-byte encapsulation header.
        if at < 0 or (point - 4) % 8:
            return serialize_message(to_occupied_cells_markers(cubes, header))
        pieces += [data[position:at], struct.pack("<I", count), data[point:point + 24],
                   centres[start + 1:start + count].tobytes()]
        position = point + 24
        start += count
    pieces.append(data[position:])
    return b"".join(pieces)
