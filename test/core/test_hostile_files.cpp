// Files that are no files, and files that lie about their sizes. A FIFO, a socket or a device named
// where a model, an included SDF file, a model.config, a mesh or a heightmap is expected is refused
// by type before anything opens it (opening a FIFO blocks until a writer comes); an <include> with
// an empty <uri> is refused with its line (sdformat 12 throws std::logic_error on it). A mesh or
// heightmap whose header declares more than its bytes hold (PLY, STL, GLB, COLLADA, PNG) is refused
// with the declared count and the file's length before assimp or FreeImage allocates for it, and a
// COLLADA node graph that never ends before assimp recurses into it. Each load runs in a child
// process with a time limit and an address-space limit of 1 GiB above what the test process
// already maps, so a regression fails the test (as "hung", a signal, or "ran out of memory")
// instead of hanging the suite or swapping the machine. Generated SDF and URDF files beyond the
// bounds of doc/gazebo_worlds.md ("Limits") -- include chains, cycles and fan-outs, megabyte
// values, huge files, deep nesting, URDF link chains -- are refused with the file, the place and
// the bound, before a parser reads them, and no message quotes a value whole.

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <new>
#include <stdexcept>
#include <string>

#include "loaders/internal/loaders_internal.h"
#include "map_builder/loaders/load_worker.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "png_test_image.h"
#include "sdf_test_helpers.h"
#include "test_helpers.h"

