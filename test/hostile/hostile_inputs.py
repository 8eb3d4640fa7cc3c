"""The hostile-input battery: files written to crash, hang or exhaust a model loader, or to make it
map something silently wrong, in every format map_builder reads (doc/robustness.md).

make_battery(folder) writes them (large ones are generated here, never committed) and returns the
cases. Each case says what a user must get: "refused" (a load error naming the model file, with
the given words), "loaded" (a legal if odd file that loads), or "either" (what matters is only that
the process is unharmed and the answer is one clear line). The runners are
test/python/test_hostile_battery.py (map_builder_cli) and test/rostest/test_hostile_battery.py (the
nodelet, many times in one nodelet manager).
"""
import base64
import gzip
import json
import os
import struct
import zlib
from dataclasses import dataclass, field
from typing import Dict, List


@dataclass
class Case:
    name: str
    klass: str  # crash, hang, memory, wrong map, message, format
    model: str  # the file given as map_model
    outcome: str = "refused"  # refused, loaded, either
    words: List[str] = field(default_factory=list)  # in the message besides the model's path (any case)
    params: Dict[str, object] = field(default_factory=dict)  # extra node parameters (model_pose, ...)
    env: Dict[str, str] = field(default_factory=dict)  # folders put first on these variables (PATH)
    cli_only: bool = False  # needs a changed environment, which a running manager cannot get


def _write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb" if isinstance(data, bytes) else "w") as f:
        f.write(data)
    return path


def _fifo(path):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    if not os.path.exists(path):
        os.mkfifo(path)
    return path


# ------------------------------------------------------------------------------------------ SDF

def _world(body, version="1.6"):
    return '<?xml version="1.0"?>\n<sdf version="%s"><world name="w">%s</world></sdf>\n' % (version, body)


def _box_model(name="box", pose="0 0 0.5 0 0 0", size="1 1 1"):
    return ('<model name="%s"><static>true</static><pose>%s</pose><link name="l"><collision name="c">'
            '<geometry><box><size>%s</size></box></geometry></collision></link></model>' % (name, pose, size))


def _geometry_model(geometry, name="m"):
    return ('<model name="%s"><static>true</static><link name="l"><collision name="c"><geometry>%s</geometry>'
            '</collision></link></model>' % (name, geometry))


def _model_dir(folder, name, body, config=None):
    """A model folder: model.config naming model.sdf, and model.sdf holding `body` inside <sdf>."""
    d = os.path.join(folder, name)
    _write(os.path.join(d, "model.config"), config if config is not None else
           '<?xml version="1.0"?><model><name>%s</name><version>1.0</version><sdf version="1.6">model.sdf</sdf>'
           '</model>\n' % name)
    _write(os.path.join(d, "model.sdf"), '<?xml version="1.0"?>\n<sdf version="1.6">%s</sdf>\n' % body)
    return d


