"""map_builder_ros2's interfaces have the ROS 1 package's fields, and rosidl generated them so.

The field lists of ros2/map_builder_ros2/{msg,srv} must equal those of the ROS 1 package's
{msg,srv} (same names, same order, same types once the ROS 2 spelling of Header and time is
applied); the generated Python classes must have exactly those fields; octomap_msgs must have the
official ROS 2 package's fields and type hashes; both package.xml files must be valid for
catkin_pkg.
"""

import json
import os
import re

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE = os.path.dirname(HERE)
ROS2 = os.path.dirname(PACKAGE)
REPO = os.path.dirname(ROS2)

INTERFACES = {
    "msg": ["GridSpec", "Grid3D", "ProbabilityGrid"],
    "srv": ["SetGrid", "FitGrid", "SaveMap", "MapOutput"],
}
# How a ROS 1 type is written in ROS 2 (the only adaptations the files may make).
ROS1_TO_ROS2_TYPES = {"Header": "std_msgs/Header", "time": "builtin_interfaces/Time",
                      "duration": "builtin_interfaces/Duration"}
# The official ROS 2 octomap_msgs (2.0.x), field for field.
OCTOMAP_MSGS = {
    ("msg", "Octomap"): [[("std_msgs/Header", "header"), ("bool", "binary"), ("string", "id"),
                          ("float64", "resolution"), ("int8[]", "data")]],
    ("msg", "OctomapWithPose"): [[("std_msgs/Header", "header"), ("geometry_msgs/Pose", "origin"),
                                  ("octomap_msgs/Octomap", "octomap")]],
    ("srv", "GetOctomap"): [[], [("octomap_msgs/Octomap", "map")]],
    ("srv", "BoundingBoxQuery"): [[("geometry_msgs/Point", "min"), ("geometry_msgs/Point", "max")], []],
}
# Type hashes (REP 2011) of the official ROS 2 octomap_msgs on Jazzy: equal hashes are what lets
# a ROS 2 node of the official package talk to one built against this copy.
OCTOMAP_MSGS_TYPE_HASHES = {
    "msg/Octomap": "RIHS01_9891a19a05b70ec20aa8f45db3f8300b9ab80afff32c61c549d25087da9625b0",
    "msg/OctomapWithPose": "RIHS01_e65f8760aa96a2acef86b6d206175cfc78420082b6159dd3fa6ebf93f5f81979",
}
FIELD = re.compile(r"^([A-Za-z][A-Za-z0-9_/]*(?:\[\d*\])?)\s+([A-Za-z][A-Za-z0-9_]*)\s*$")


def fields(path):
    """The (type, name) lists of an interface file, one per section (request, response)."""
    sections = [[]]
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            if line == "---":
                sections.append([])
                continue
            match = FIELD.match(line)
            assert match, "%s: not a field (constants are not expected): %r" % (path, line)
            sections[-1].append((match.group(1), match.group(2)))
    return sections


def ros1_as_ros2(sections):
    def convert(type_name):
        base, brackets = re.match(r"^([^\[]+)(\[\d*\])?$", type_name).groups()
        return ROS1_TO_ROS2_TYPES.get(base, base) + (brackets or "")

    return [[(convert(t), n) for t, n in section] for section in sections]


def all_interfaces():
    return [(kind, name) for kind, names in INTERFACES.items() for name in names]


@pytest.mark.parametrize("kind,name", all_interfaces())
def test_fields_equal_the_ros1_package(kind, name):
    ros1 = os.path.join(REPO, kind, name + "." + kind)
    if not os.path.isfile(ros1):
        pytest.skip("the ROS 1 package's %s/ is not beside ros2/ (not a map_builder checkout)" % kind)
    ros2 = os.path.join(PACKAGE, kind, name + "." + kind)
    assert fields(ros2) == ros1_as_ros2(fields(ros1))


@pytest.mark.parametrize("kind,name", all_interfaces())
def test_field_names_follow_ros2_rules(kind, name):
    for section in fields(os.path.join(PACKAGE, kind, name + "." + kind)):
        for _, field_name in section:
            assert re.match(r"^(?!.*__)(?!.*_$)[a-z][a-z0-9_]*$", field_name), field_name


@pytest.mark.parametrize("kind,name", sorted(OCTOMAP_MSGS))
def test_octomap_msgs_fields_equal_the_official_package(kind, name):
    assert fields(os.path.join(ROS2, "octomap_msgs", kind, name + "." + kind)) == OCTOMAP_MSGS[(kind, name)]


@pytest.mark.parametrize("interface", sorted(OCTOMAP_MSGS_TYPE_HASHES))
def test_octomap_msgs_type_hashes_equal_the_official_package(interface):
    ament_index = pytest.importorskip("ament_index_python.packages")
    try:
        share = ament_index.get_package_share_directory("octomap_msgs")
    except ament_index.PackageNotFoundError:
        pytest.skip("octomap_msgs is not installed")
    with open(os.path.join(share, interface + ".json")) as f:
        description = json.load(f)
    assert description["type_hashes"][0]["type_name"] == "octomap_msgs/" + interface
    assert description["type_hashes"][0]["hash_string"] == OCTOMAP_MSGS_TYPE_HASHES[interface]


# What rosidl's Python classes report for a .msg type (get_fields_and_field_types()).
PY_TYPES = {"bool": "boolean", "float32": "float", "float64": "double", "string": "string"}


def python_type(type_name, package):
    base, brackets = re.match(r"^([^\[]+)(\[\d*\])?$", type_name).groups()
    if "/" not in base and base[0].isupper():
        base = package + "/" + base
    base = PY_TYPES.get(base, base)
    return "sequence<%s>" % base if brackets == "[]" else base


def generated_classes(package, kind, name):
    module = pytest.importorskip("%s.%s" % (package, kind))
    interface = getattr(module, name)
    return [interface] if kind == "msg" else [interface.Request, interface.Response]


@pytest.mark.parametrize("package,kind,name",
                         [("map_builder_ros2", k, n) for k, n in all_interfaces()] +
                         [("octomap_msgs", k, n) for k, n in sorted(OCTOMAP_MSGS)])
def test_generated_python_classes_have_these_fields(package, kind, name):
    path = os.path.join(ROS2, package, kind, name + "." + kind)
    for cls, section in zip(generated_classes(package, kind, name), fields(path)):
        expected = {n: python_type(t, package) for t, n in section}
        assert cls.get_fields_and_field_types() == expected
        assert list(cls.get_fields_and_field_types()) == [n for _, n in section]


@pytest.mark.parametrize("package", ["map_builder_ros2", "octomap_msgs"])
def test_package_xml_is_valid(package):
    catkin_pkg_package = pytest.importorskip("catkin_pkg.package")
    manifest = catkin_pkg_package.parse_package(os.path.join(ROS2, package))
    manifest.validate()
    assert manifest.name == package
    assert manifest.get_build_type() == "ament_cmake"
    assert "rosidl_interface_packages" in [group.name for group in manifest.member_of_groups]