namespace map_builder::core::test
{
namespace
{
/// The address space the child may add to what it already maps (so that sanitizer builds, which
/// map terabytes of shadow memory up front, keep working).
constexpr std::uint64_t CHILD_ADDRESS_SPACE = std::uint64_t(1) << 30;

/// Bytes of address space this process maps now (/proc/self/statm, first field, in pages).
std::uint64_t mappedBytes()
{
  std::ifstream statm("/proc/self/statm");
  std::uint64_t pages = 0;
  statm >> pages;
  return pages * std::uint64_t(sysconf(_SC_PAGESIZE));
}

/// What loading `path` ends with: "loaded <N> triangles: <warnings joined>" (`describe`'s text of
/// the model instead of "<N> triangles", when given) or "error: <message>",
/// "hung" when it takes over 20 s (the child is killed), or "killed by signal <N>". The child may
/// map `headroom` bytes more than the parent, so an allocation sized by a lying header fails there
/// (std::bad_alloc) instead of taking the machine's memory.
std::string loadInChild(const std::string& path, std::uint64_t headroom = CHILD_ADDRESS_SPACE,
                        const std::function<std::string(const LoadedModel&)>& describe = {})
{
  int fds[2];
  if (pipe(fds) != 0)
    return "pipe failed";
  const std::uint64_t limit = mappedBytes() + headroom;
  const pid_t child = fork();
  if (child == 0)
  {
    close(fds[0]);
    const rlimit address_space{ rlim_t(limit), rlim_t(limit) };
    setrlimit(RLIMIT_AS, &address_space);
    std::string outcome;
    try
    {
      const LoadedModel model = loadModel(path);
      outcome = "loaded " + (describe ? describe(model) : std::to_string(model.mesh.size()) + " triangles") + ":";
      for (const std::string& warning : model.warnings)
        outcome += " " + warning;
    }
    catch (const std::exception& e)
    {
      outcome = std::string("error: ") + e.what();
    }
    const ssize_t ignored = write(fds[1], outcome.data(), outcome.size());
    (void)ignored;
    _exit(0);
  }
  close(fds[1]);
  std::string outcome;
  pollfd readable{ fds[0], POLLIN, 0 };
  char buffer[4096];
  for (;;)
  {
    if (poll(&readable, 1, 20000) <= 0)
    {
      kill(child, SIGKILL);
      outcome = "hung";
      break;
    }
    const ssize_t n = read(fds[0], buffer, sizeof(buffer));
    if (n <= 0)
      break;
    outcome.append(buffer, std::size_t(n));
  }
  close(fds[0]);
  int status = 0;
  waitpid(child, &status, 0);
  if (outcome.empty() && WIFSIGNALED(status))
    return "killed by signal " + std::to_string(WTERMSIG(status));
  return outcome;
}

/// The triangle count and the x extent of a loaded model, as "<n> triangles x [lo, hi]".
std::string trianglesAndX(const LoadedModel& model)
{
  const Eigen::AlignedBox3d box = model.mesh.bounds();
  return std::to_string(model.mesh.size()) + " triangles x [" + std::to_string(box.min().x()) + ", " +
         std::to_string(box.max().x()) + "]";
}

/// A static model of one 1 m box, with `inside` in the model.
std::string boxModelWith(const std::string& name, const std::string& inside)
{
  return "<model name=\"" + name +
         "\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry><box><size>1 1 "
         "1</size></box></geometry></collision></link>" +
         inside + "</model>";
}

/// A chain of `links` URDF links, each 1 m along x from its parent, each with a 0.5 m box.
std::string urdfChain(std::size_t links)
{
  std::string text = "<?xml version=\"1.0\"?>\n<robot name=\"snake\">\n";
  for (std::size_t i = 0; i < links; ++i)
  {
    text += "<link name=\"l" + std::to_string(i) +
            "\"><collision><geometry><box size=\"0.5 0.5 0.5\"/></geometry></collision></link>\n";
    if (i > 0)
      text += "<joint name=\"j" + std::to_string(i) + "\" type=\"fixed\"><parent link=\"l" + std::to_string(i - 1) +
              "\"/><child link=\"l" + std::to_string(i) + "\"/><origin xyz=\"1 0 0\"/></joint>\n";
  }
  return text + "</robot>\n";
}

class HostileFiles : public SdfFiles
{
protected:
  /// An SDF file of one model (`inside` added to it).
  std::string writeModel(const std::string& name, const std::string& inside)
  {
    return write(name + ".sdf",
                 "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">" + boxModelWith(name, inside) + "</sdf>\n");
  }
  std::string include(const std::string& uri, const std::string& name)
  {
    return "<include><uri>" + uri + "</uri><name>" + name + "</name></include>";
  }

  std::string fifo(const std::string& name)
  {
    const std::string path = dir_ + "/" + name;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    EXPECT_EQ(mkfifo(path.c_str(), 0600), 0) << path;
    return path;
  }
};

TEST_F(HostileFiles, AFifoAsTheModelIsRefusedByType)
{
  const std::string path = fifo("world.world");
  const std::string outcome = loadInChild(path);
  EXPECT_NE(outcome.find("error: Cannot load model \"" + path + "\": it is a FIFO"), std::string::npos) << outcome;
}

TEST_F(HostileFiles, AnIncludedFifoIsRefusedNamingTheInclude)
{
  fifo("pipe.sdf");
  const std::string world = writeWorld("w.world", "<include><uri>pipe.sdf</uri></include>");
  const std::string outcome = loadInChild(world);
  EXPECT_NE(outcome.find("line 4: <include> uri 'pipe.sdf' names " + dir_ + "/pipe.sdf: it is a FIFO"),
            std::string::npos)
      << outcome;
}

TEST_F(HostileFiles, AFifoModelConfigIsRefused)
{
  fifo("models/trap/model.config");
  const ScopedEnv models("GAZEBO_MODEL_PATH", dir_ + "/models");
  const std::string world = writeWorld("w.world", "<include><uri>model://trap</uri></include>");
  const std::string outcome = loadInChild(world);
  EXPECT_NE(outcome.find("whose model.config is a FIFO"), std::string::npos) << outcome;
}

TEST_F(HostileFiles, AFifoMeshIsLeftOutWithAWarning)
{
  fifo("meshes/pipe.obj");
  const std::string world = writeWorld(
      "w.world", boxModel("floor", "0 0 0 0 0 0", "4 4 0.1") +
                     "<model name=\"m\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry><mesh>"
                     "<uri>meshes/pipe.obj</uri></mesh></geometry></collision></link></model>");
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome.rfind("loaded ", 0), 0u) << outcome;
  EXPECT_NE(outcome.find("mesh uri 'meshes/pipe.obj' cannot be read"), std::string::npos) << outcome;
  EXPECT_NE(outcome.find("it is a FIFO"), std::string::npos) << outcome;
}

TEST_F(HostileFiles, AFifoHeightmapIsRefused)
{
  fifo("terrain.png");
  const std::string world =
      writeWorld("w.world",
                 "<model name=\"t\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry><heightmap>"
                 "<uri>terrain.png</uri><size>10 10 2</size></heightmap></geometry></collision></link></model>");
  const std::string outcome = loadInChild(world);
  EXPECT_NE(outcome.find("it is a FIFO"), std::string::npos) << outcome;
  // Named in its world, as every other heightmap fault is.
  EXPECT_NE(outcome.find("Cannot load model \"" + world + "\": model 't' link 'l' collision 'c': heightmap uri"),
            std::string::npos)
      << outcome;
  EXPECT_EQ(outcome.find("hung"), std::string::npos);
}

TEST_F(HostileFiles, AMaterialLibraryThatIsAFifoIsNotRead)
{
  // An OBJ's mtllib is opened by assimp itself: a FIFO there is a library it cannot open (a
  // warning in its log), and the triangle loads as with a missing one.
  fifo("pipe.mtl");
  const std::string obj = dir_ + "/tri.obj";
  std::ofstream(obj) << "mtllib pipe.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const std::string outcome = loadInChild(obj);
  EXPECT_EQ(outcome.rfind("loaded 1 triangles:", 0), 0u) << outcome;
}

TEST_F(HostileFiles, AnEmptyIncludeUriIsRefusedWithItsLine)
{
  const std::string world =
      writeWorld("w.world", boxModel("floor", "0 0 0 0 0 0", "4 4 0.1") + "<include>\n<uri></uri>\n</include>");
  const std::string outcome = loadInChild(world);
  EXPECT_NE(outcome.find("error: Cannot load model \"" + world + "\": line 5: <include> has an empty <uri>"),
            std::string::npos)
      << outcome;
}

TEST_F(HostileFiles, ADeviceIsRefusedByType)
{
  const std::string outcome = loadInChild("/dev/zero");
  EXPECT_NE(outcome.find("error: Cannot load model \"/dev/zero\": it is a device"), std::string::npos) << outcome;
}

// Meshes and images whose headers declare more than their bytes hold.

std::string littleEndian32(std::uint32_t value)
{
  std::string out;
  for (int b = 0; b < 4; ++b)
    out += char((value >> (8 * b)) & 0xff);
  return out;
}

std::string littleEndianFloat(float value)
{
  std::uint32_t bits;
  std::memcpy(&bits, &value, 4);
  return littleEndian32(bits);
}

/// `triangles` binary STL facets (normal, three vertices, attribute): facet k is (k,0,0) (k+1,0,0) (k,1,0).
std::string stlFacets(int triangles)
{
  std::string out;
  for (int k = 0; k < triangles; ++k)
  {
    for (float v : { 0.f, 0.f, 1.f, float(k), 0.f, 0.f, float(k + 1), 0.f, 0.f, float(k), 1.f, 0.f })
      out += littleEndianFloat(v);
    out += std::string(2, '\0');
  }
  return out;
}

/// The slots of a one-triangle COLLADA document that a test fills with a lie.
struct Dae
{
  std::string array = R"(<float_array id="tri-array" count="9">0 0 0 1 0 0 0 1 0</float_array>)";
  std::string accessor = R"(<accessor source="#tri-array" count="3" stride="3">)";
  std::string triangles = R"(<triangles count="1">)";
  std::string indices = "<p>0 1 2</p>";
  std::string library_nodes;
  std::string nodes = R"(<node id="tri-node" name="tri"><instance_geometry url="#tri"/></node>)";
  bool geometry = true;
};

std::string daeDocument(const Dae& d)
{
  const std::string geometry =
      R"(<library_geometries><geometry id="tri"><mesh><source id="tri-positions">)" + d.array + "<technique_common>" +
      d.accessor +
      R"(<param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor>
      </technique_common></source><vertices id="tri-vertices"><input semantic="POSITION" source="#tri-positions"/></vertices>
      )" +
      d.triangles + R"(<input semantic="VERTEX" source="#tri-vertices" offset="0"/>)" + d.indices +
      "</triangles></mesh></geometry></library_geometries>\n";
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  )" + (d.geometry ? geometry : std::string()) +
         (d.library_nodes.empty() ? std::string() : "<library_nodes>" + d.library_nodes + "</library_nodes>\n") +
         R"(<library_visual_scenes><visual_scene id="scene">)" + d.nodes + R"(</visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)";
}

