#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets into test/fuzz/corpus/ (run it again after a change).

archive/: .map files laid out by hand from the byte table of doc/contract.md section 5, valid ones and one of
each rejection. model/: a selector byte (0 .wrl, 1 .obj, 2 .stl, 3 .dae, as fuzz_targets.h maps
it) followed by a small model file of that format exercising the parser's features.
"""
import math
import os
import shutil
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def archive(name=b"model", date=(2024, 3, 5, 14, 7, 9), grid=(1.0, -2.0, 0.1, 0.25), counts=(2, 2, 1, 1),
            values=None, extra=b""):
    cells = counts[0] * counts[1] * (counts[2] + counts[3])
    if values is None:
        values = [(i % 5) / 4.0 for i in range(cells)]
    return (name + b"\0" + struct.pack("<6H", *date) + struct.pack("<4d", *grid) + struct.pack("<4H", *counts) +
            struct.pack("<%dd" % len(values), *values) + extra)


def archives():
    good = archive()
    yield "valid_2x2x2", good
    yield "valid_single_cell", archive(name=b"a", counts=(1, 1, 1, 0), values=[1.0])
    yield "valid_lo_only", archive(name=b"EnvSample-1.x_y", counts=(3, 1, 0, 2), values=[0.0, 0.5, 1.0, 0.25, 0.75, 1.0])
    yield "valid_leap_day", archive(date=(2024, 2, 29, 23, 59, 60), grid=(-0.463, -0.463, 0.037, 0.1))
    yield "valid_empty_name", archive(name=b"")
    yield "valid_negative_zero", archive(counts=(1, 1, 1, 0), values=[-0.0])
    yield "valid_long_name", archive(name=b"n" * 255, counts=(1, 1, 1, 0), values=[0.5])
    yield "bad_empty", b""
    yield "bad_name_unterminated", b"x" * 300
    yield "bad_header_short", good[:20]
    yield "bad_month_13", archive(date=(2024, 13, 1, 0, 0, 0))
    yield "bad_feb_30", archive(date=(2023, 2, 29, 0, 0, 0))
    yield "bad_grid_size_zero", archive(grid=(0.0, 0.0, 0.0, 0.0))
    yield "bad_grid_size_nan", archive(grid=(0.0, 0.0, 0.0, math.nan))
    yield "bad_origin_inf", archive(grid=(math.inf, 0.0, 0.0, 0.25))
    yield "bad_count_over_int16", archive(counts=(40000, 1, 1, 0), values=[])
    yield "bad_nz_zero", archive(counts=(2, 2, 0, 0), values=[])
    yield "bad_key_range", archive(grid=(1e6, 0.0, 0.0, 0.01))
    yield "bad_length_short", good[:-1]
    yield "bad_length_long", good + b"\0"
    yield "bad_probability_nan", archive(values=[0.5] * 7 + [math.nan])
    yield "bad_probability_above_one", archive(values=[1.0000000000000002] + [0.5] * 7)
    yield "bad_probability_negative", archive(values=[0.5, -1e-300] + [0.5] * 6)


VRML_PRIMITIVES = b"""#VRML V2.0 utf8
Shape { geometry Box { size 1 2 3 } }
Transform { translation 2 0 0 children Shape { geometry Cylinder { radius 0.5 height 2 } } }
Transform { translation 4 0 0 rotation 0 0 1 0.5 scale 1 2 1 children Shape { geometry Sphere { radius 0.5 } } }
Transform { translation 6 0 0 center 1 0 0 scaleOrientation 0 1 0 0.3 children Shape { geometry Cone { bottomRadius 0.5 height 1 } } }
Transform { translation 8 0 0 children Shape { geometry ElevationGrid { xDimension 3 zDimension 2 xSpacing 0.5 zSpacing 0.5 height [ 0 1 0 0 0 1 ] } } }
Transform { translation 10 0 0 children Shape { geometry Extrusion { crossSection [ -0.5 -0.5, 0.5 -0.5, 0.5 0.5, -0.5 0.5, -0.5 -0.5 ] spine [ 0 0 0, 0 1 0 ] } } }
"""

VRML_FACESET = b"""#VRML V2.0 utf8
DEF PART Transform {
  children [
    Shape {
      geometry IndexedFaceSet {
        coord DEF C Coordinate { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0, 0 0 1 ] }
        coordIndex [ 0 1 2 3 -1, 0 1 4 -1, 1 2 4 -1 ]
        solid FALSE
      }
    }
  ]
}
Transform { translation 0 0 5 children USE PART }
Group { children [ Shape { geometry IndexedFaceSet { coord USE C coordIndex [ 2 3 4 ] } } ] }
"""

VRML_PROTO = b"""#VRML V2.0 utf8
PROTO Post [ field SFVec3f where 0 0 0 field SFFloat h 1 ] {
  Transform { translation IS where children Shape { geometry Box { size 0.1 0.1 1 } } }
}
Post { where 1 0 0 }
Post { where 2 0 0 h 3 }
Inline { url "missing_child.wrl" }
"""

VRML_POINTS = b"""#VRML V2.0 utf8
Shape { geometry PointSet { coord Coordinate { point [ 0 0 0, 1 1 1 ] } } }
Shape { geometry IndexedLineSet { coord Coordinate { point [ 0 0 0, 1 1 1 ] } coordIndex [ 0 1 ] } }
Viewpoint { position 0 0 10 }
"""

OBJ_CUBE = b"""# cube as quads, with normals and texture coordinates
o cube
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
vt 0 0
vn 0 0 1
f 1/1/1 4/1/1 3/1/1 2/1/1
f 5 6 7 8
f 1//1 2//1 6//1 5//1
f -7 -6 -2 -3
f 3 4 8 7
g side
usemtl none
f 4 1 5 8
"""

OBJ_TRIANGLE = b"v 0 0 0\nv 1e3 0 0\nv 0 1e-3 2\nf 1 2 3\nl 1 2\np 3\n"

STL_ASCII = b"""solid two
  facet normal 0 0 1
    outer loop
      vertex 0 0 0
      vertex 1 0 0
      vertex 0 1 0
    endloop
  endfacet
  facet normal 0 0 -1
    outer loop
      vertex 0 0 1
      vertex 0 1 1
      vertex 1 0 1
    endloop
  endfacet