def _png(width, height, rows=None):
    """An 8-bit grey PNG; `rows` (raw scanlines with their filter bytes) default to black pixels."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    raw = rows if rows is not None else b"".join(b"\0" + b"\0" * width for _ in range(min(height, 4)))
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


def _tiff_header(width, height):
    """A little-endian TIFF of one 8-bit strip whose tags declare width x height; the strip is 16 bytes."""
    entries = [(256, 4, 1, width), (257, 4, 1, height), (258, 3, 1, 8), (259, 3, 1, 1), (262, 3, 1, 1),
               (273, 4, 1, 8 + 2 + 12 * 9 + 4), (277, 3, 1, 1), (278, 4, 1, height), (279, 4, 1, 16)]
    ifd = struct.pack("<H", len(entries))
    for tag, kind, count, value in entries:
        ifd += struct.pack("<HHII", tag, kind, count, value) if kind == 4 else struct.pack("<HHIHH", tag, kind, count,
                                                                                          value, 0)
    return b"II*\0" + struct.pack("<I", 8) + ifd + struct.pack("<I", 0) + b"\0" * 16


def _sdf_cases(d):
    cases = []
    fifo = _fifo(os.path.join(d, "fifos", "pipe.sdf"))
    fifo_png = _fifo(os.path.join(d, "fifos", "pipe.png"))
    fifo_mesh = _fifo(os.path.join(d, "fifos", "pipe.dae"))

    def world(name, body, **kw):
        return Case(name=name, model=_write(os.path.join(d, name.replace(" ", "_") + ".world"), _world(body)), **kw)

    cases.append(world("include with an empty uri", "<include><uri></uri></include>" + _box_model(),
                       klass="crash", words=["uri"]))
    cases.append(world("include of a fifo", "<include><uri>file://%s</uri></include>" % fifo, klass="hang",
                       words=["not a regular file"]))
    cases.append(world("include of a device", "<include><uri>file:///dev/zero</uri></include>", klass="hang",
                       words=["not a regular file"]))
    fifo_config = os.path.join(d, "models", "fifo_config")
    os.makedirs(fifo_config, exist_ok=True)
    _fifo(os.path.join(fifo_config, "model.config"))
    cases.append(world("include of a model whose model.config is a fifo",
                       "<include><uri>file://%s</uri></include>" % fifo_config, klass="hang",
                       words=["model.config"]))
    garbage_config = _model_dir(os.path.join(d, "models"), "garbage_config", _box_model(),
                                config=bytes(range(256)) * 8)
    cases.append(world("include of a model whose model.config is garbage",
                       "<include><uri>file://%s</uri></include>" % garbage_config, klass="message",
                       outcome="either", words=["model.config"]))
    # 600 models, each including the next: sdformat would expand them all, nested.
    chain = os.path.join(d, "models", "chain")
    for i in range(600):
        nxt = "<include><uri>file://%s/c%d</uri></include>" % (chain, i + 1) if i < 599 else ""
        _model_dir(chain, "c%d" % i, '<model name="c%d"><static>true</static>%s<link name="l"><collision name="c">'
                   '<geometry><box><size>1 1 1</size></box></geometry></collision></link></model>' % (i, nxt))
    cases.append(world("600 nested includes", "<include><uri>file://%s/c0</uri></include>" % chain,
                       klass="memory", outcome="either"))
    cycle = os.path.join(d, "models", "cycle")
    _model_dir(cycle, "a", '<model name="a"><include><uri>file://%s/b</uri></include></model>' % cycle)
    _model_dir(cycle, "b", '<model name="b"><include><uri>file://%s/a</uri></include></model>' % cycle)
    cases.append(world("include cycle", "<include><uri>file://%s/a</uri></include>" % cycle, klass="hang",
                       outcome="either"))
    cases.append(world("8 MB pose value", _box_model(pose="0 " * (4 << 20)), klass="message", outcome="either",
                       words=["pose"]))
    cases.append(world("4 MB model name", _box_model(name="n" * (4 << 20)), klass="message", outcome="either"))
    cases.append(world("100 000 nested models", '<model name="m">' * 100000 + _box_model() + "</model>" * 100000,
                       klass="crash", outcome="either"))
    cases.append(world("XML nested a million deep", "<a>" * 1000000 + "</a>" * 1000000, klass="crash",
                       outcome="either"))
    cases.append(world("mesh uri of a fifo", _geometry_model("<mesh><uri>file://%s</uri></mesh>" % fifo_mesh)
                       + _box_model(name="floor"), klass="hang", outcome="loaded"))
    cases.append(world("mesh uri of a device", _geometry_model("<mesh><uri>file:///dev/urandom</uri></mesh>")
                       + _box_model(name="floor"), klass="hang", outcome="loaded"))
    cases.append(world("heightmap of a fifo", _geometry_model("<heightmap><uri>%s</uri><size>10 10 1</size>"
                                                              "</heightmap>" % fifo_png), klass="hang",
                       words=["not a regular file"]))
    big_png = _write(os.path.join(d, "images", "huge.png"), _png(32769, 32769))
    cases.append(world("heightmap PNG declaring 32769 squared pixels",
                       _geometry_model("<heightmap><uri>%s</uri><size>10 10 1</size></heightmap>" % big_png),
                       klass="memory", words=["32769"]))
    zero_png = _write(os.path.join(d, "images", "zero.png"), _png(0, 0, rows=b""))
    cases.append(world("heightmap PNG of 0 x 0 pixels",
                       _geometry_model("<heightmap><uri>%s</uri><size>10 10 1</size></heightmap>" % zero_png),
                       klass="format"))
    truncated_png = _write(os.path.join(d, "images", "truncated.png"), _png(129, 129)[:60])
    cases.append(world("truncated heightmap PNG",
                       _geometry_model("<heightmap><uri>%s</uri><size>10 10 1</size></heightmap>" % truncated_png),
                       klass="format"))
    huge_tif = _write(os.path.join(d, "images", "huge.tif"), _tiff_header(200000, 200000))
    cases.append(world("DEM declaring 200000 squared pixels",
                       _geometry_model("<heightmap><uri>%s</uri><size>10 10 1</size></heightmap>" % huge_tif),
                       klass="memory"))
    garbage_tif = _write(os.path.join(d, "images", "garbage.tif"), b"II*\0" + bytes(range(256)) * 4)
    cases.append(world("garbage DEM",
                       _geometry_model("<heightmap><uri>%s</uri><size>10 10 1</size></heightmap>" % garbage_tif),
                       klass="format"))
    cases.append(Case(name="garbage world", klass="format", model=_write(os.path.join(d, "garbage.world"),
                                                                        bytes(range(256)) * 16)))
    cases.append(Case(name="empty world", klass="format", model=_write(os.path.join(d, "empty.world"), b""),
                      words=["empty"]))
    # sdformat's own reading refuses a subnormal number (std::stod: out of range), as in Gazebo 11.
    cases.append(world("pose 4e-320", _box_model(pose="4e-320 0 0.5 0 0 0"), klass="message", outcome="either"))
    cases.append(world("box of 1e308 m", _box_model(size="1e308 1 1"), klass="wrong map", words=["1e9"]))
    cases.append(world("mesh scaled by 1e300", _geometry_model(
        "<mesh><uri>file://%s</uri><scale>1e300 1e300 1e300</scale></mesh>" % _write(
            os.path.join(d, "meshes", "tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")), klass="wrong map",
        words=["1e9"]))
    cases.append(world("4 MB attribute", _box_model().replace('<model name="box">', '<model name="box" x="%s">' %
                                                               ("y" * (4 << 20))), klass="message", outcome="either"))
    cases.append(Case(name="SDF version 99", klass="format", outcome="either",
                      model=_write(os.path.join(d, "version99.world"), _world(_box_model(), version="99"))))
    cases.append(world("world of 100 boxes", "".join(_box_model(name="b%d" % i, pose="%d 0 0 0 0 0" % i)
                                                      for i in range(100)), klass="memory", outcome="loaded"))
    self_world = os.path.join(d, "includes_itself.world")
    _write(self_world, _world("<include><uri>file://%s</uri></include>" % self_world + _box_model()))
    cases.append(Case(name="world including itself", klass="hang", model=self_world, outcome="either"))
    return cases


# ------------------------------------------------------------------------------------------ meshes

def _collada(body, library_nodes="", unit="1"):
    return ('<?xml version="1.0"?>\n<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">'
            '<asset><unit meter="%s"/><up_axis>Z_UP</up_axis></asset>%s%s'
            '<scene><instance_visual_scene url="#s"/></scene></COLLADA>\n' % (unit, library_nodes, body))


def _collada_triangle(p="0 1 2", positions="0 0 0 1 0 0 0 1 0", count=None, unit="1"):
    n = len(positions.split())
    return _collada(
        '<library_geometries><geometry id="g"><mesh><source id="p"><float_array id="pa" count="%s">%s</float_array>'
        '<technique_common><accessor source="#pa" count="%d" stride="3"><param name="X" type="float"/>'
        '<param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>'
        '<vertices id="v"><input semantic="POSITION" source="#p"/></vertices><triangles count="1">'
        '<input semantic="VERTEX" source="#v" offset="0"/><p>%s</p></triangles></mesh></geometry>'
        '</library_geometries><library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/>'
        '</node></visual_scene></library_visual_scenes>' % (count if count is not None else n, positions, n // 3, p),
        unit=unit)


def _glb(json_chunk_length=None, bin_length=None, total=None):
    doc = json.dumps({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 36}]}).encode()
    doc += b" " * (-len(doc) % 4)
    body = struct.pack("<II", json_chunk_length if json_chunk_length is not None else len(doc), 0x4E4F534A) + doc
    body += struct.pack("<II", bin_length if bin_length is not None else 36, 0x004E4942) + b"\0" * 36
    return b"glTF" + struct.pack("<II", 2, total if total is not None else 12 + len(body)) + body


def _gltf(uri, count=3, byte_length=36):
    return json.dumps({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"uri": uri, "byteLength": byte_length}],
        "bufferViews": [{"buffer": 0, "byteLength": byte_length}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}]})


def _mesh_cases(d):
    cases = []

    def mesh(name, ext, data, **kw):
        return Case(name=name, model=_write(os.path.join(d, "meshes", name.replace(" ", "_") + ext), data), **kw)

    cases.append(mesh("ASCII PLY claiming 2e9 vertices", ".ply",
                      "ply\nformat ascii 1.0\nelement vertex 2000000000\nproperty float x\nproperty float y\n"
                      "property float z\nend_header\n0 0 0\n", klass="memory"))
    cases.append(mesh("binary PLY claiming 2e9 vertices", ".ply",
                      b"ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\n"
                      b"property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                      b"end_header\n" + b"\0" * 36, klass="memory"))
    cases.append(mesh("PLY face of an index beyond its vertices", ".ply",
                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                      "3 0 1 2000000000\n", klass="wrong map", outcome="either"))
    cases.append(mesh("binary STL claiming 1e9 triangles", ".stl",
                      b"x" * 80 + struct.pack("<I", 1000000000) + b"\0" * 50, klass="memory"))
    cases.append(mesh("ASCII STL of NaN vertices", ".stl",
                      "solid s\nfacet normal 0 0 1\nouter loop\nvertex nan nan nan\nvertex 1 0 0\nvertex 0 1 0\n"
                      "endloop\nendfacet\nendsolid s\n", klass="wrong map", outcome="either"))
    cases.append(mesh("GLB claiming a 4 GiB chunk", ".glb", _glb(json_chunk_length=0xFFFFFFF0), klass="memory"))
    cases.append(mesh("GLB longer by its header than its file", ".glb", _glb(total=1 << 31), klass="memory"))
    cases.append(mesh("glTF whose buffer is a device", ".gltf", _gltf("file:///dev/zero"), klass="hang"))
    fifo_bin = _fifo(os.path.join(d, "fifos", "pipe.bin"))
    cases.append(mesh("glTF whose buffer is a fifo", ".gltf", _gltf(fifo_bin), klass="hang"))
    cases.append(mesh("glTF accessor of 2e9 vertices on 36 bytes", ".gltf",
                      _gltf("data:application/octet-stream;base64," + base64.b64encode(b"\0" * 36).decode(),
                            count=2000000000), klass="memory"))
    cases.append(mesh("glTF buffer of bad base64", ".gltf",
                      _gltf("data:application/octet-stream;base64,!!!!"), klass="format"))
    cases.append(mesh("COLLADA node instancing itself", ".dae", _collada(
        '<library_visual_scenes><visual_scene id="s"><instance_node url="#a"/></visual_scene>'
        '</library_visual_scenes>', library_nodes='<library_nodes><node id="a"><instance_node url="#a"/></node>'
                                                  '</library_nodes>'), klass="crash"))
    cases.append(mesh("COLLADA nodes instancing each other", ".dae", _collada(
        '<library_visual_scenes><visual_scene id="s"><node id="r"><instance_node url="#a"/></node></visual_scene>'
        '</library_visual_scenes>',
        library_nodes='<library_nodes><node id="a"><instance_node url="#b"/></node><node id="b">'
                      '<instance_node url="#a"/></node></library_nodes>'), klass="crash"))
    cases.append(mesh("COLLADA of empty nodes only", ".dae", _collada(
        '<library_visual_scenes><visual_scene id="s">' + "".join('<node id="n%d"><node id="m%d"/></node>' % (i, i)
                                                                  for i in range(20)) +
        '</visual_scene></library_visual_scenes>'), klass="wrong map", words=["no geometry"]))
    cases.append(mesh("COLLADA negative index", ".dae", _collada_triangle(p="0 1 -1"), klass="wrong map"))
    cases.append(mesh("COLLADA index beyond its vertices", ".dae", _collada_triangle(p="0 1 7"), klass="wrong map"))
    cases.append(mesh("COLLADA float_array claiming 2e9 values", ".dae", _collada_triangle(count=2000000000),
                      klass="memory", outcome="either"))
    cases.append(mesh("COLLADA unit of 1e300 m", ".dae", _collada_triangle(unit="1e300"), klass="wrong map",
                      words=["finite"]))
    deep = "".join('<node id="d%d">' % i for i in range(100000)) + "</node>" * 100000
    cases.append(mesh("COLLADA nodes nested 100000 deep", ".dae", _collada(
        '<library_visual_scenes><visual_scene id="s">%s</visual_scene></library_visual_scenes>' % deep),
        klass="crash", outcome="either"))
    cases.append(mesh("OBJ face index 1e9", ".obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 1000000000\n",
                      klass="wrong map"))
    cases.append(mesh("OBJ negative index before the first vertex", ".obj",
                      "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9\n", klass="wrong map"))
    cases.append(mesh("OBJ polygon of 300000 vertices", ".obj",
                      "".join("v %d %d 0\n" % (i % 1000, i // 1000) for i in range(300000)) +
                      "f " + " ".join(str(i + 1) for i in range(300000)) + "\n", klass="memory", outcome="either"))
    fifo_mtl = _fifo(os.path.join(d, "meshes", "pipe.mtl"))
    cases.append(mesh("OBJ whose mtllib is a fifo", ".obj",
                      "mtllib %s\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n" % os.path.basename(fifo_mtl), klass="hang",
                      outcome="either"))
    cases.append(mesh("OBJ vertex of 1e400", ".obj", "v 1e400 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
                      klass="wrong map", words=["finite"]))
    cases.append(mesh("binary noise as OBJ", ".obj", bytes((i * 73 + 11) % 256 for i in range(8192)),
                      klass="format", outcome="either"))
    cases.append(mesh("truncated 3DS", ".3ds", b"\x4d\x4d\xff\xff\xff\x7f" + b"\0" * 10, klass="format"))
    cases.append(mesh("garbage FBX", ".fbx", b"Kaydara FBX Binary  \0\x1a\0" + b"\xff" * 64, klass="format"))
    cases.append(mesh("empty COLLADA", ".dae", b"", klass="format", words=["empty"]))
    cases.append(mesh("COLLADA of a billion laughs", ".dae",
                      '<?xml version="1.0"?>\n<!DOCTYPE l [<!ENTITY a "aaaaaaaaaa">' +
                      "".join('<!ENTITY %s "%s">' % (chr(98 + i), ("&%s;" % chr(97 + i)) * 10) for i in range(8)) +
                      ']>\n<COLLADA version="1.4.1"><asset><unit meter="1"/></asset>&i;</COLLADA>\n',
                      klass="memory", outcome="either"))
    return cases


# ------------------------------------------------------------------------------------------ VRML

def _vrml_cases(d):
    cases = []

    def wrl(name, text, **kw):
        return Case(name=name, model=_write(os.path.join(d, "vrml", name.replace(" ", "_") + ".wrl"),
                                            "#VRML V2.0 utf8\n" + text), **kw)

    cases.append(wrl("Transforms nested 100000 deep", "Transform { children [ " * 100000 +
                     "Shape { geometry Box { } }" + " ] }" * 100000, klass="crash", outcome="either"))
    cases.append(wrl("PROTO instancing itself", "PROTO P [ ] { Group { children [ P { } ] } }\nP { }\n",
                     klass="crash", outcome="either"))
    ifs = ("Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } coordIndex [ %s ] } }"
           "\nShape { geometry Box { } }\n")
    cases.append(wrl("IndexedFaceSet index 1e9", ifs % "0 1 1000000000 -1", klass="wrong map", outcome="either"))
    cases.append(wrl("IndexedFaceSet index -5", ifs % "0 1 -5 -1", klass="wrong map", outcome="either"))
    fifo = _fifo(os.path.join(d, "vrml", "pipe.wrl"))
    cases.append(wrl("Inline of a fifo", 'Inline { url "%s" }\nShape { geometry Box { } }\n' % os.path.basename(fifo),
                     klass="hang", outcome="either"))
    cases.append(wrl("Inline of a device", 'Inline { url "/dev/zero" }\nShape { geometry Box { } }\n', klass="hang",
                     outcome="either"))
    cases.append(Case(name="VRML gzip of garbage", klass="format",
                      model=_write(os.path.join(d, "vrml", "garbage.wrl.gz"), b"\x1f\x8b\x08\0" + b"\xff" * 64)))
    bomb = os.path.join(d, "vrml", "bomb.wrl.gz")
    if not os.path.exists(bomb):
        with gzip.open(bomb, "wb", compresslevel=9) as f:
            f.write(b"#VRML V2.0 utf8\n")
            block = b" " * (1 << 20)
            for _ in range(1536):
                f.write(block)
            f.write(b"Shape { geometry Box { } }\n")
    cases.append(Case(name="VRML gzip bomb of 1.5 GB", klass="memory", model=bomb, outcome="either"))
    cases.append(wrl("ElevationGrid declaring 1e5 squared heights", "Shape { geometry ElevationGrid { xDimension 100000 "
                     "zDimension 100000 xSpacing 1 zSpacing 1 height [ 0 0 0 0 ] } }\n", klass="memory",
                     outcome="either"))
    # Coin3D reads VRML's SFFloat as a float: 1e300 does not fit (a radius of 0 comes out).
    cases.append(wrl("Cylinder of radius 1e300", "Shape { geometry Cylinder { radius 1e300 height 1 } }\n",
                     klass="wrong map", outcome="either"))
    cases.append(wrl("Inline of itself", 'Inline { url "Inline_of_itself.wrl" }\nShape { geometry Box { } }\n',
                     klass="hang", words=["cycle"]))
    return cases


# ------------------------------------------------------------------------------------------ URDF

def _urdf_cases(d):
    cases = []

    def urdf(name, text, **kw):
        return Case(name=name, model=_write(os.path.join(d, "urdf", name.replace(" ", "_") + ".urdf"), text), **kw)

    def link(name, geometry='<box size="1 1 1"/>'):
        return '<link name="%s"><collision><geometry>%s</geometry></collision></link>' % (name, geometry)

    def joint(name, parent, child):
        return ('<joint name="%s" type="fixed"><parent link="%s"/><child link="%s"/><origin xyz="0.01 0 0"/></joint>'
                % (name, parent, child))

    chain = "".join(link("l%d" % i, '<box size="0.01 0.01 0.01"/>') for i in range(20000))
    chain += "".join(joint("j%d" % i, "l%d" % i, "l%d" % (i + 1)) for i in range(19999))
    cases.append(urdf("chain of 20000 links", '<robot name="r">%s</robot>' % chain, klass="crash", outcome="either"))
    cases.append(urdf("joint loop", '<robot name="r">%s%s%s%s</robot>' % (
        link("a"), link("b"), joint("ab", "a", "b"), joint("ba", "b", "a")), klass="format"))
    cases.append(urdf("two roots", '<robot name="r">%s%s</robot>' % (link("a"), link("b")), klass="format"))
    cases.append(urdf("mesh of a device", '<robot name="r">%s</robot>' % link(
        "a", '<mesh filename="file:///dev/zero"/>'), klass="hang", outcome="either"))
    cases.append(urdf("mesh of a missing package", '<robot name="r">%s%s%s</robot>' % (
        link("a", '<mesh filename="package://no_such_package_anywhere/m.dae"/>'), link("b"), joint("ab", "a", "b")),
        klass="format", outcome="either"))
    cases.append(Case(name="garbage URDF", klass="format",
                      model=_write(os.path.join(d, "urdf", "garbage.urdf"), bytes(range(256)) * 8)))
    cases.append(urdf("URDF box of 1e308 m", '<robot name="r">%s</robot>' % link("a", '<box size="1e308 1 1"/>'),
                      klass="wrong map", words=["1e9"]))
    # A xacro command that leaves a child holding its output open, and one whose output never ends.
    bin_dir = os.path.join(d, "fake_xacro")
    _write(os.path.join(bin_dir, "holding", "xacro"), "#!/bin/sh\nsleep 600 &\necho '<robot name=\"r\"/>'\n")
    _write(os.path.join(bin_dir, "endless", "xacro"), "#!/bin/sh\nexec yes '<!-- -->'\n")
    for sub in ("holding", "endless"):
        os.chmod(os.path.join(bin_dir, sub, "xacro"), 0o755)
    xacro = _write(os.path.join(d, "urdf", "cell.urdf.xacro"), '<robot name="r" xmlns:xacro="x">%s</robot>' % link("a"))
    cases.append(Case(name="xacro whose child holds its output", klass="hang", model=xacro, cli_only=True,
                      env={"PATH": os.path.join(bin_dir, "holding")}, outcome="either"))
    cases.append(Case(name="xacro output without end", klass="memory", model=xacro, cli_only=True,
                      env={"PATH": os.path.join(bin_dir, "endless")}, outcome="either"))
    return cases


def make_battery(folder):
    """Writes every hostile input below `folder` and returns the cases (at least 60)."""
    cases = _sdf_cases(os.path.join(folder, "sdf")) + _mesh_cases(os.path.join(folder, "mesh")) + \
        _vrml_cases(os.path.join(folder, "vrml")) + _urdf_cases(os.path.join(folder, "urdf"))
    names = [c.name for c in cases]
    assert len(names) == len(set(names)), "two cases of one name"
    return cases