class HostileMeshes : public HostileFiles
{
protected:
  /// `outcome` is the refusal of `path` and holds each of `fragments`.
  static void expectRefused(const std::string& outcome, const std::string& path,
                            std::initializer_list<std::string> fragments)
  {
    EXPECT_EQ(outcome.rfind("error: Cannot load model \"" + path + "\": ", 0), 0u) << outcome;
    for (const std::string& fragment : fragments)
      EXPECT_NE(outcome.find(fragment), std::string::npos) << "'" << fragment << "' not in: " << outcome;
    EXPECT_EQ(outcome.find("memory"), std::string::npos) << "refused only after allocating: " << outcome;
  }
};

TEST_F(HostileMeshes, APlyDeclaringTwoBillionVerticesIsRefusedNamingElementCountAndLength)
{
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 2000000000\nproperty float x\nproperty float y\nproperty float z\n"
      "end_header\n0 0 0\n";
  const std::string path = write("big.ply", text);
  expectRefused(loadInChild(path), path,
                { "PLY element 'vertex'", "declares 2000000000 instances",
                  "the file has " + std::to_string(text.size()) + " bytes" });
}

TEST_F(HostileMeshes, ABinaryPlyShorterThanItsElementsIsRefused)
{
  // 3 vertices of 3 floats (36 bytes) and 2 faces of at least 1 + 0 bytes: 38 bytes needed, 36 given.
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float "
      "z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
  std::string data;
  for (float v : { 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f })
    data += littleEndianFloat(v);
  const std::string path = write("short.ply", header + data);
  expectRefused(loadInChild(path), path,
                { "PLY element 'face'", "declares 2 instances", "only 36 bytes follow its header" });
}

TEST_F(HostileMeshes, ABinaryPlyListLongerThanTheFileIsRefused)
{
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float "
      "z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n";
  std::string data;
  for (float v : { 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f })
    data += littleEndianFloat(v);
  data += littleEndian32(2000000000) + littleEndian32(0) + littleEndian32(1) + littleEndian32(2);
  const std::string path = write("list.ply", header + data);
  expectRefused(loadInChild(path), path,
                { "instance 0: its list 'vertex_indices' declares 2000000000 values of 4 bytes each",
                  "only 12 bytes of the file are left" });
}

TEST_F(HostileMeshes, AnAsciiPlyListLongerThanItsLineIsRefused)
{
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  const std::string huge = write("huge.ply", header + "4000000000 0 1 2\n");
  expectRefused(loadInChild(huge), huge,
                { "(line 13): its list 'vertex_indices' declares 4000000000 values", "its line holds only 3 more" });
  const std::string negative = write("negative.ply", header + "-1 0 1 2\n");
  expectRefused(loadInChild(negative), negative, { "declares a negative count" });
}