endsolid two
"""


def stl_binary():
    triangles = [((0, 0, 1), (0, 0, 0), (1, 0, 0), (0, 1, 0)), ((0, 0, 1), (0, 0, 2), (2, 0, 2), (0, 2, 2))]
    out = b"binary stl".ljust(80, b" ") + struct.pack("<I", len(triangles))
    for t in triangles:
        out += struct.pack("<12f", *[c for v in t for c in v]) + b"\0\0"
    return out


DAE_Z_UP = b"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="tri" name="tri">
      <mesh>
        <source id="tri-positions">
          <float_array id="tri-positions-array" count="12">0 0 0 1 0 0 0 1 0 0 0 1</float_array>
          <technique_common>
            <accessor source="#tri-positions-array" count="4" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="tri-vertices"><input semantic="POSITION" source="#tri-positions"/></vertices>
        <triangles count="2"><input semantic="VERTEX" source="#tri-vertices" offset="0"/><p>0 1 2 0 1 3</p></triangles>
        <polylist count="1"><input semantic="VERTEX" source="#tri-vertices" offset="0"/><vcount>4</vcount><p>0 1 2 3</p></polylist>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene">
      <node id="a"><translate>1 2 3</translate><rotate>0 0 1 90</rotate><scale>2 2 2</scale>
        <instance_geometry url="#tri"/>
        <node id="b"><matrix>1 0 0 5 0 1 0 0 0 0 1 0 0 0 0 1</matrix><instance_geometry url="#tri"/></node>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"""


def models():
    yield "wrl_primitives", b"\0" + VRML_PRIMITIVES
    yield "wrl_faceset_def_use", b"\0" + VRML_FACESET
    yield "wrl_proto_inline", b"\0" + VRML_PROTO
    yield "wrl_points_only", b"\0" + VRML_POINTS
    yield "wrl_truncated", b"\0" + VRML_FACESET[: len(VRML_FACESET) // 2]
    yield "wrl_no_header", b"\0Shape { geometry Box { } }\n"
    yield "obj_cube", b"\1" + OBJ_CUBE
    yield "obj_triangle_line_point", b"\1" + OBJ_TRIANGLE
    yield "obj_huge", b"\1v 1e30 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n"
    yield "obj_bad_index", b"\1v 0 0 0\nv 1 0 0\nf 1 2 7\n"
    yield "stl_ascii", b"\2" + STL_ASCII
    yield "stl_binary", b"\2" + stl_binary()
    yield "stl_binary_short", b"\2" + stl_binary()[:100]
    yield "dae_z_up", b"\3" + DAE_Z_UP
    yield "dae_truncated", b"\3" + DAE_Z_UP[:400]


def write(folder, items):
    shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(folder)
    for name, data in items:
        with open(os.path.join(folder, name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    write(os.path.join(HERE, "corpus", "archive"), archives())
    write(os.path.join(HERE, "corpus", "model"), models())