TEST_F(HostileMeshes, HonestPlyFilesStillLoad)
{
  // A unit square as one quad: 2 triangles after triangulation, ASCII and binary.
  const std::string ascii = write("square.ply",
                                  "ply\nformat ascii 1.0\ncomment square\nelement vertex 4\nproperty float x\n"
                                  "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
                                  "vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  EXPECT_EQ(loadInChild(ascii), "loaded 2 triangles:");
  std::string data;
  for (float v : { 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 0.f })
    data += littleEndianFloat(v);
  data += std::string(1, char(4)) + littleEndian32(0) + littleEndian32(1) + littleEndian32(2) + littleEndian32(3);
  const std::string binary = write("square_bin.ply",
                                   "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
                                   "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
                                   "vertex_indices\nend_header\n" +
                                       data);
  EXPECT_EQ(loadInChild(binary), "loaded 2 triangles:");
}

TEST_F(HostileMeshes, ATruncatedBinaryStlIsRefusedWithWhatItNeeds)
{
  // The header declares 3 facets (84 + 150 bytes); 2 are there (184 bytes).
  const std::string path = write("cut.stl", std::string(80, 'x') + littleEndian32(3) + stlFacets(2));
  expectRefused(loadInChild(path), path,
                { "declares 3 triangles, which need 84 + 50 * 3 = 234 bytes, but the file has 184 bytes" });
}

TEST_F(HostileMeshes, ABinaryStlWithBytesAfterItsFacetsLoadsItsFacetsAsGazeboAndRvizDo)
{
  const std::string plain =
      write("long.stl", std::string(80, 'x') + littleEndian32(2) + stlFacets(2) + std::string(100, '\0'));
  EXPECT_EQ(loadInChild(plain), "loaded 2 triangles:");
  // A header that starts with "solid" (as some CAD exporters write) is still binary: its count has a zero byte.
  std::string header = "solid exported";
  header.resize(80, ' ');
  const std::string solid = write("solid.stl", header + littleEndian32(3) + stlFacets(3) + "trailing junk");
  EXPECT_EQ(loadInChild(solid), "loaded 3 triangles:");
  const std::string exact = write("exact.stl", std::string(80, 'x') + littleEndian32(3) + stlFacets(3));
  EXPECT_EQ(loadInChild(exact), "loaded 3 triangles:");
  const std::string ascii = write("ascii.stl",
                                  "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                                  "endloop\nendfacet\nendsolid t\n");
  EXPECT_EQ(loadInChild(ascii), "loaded 1 triangles:");
}

TEST_F(HostileMeshes, AGlbChunkOfFourGibibytesIsRefused)
{
  const std::string json = R"({"asset":{"version":"2.0"}})";
  std::string body = littleEndian32(0xffffffffu) + "JSON" + json;
  const std::string glb = "glTF" + littleEndian32(2) + littleEndian32(std::uint32_t(12 + body.size())) + body;
  const std::string path = write("big.glb", glb);
  expectRefused(loadInChild(path), path,
                { "GLB chunk 0 ('JSON') at byte 12 declares 4294967295 bytes",
                  "only " + std::to_string(json.size()) + " bytes follow its header",
                  "the file has " + std::to_string(glb.size()) + " bytes" });
  const std::string longer = write("long.glb", "glTF" + littleEndian32(2) + littleEndian32(1u << 31) + body);
  expectRefused(loadInChild(longer), longer, { "its GLB header declares a length of 2147483648 bytes" });
}

TEST_F(HostileMeshes, TheColladaTemplateLoadsOneTriangle)
{
  // The documents below differ from this one only where they lie.
  EXPECT_EQ(loadInChild(write("tri.dae", daeDocument(Dae()))), "loaded 1 triangles:");
}

TEST_F(HostileMeshes, AColladaArrayDeclaringTwoBillionValuesIsRefused)
{
  Dae d;
  d.array = R"(<float_array id="tri-array" count="2000000000">0 0 0</float_array>)";
  const std::string path = write("array.dae", daeDocument(d));
  expectRefused(loadInChild(path), path,
                { "COLLADA <float_array id='tri-array'> at line 4 declares count 2000000000 but holds 3 values" });
}

TEST_F(HostileMeshes, AColladaAccessorReadingPastItsArrayIsRefused)
{
  Dae d;
  d.accessor = R"(<accessor source="#tri-array" count="4" stride="3">)";
  d.indices = "<p>0 1 3</p>";
  const std::string path = write("accessor.dae", daeDocument(d));
  expectRefused(loadInChild(path), path,
                { "<accessor> of source '#tri-array'", "reads up to value 12 of its array, which holds 9" });
}

TEST_F(HostileMeshes, AColladaPrimitiveCountBeyondTheFileIsRefused)
{
  Dae d;
  d.triangles = R"(<triangles count="2000000000">)";
  const std::string path = write("count.dae", daeDocument(d));
  expectRefused(loadInChild(path), path, { "<triangles> at line", "declares 2000000000 primitives" });
}

TEST_F(HostileMeshes, AColladaIndexOutOfRangeIsRefused)
{
  Dae negative;
  negative.indices = "<p>0 1 -1</p>";
  const std::string minus = write("negative.dae", daeDocument(negative));
  expectRefused(loadInChild(minus), minus, { "holds the negative index -1" });
  Dae large;
  large.indices = "<p>0 1 3</p>";
  const std::string beyond = write("large.dae", daeDocument(large));
  expectRefused(loadInChild(beyond), beyond, { "Invalid data index (3/3)" });
}

TEST_F(HostileMeshes, AColladaNodeInstancingItselfIsRefusedNamingIt)
{
  Dae d;
  d.nodes = R"(<node id="loop" name="loop"><instance_geometry url="#tri"/><instance_node url="#loop"/></node>)";
  const std::string path = write("self.dae", daeDocument(d));
  expectRefused(loadInChild(path), path,
                { "<instance_node url='#loop'>", "instances a node that contains it", "<node> 'loop'" });
}

TEST_F(HostileMeshes, AColladaInstanceCycleThroughTheLibraryIsRefused)
{
  Dae d;
  d.library_nodes = R"(<node id="x" name="x"><instance_node url="#y"/></node>)"
                    R"(<node id="y" name="y"><instance_geometry url="#tri"/><instance_node url="#x"/></node>)";
  d.nodes = R"(<node id="top" name="top"><instance_node url="#x"/></node>)";
  const std::string path = write("cycle.dae", daeDocument(d));
  expectRefused(loadInChild(path), path, { "the cycle <node> 'x'", "-> <node> 'y'", "-> <node> 'x'" });
}

TEST_F(HostileMeshes, AColladaInstanceTreeOfHalfAMillionNodesIsRefused)
{
  // 18 library levels, each instancing the next twice: 2^19 - 1 nodes, 2^18 copies of one triangle.
  Dae d;
  for (int level = 0; level < 18; ++level)
    d.library_nodes += "<node id=\"l" + std::to_string(level) + "\" name=\"l" + std::to_string(level) + "\">" +
                       "<instance_node url=\"#l" + std::to_string(level + 1) + "\"/><instance_node url=\"#l" +
                       std::to_string(level + 1) + "\"/></node>";
  d.library_nodes += R"(<node id="l18" name="l18"><instance_geometry url="#tri"/></node>)";
  d.nodes = R"(<node id="top" name="top"><instance_node url="#l0"/></node>)";
  const std::string path = write("tree.dae", daeDocument(d));
  expectRefused(loadInChild(path), path, { "expands through its <instance_node>s to", "more than the 100000" });
}

TEST_F(HostileMeshes, AColladaFileOfEmptyNodesHasNoGeometryInsteadOfSkeletonPyramids)
{
  Dae d;
  d.geometry = false;
  d.nodes = R"(<node id="a" name="a"><translate>1 0 0</translate><node id="b" name="b"><translate>0 1 0</translate>)"
            R"(</node></node><node id="c" name="c"/>)";
  const std::string path = write("empty.dae", daeDocument(d));
  expectRefused(loadInChild(path), path, { "it contains no geometry" });
}

TEST_F(HostileMeshes, AHeightmapPngDeclaringAGigapixelIsRefusedBeforeDecoding)
{
  // An 8-bit grey PNG header of 32769 x 32769 pixels (1 GB decoded, 8.6 GB as doubles) over one
  // compressed row: the file is a few hundred bytes.
  std::string header;
  appendBigEndian(header, 32769, 4);
  appendBigEndian(header, 32769, 4);
  header += std::string{ char(8), char(0), char(0), char(0), char(0) };
  std::string row(32770, '\0');
  uLongf packed_size = compressBound(uLong(row.size()));
  std::string packed(packed_size, '\0');
  ASSERT_EQ(compress(reinterpret_cast<Bytef*>(&packed[0]), &packed_size, reinterpret_cast<const Bytef*>(row.data()),
                     uLong(row.size())),
            Z_OK);
  packed.resize(packed_size);
  const std::string image = dir_ + "/giga.png";
  std::ofstream(image, std::ios::binary) << std::string("\x89PNG\r\n\x1a\n", 8) << pngChunk("IHDR", header)
                                         << pngChunk("IDAT", packed) << pngChunk("IEND", "");
  const std::string world =
      writeWorld("w.world",
                 "<model name=\"t\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry><heightmap>"
                 "<uri>giga.png</uri><size>10 10 2</size></heightmap></geometry></collision></link></model>");
  const std::string outcome = loadInChild(world);
  expectRefused(
      outcome, world,
      { "the image '" + image + "' declares 32769 x 32769 pixels in its header", "more than the 2049 per side" });
}

TEST_F(HostileMeshes, RunningOutOfMemoryIsALoadErrorNamingTheFile)
{
#ifdef __SANITIZE_ADDRESS__
  GTEST_SKIP() << "an AddressSanitizer build's load worker sets no address-space limit";
#endif
  // 2 million vertices and a million faces (50 MB of text): assimp's buffers need more than a load
  // worker of 256 MiB can map, and its std::bad_alloc must come out as the load error. (A fresh
  // process: a child forked from this test would reuse the heap the earlier tests freed.)
  {
    std::ofstream obj(dir_ + "/big.obj");
    for (int k = 0; k < 1000000; ++k)
      obj << "v " << k << " 0 0\nv " << k << " 1 0\n";
    for (int k = 0; k + 2 < 2000000; k += 2)
      obj << "f " << k + 1 << " " << k + 2 << " " << k + 3 << "\n";
  }
  const std::string path = dir_ + "/big.obj";
  LoadWorkerSettings small;
  small.memory_limit_mb = 256;
  try
  {
    loadSceneInWorker({ { path, {} } }, {}, "", LoadCacheSettings::off(), small);
    ADD_FAILURE() << "loaded in 256 MiB";
  }
  catch (const ModelLoadError& e)
  {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("Cannot load model \"" + path + "\": ran out of memory while loading it", 0), 0u)
        << message;
    EXPECT_NE(message.find("load_memory_limit_mb = 256 MiB"), std::string::npos) << message;
  }
  LoadWorkerSettings enough;
  enough.memory_limit_mb = 4096;
  EXPECT_EQ(loadSceneInWorker({ { path, {} } }, {}, "", LoadCacheSettings::off(), enough).mesh.size(), 999999u);
}

TEST_F(HostileMeshes, AFaceIndexBeyondItsMeshIsRefused)
{
  // assimp's OBJ importer refuses it itself; for every importer the scene's indices are checked again.
  const std::string path = write("index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n");
  const std::string outcome = loadInChild(path);
  EXPECT_EQ(outcome.rfind("error: Cannot load model \"" + path + "\": ", 0), 0u) << outcome;
  EXPECT_NE(outcome.find("index out of range"), std::string::npos) << outcome;
}

// ------------------------------------------------------------------- includes: depth, cycles, count

TEST_F(HostileFiles, IncludesNestedBeyondTheBoundAreRefusedNamingTheChain)
{
  // 600 models, each including the next: sdformat took 6.7 GB before it finished.
  for (int i = 0; i < 600; ++i)
    writeModel("m" + std::to_string(i), i + 1 < 600 ? include("m" + std::to_string(i + 1) + ".sdf", "n") : "");
  const std::string world = writeWorld("w.world", include("m0.sdf", "top"));
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(
      outcome.rfind("error: Cannot load model \"" + world + "\": its <include>s nest more than 32 levels deep", 0), 0u)
      << outcome;
  // The chain: the world, m0 ... m32 (33 levels), its middle left out.
  EXPECT_NE(outcome.find(": " + world + " -> " + dir_ + "/m0.sdf -> " + dir_ + "/m1.sdf -> ... (28 more) -> " + dir_ +
                         "/m30.sdf -> " + dir_ + "/m31.sdf -> " + dir_ + "/m32.sdf"),
            std::string::npos)
      << outcome;
  EXPECT_LT(outcome.size(), 1000u);
}

TEST_F(HostileFiles, IncludesExactlyAtTheDepthBoundPassIt)
{
  // 32 levels pass the bound: the last file's own fault is what is reported (found before sdformat reads anything).
  for (int i = 0; i < 32; ++i)
    writeModel("m" + std::to_string(i),
               include(i + 1 < 32 ? "m" + std::to_string(i + 1) + ".sdf" : "nowhere.sdf", "n"));
  const std::string world = writeWorld("w.world", include("m0.sdf", "top"));
  const std::string outcome = loadInChild(world);
  EXPECT_NE(outcome.find(dir_ + "/m31.sdf line 2: <include> uri 'nowhere.sdf' cannot be resolved"), std::string::npos)
      << outcome;
  EXPECT_EQ(outcome.find("levels deep"), std::string::npos) << outcome;
}

TEST_F(HostileFiles, AnIncludeCycleIsRefusedNamingTheCycle)
{
  const std::string a = writeModel("a", include("b.sdf", "b"));
  const std::string b = writeModel("b", include("a.sdf", "a_again"));
  const std::string world = writeWorld("w.world", include("a.sdf", "a"));
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome, "error: Cannot load model \"" + world +
                         "\": its <include>s form a cycle (sdformat would read them without end): " + a + " -> " + b +
                         " -> " + a);
}

TEST_F(HostileFiles, IncludesThatMultiplyAreCountedAndRefused)
{
  // d0 includes d1 twice, d1 includes d2 twice, ... d10 includes d11 twice: with the world's own
  // include, sdformat would read 1 + 2 + 4 + ... + 2048 = 4095 files (d11 2048 times), nesting
  // only 12 deep. The most come from d10: its 2 includes, d10 being read 1024 times.
  for (int i = 0; i < 12; ++i)
  {
    const std::string next = "d" + std::to_string(i + 1) + ".sdf";
    writeModel("d" + std::to_string(i), i < 11 ? include(next, "first") + include(next, "second") : "");
  }
  const std::string world = writeWorld("w.world", include("d0.sdf", "d"));
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome, "error: Cannot load model \"" + world +
                         "\": its <include>s make sdformat read 4095 included files (each include counted as often "
                         "as the file holding it is read), more than the 1024 map_builder lets it read (each takes "
                         "about 2.5 MB and 50 ms); 2048 come from the 2 <include>s of " +
                         dir_ + "/d10.sdf, read 1024 times");
}

TEST_F(HostileFiles, ShallowIncludesStillLoad)
{
  // A world -> a -> b -> c, as the AWS worlds nest: three boxes.
  writeModel("c", "");
  writeModel("b", include("c.sdf", "c"));
  writeModel("a", include("b.sdf", "b"));
  const std::string outcome =
      loadInChild(writeWorld("w.world", include("a.sdf", "a")), CHILD_ADDRESS_SPACE, trianglesAndX);
  EXPECT_EQ(outcome, "loaded 36 triangles x [-0.500000, 0.500000]:");
}

// ------------------------------------------------------------------------------- values and files

TEST_F(HostileFiles, AValueOverTheBoundIsRefusedWithItsElementAndLineNotQuoted)
{
  const std::string pose(2 << 20, '1');
  const std::string world = writeWorld("w.world", "<model name=\"m\">\n<pose>" + pose + "</pose></model>");
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome, "error: Cannot load model \"" + world +
                         "\": line 5: the text of <pose> is 2097152 bytes, over the 1 MiB (1048576 bytes) that "
                         "map_builder reads of one XML value");
  // An attribute, in an included file.
  const std::string name(3 << 20, 'n');
  const std::string model =
      write("big.sdf", "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">\n<model name=\"" + name + "\"/></sdf>\n");
  const std::string outer = writeWorld("outer.world", include("big.sdf", "big"));
  const std::string included = loadInChild(outer);
  EXPECT_EQ(included, "error: Cannot load model \"" + outer + "\": the included file " + model +
                          ": line 3: the value of attribute 'name' of <model> is 3145728 bytes, over the 1 MiB "
                          "(1048576 bytes) that map_builder reads of one XML value");
}

TEST_F(HostileFiles, AFileOverTheSizeBoundIsRefusedReadingOnlyItsStart)
{
  // 68 comments of 1 MB each: no value over 1 MiB, but 68 MB, over 64 MiB.
  std::string text = "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"><world name=\"w\">\n";
  for (int c = 0; c < 68; ++c)
    text += "<!--" + std::string(1000000 - 8, 'c') + "-->\n";
  text += boxModelWith("m", "") + "</world></sdf>\n";
  const std::string world = write("big.world", text);
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome, "error: Cannot load model \"" + world + "\": the file is " + std::to_string(text.size()) +
                         " bytes, over the 64 MiB (67108864 bytes) that map_builder reads of one XML file");
  std::filesystem::remove(world);
}

TEST_F(HostileFiles, TooManyElementsAreRefusedAtTheFirstOneOver)
{
  std::string many;
  for (int e = 0; e < 1000000; ++e)
    many += "<a/>";
  // sdf, world and 999 998 <a>: the next <a> is the 1000001st element.
  const std::string world = writeWorld("w.world", many);
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome, "error: Cannot load model \"" + world +
                         "\": line 4: element <a>, one more than the 1000000 elements map_builder reads of one file");
}

TEST_F(HostileFiles, NestingDeeperThanTinyxml2ReadsIsRefusedWithTheLine)
{
  // <sdf> and <world> are 2 levels: 96 more <a> are 98, the deepest tinyxml2 9 reads.
  const auto nested = [](int levels)
  {
    std::string text;
    for (int i = 0; i < levels; ++i)
      text = "<a>" + text + "</a>";
    return text;
  };
  const std::string deepest = writeWorld("ok.world", boxModelWith("m", "") + nested(96));
  EXPECT_EQ(loadInChild(deepest).rfind("loaded", 0), 0u) << loadInChild(deepest);
  const std::string deeper = writeWorld("deep.world", boxModelWith("m", "") + nested(97));
  EXPECT_EQ(loadInChild(deeper), "error: Cannot load model \"" + deeper +
                                     "\": line 4: element <a>, nested 99 levels deep, more than the 98 levels "
                                     "map_builder reads");
}

TEST_F(HostileFiles, SdformatsWordsForAValueAreClipped)
{
  // Under the bound, but sdformat quotes the value whole: "Unable to set value [xxx...] for key [pose]".
  const std::string value(500000, 'x');
  const std::string world = writeWorld("w.world", "<model name=\"m\"><pose>" + value + "</pose></model>");
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome.rfind("error: Cannot load model \"" + world + "\": the SDF is not valid", 0), 0u) << outcome.size();
  EXPECT_NE(outcome.find(std::string(128, 'x') + "... (500000 bytes)"), std::string::npos) << outcome.substr(0, 2000);
  EXPECT_LT(outcome.size(), 3000u);
  // A tolerated one: the warning is clipped too.
  const std::string friction =
      writeWorld("f.world",
                 "<model name=\"m\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry>"
                 "<box><size>1 1 1</size></box></geometry><surface><friction><ode><mu>" +
                     value + "</mu></ode></friction></surface></collision></link></model>");
  const std::string tolerated = loadInChild(friction);
  EXPECT_EQ(tolerated.rfind("loaded ", 0), 0u) << tolerated.substr(0, 2000);
  EXPECT_NE(tolerated.find("Unable to set value [" + std::string(128, 'x') + "... (50000"), std::string::npos)
      << tolerated.substr(0, 2000);
  EXPECT_LT(tolerated.size(), 3000u);
}

// ------------------------------------------------------------------------------------- model folders

TEST_F(HostileFiles, AModelConfigThatIsNoXmlIsSaidToBeUnreadable)
{
  write("models/junk/model.config", "garbage \x01 not <<< xml");
  write("models/junk/model.sdf", "<sdf version=\"1.6\">" + boxModelWith("j", "") + "</sdf>");
  write("models/bare/model.sdf", "<sdf version=\"1.6\">" + boxModelWith("b", "") + "</sdf>");
  const ScopedEnv models("GAZEBO_MODEL_PATH", dir_ + "/models");
  const std::string world = writeWorld("w.world", "<include><uri>model://junk</uri></include>");
  // sdformat would say the folder "does not contain a model.config file".
  const std::string junk = loadInChild(world);
  EXPECT_EQ(junk.rfind("error: Cannot load model \"" + world +
                           "\": line 4: <include> uri 'model://junk' names the model folder " + dir_ +
                           "/models/junk, whose model.config cannot be used: Error parsing XML in file [" + dir_ +
                           "/models/junk/model.config]: Error=XML_ERROR_",
                       0),
            0u)
      << junk;
  const std::string bare = writeWorld("b.world", "<include><uri>model://bare</uri></include>");
  const std::string outcome = loadInChild(bare);
  EXPECT_NE(outcome.find("names the model folder " + dir_ +
                         "/models/bare, which has no model.config: Could not find "
                         "model.config or manifest.xml in [" +
                         dir_ + "/models/bare]"),
            std::string::npos)
      << outcome;
}

// ------------------------------------------------------------------------------------------------ URDF

TEST_F(HostileFiles, AUrdfChainDeeperThanTheBoundIsRefusedWithoutACrash)
{
  // 20 000 links, each the child of the one before: the recursive link walk overflowed the stack.
  const std::string path = write("snake.urdf", urdfChain(20000));
  EXPECT_EQ(loadInChild(path), "error: Cannot load model \"" + path +
                                   "\": its link tree is 20000 levels deep (from link 'l0' to 'l19999'), more than the "
                                   "10000 levels that map_builder lets urdfdom read (urdfdom frees the links "
                                   "recursively, one call per level)");
}

TEST_F(HostileFiles, AUrdfChainAtTheBoundLoadsEveryLinkInPlace)
{
  // 10 000 links 1 m apart: 12 triangles each, the last box centred at x = 9999.
  const std::string path = write("snake.urdf", urdfChain(10000));
  EXPECT_EQ(loadInChild(path, CHILD_ADDRESS_SPACE, trianglesAndX),
            "loaded 120000 triangles x [-0.250000, 9999.250000]:");
}

TEST_F(HostileFiles, AUrdfNestedDeeperThanTinyXmlCanRecurseIsRefused)
{
  // TinyXML (urdfdom's reader) recurses once per level: 200 000 levels crashed it.
  std::string deep = "<robot name=\"r\"><link name=\"l\"/>\n";
  for (int i = 0; i < 200000; ++i)
    deep += "<a>";
  const std::string path = write("deep.urdf", deep + "</robot>");
  EXPECT_EQ(loadInChild(path), "error: Cannot load model \"" + path +
                                   "\": line 2: element <a>, nested 99 levels deep, more than the 98 levels "
                                   "map_builder reads");
}

TEST_F(HostileFiles, UrdfDomsWordsForAValueAreClipped)
{
  const std::string value(500000, 'x');
  const std::string path =
      write("r.urdf", "<robot name=\"r\"><link name=\"l\"><collision><origin xyz=\"1 1 " + value +
                          "\"/><geometry><box size=\"1 1 1\"/></geometry></collision></link></robot>");
  const std::string outcome = loadInChild(path);
  EXPECT_EQ(outcome.rfind("error: Cannot load model \"" + path + "\": it is not a URDF urdfdom can read: ", 0), 0u)
      << outcome.substr(0, 2000);
  // console_bridge itself keeps the first 1024 bytes of a message; of those, the value's part is clipped.
  EXPECT_NE(outcome.find("Unable to parse component [" + std::string(128, 'x') + "... ("), std::string::npos)
      << outcome.substr(0, 2000);
  EXPECT_LT(outcome.size(), 3000u);
}

TEST_F(HostileFiles, AUrdfTooLargeForSdformatsConverterIsRefusedInAWorld)
{
  // sdformat's converter took 3.4 GB and 40 s for 2000 links; map_builder's own URDF loader reads them.
  const std::string urdf = write("big.urdf", urdfChain(1001));
  const std::string world = writeWorld("w.world", "<include><uri>big.urdf</uri></include>");
  EXPECT_EQ(loadInChild(world),
            "error: Cannot load model \"" + world + "\": line 4: <include> uri 'big.urdf' names the URDF " + urdf +
                ": it has 1001 links, more than the 1000 of a URDF that map_builder lets sdformat convert (about 1.7 "
                "MB and 20 ms each); map_builder's own URDF loader reads larger ones: load the file on its own "
                "(map_model, or one of map_models with its pose)");
  EXPECT_EQ(loadInChild(urdf, CHILD_ADDRESS_SPACE, trianglesAndX),
            "loaded 12012 triangles x [-0.250000, 1000.250000]:");
}

// -------------------------------------------------------------------------------- the loader boundary

TEST(LoaderBoundary, EveryExceptionBecomesAModelLoadErrorNamingTheFile)
{
  const auto outcome = [](const std::function<void()>& load)
  {
    try
    {
      detail::atLoaderBoundary("w.world", "sdformat 12", load);
    }
    catch (const ModelLoadError& e)
    {
      return std::string(e.what());
    }
    catch (...)
    {
      return std::string("another exception");
    }
    return std::string("no exception");
  };
  // sdformat 12 builds a std::string from a null pointer for an empty <uri>.
  EXPECT_EQ(outcome([] { throw std::logic_error("basic_string: construction from null is not valid"); }),
            "Cannot load model \"w.world\": sdformat 12 stopped with std::logic_error: basic_string: construction "
            "from null is not valid");
  EXPECT_EQ(outcome([] { throw std::out_of_range(std::string(5000, 'k')); }),
            "Cannot load model \"w.world\": sdformat 12 stopped with std::out_of_range: " + std::string(128, 'k') +
                "... (5000 bytes)");
  EXPECT_EQ(outcome([] { throw std::bad_alloc(); }),
            "Cannot load model \"w.world\": out of memory while sdformat 12 read it (std::bad_alloc)");
  EXPECT_EQ(outcome([] { throw ParameterError("a core error"); }), "Cannot load model \"w.world\": a core error");
  EXPECT_EQ(outcome([] { throw ModelLoadError("Cannot load model \"x\": kept"); }), "Cannot load model \"x\": kept");
  EXPECT_EQ(outcome([] { throw 42; }),
            "Cannot load model \"w.world\": sdformat 12 stopped with an exception of unknown type");
  EXPECT_EQ(outcome([] {}), "no exception");
}

}  // namespace
}  // namespace map_builder::core::test
