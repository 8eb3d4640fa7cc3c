// COLLADA text that Gazebo 11 reads and assimp 5.2 refuses (src/loaders/mesh/internal/collada_leniency.h):
// each rule on a cube written both ways, and every COLLADA file of the repository left untouched.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "loaders/mesh/internal/collada_leniency.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;

/// The slots of the cube document below that each rule's variant fills differently.
struct ColladaSlots
{
  std::string images;  ///< the content of <library_images>
  std::string color = "<color>0.3 0.3 0.3 1</color>";
  std::string vertices_comment;                 ///< text before the <input> of <vertices>
  std::string second_node_name = "Camera_002";  ///< the second camera node's name
};

/// A unit cube (12 triangles) with a material and two camera nodes: what modellers export.
std::string cubeDocument(const ColladaSlots& s)
{
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_cameras><camera id="cam"><optics><technique_common><perspective><yfov>40</yfov><aspect_ratio>1.5</aspect_ratio><znear>0.1</znear><zfar>100</zfar></perspective></technique_common></optics></camera></library_cameras>
  <library_images>)" +
         s.images + R"(</library_images>
  <library_effects><effect id="grey"><profile_COMMON><technique sid="common"><lambert><diffuse>)" +
         s.color + R"(</diffuse></lambert></technique></profile_COMMON></effect></library_effects>
  <library_materials><material id="grey-material"><instance_effect url="#grey"/></material></library_materials>
  <library_geometries><geometry id="cube"><mesh>
    <source id="cube-positions"><float_array id="cube-positions-array" count="24">0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1</float_array>
      <technique_common><accessor source="#cube-positions-array" count="8" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
    <vertices id="cube-vertices">)" +
         s.vertices_comment + R"(
      <input semantic="POSITION" source="#cube-positions"/>
    </vertices>
    <triangles material="grey-material" count="12"><input semantic="VERTEX" source="#cube-vertices" offset="0"/>
      <p>0 2 1 0 3 2 4 5 6 4 6 7 0 1 5 0 5 4 1 2 6 1 6 5 2 3 7 2 7 6 3 0 4 3 4 7</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="scene">
    <node id="cube-node" name="cube"><translate>2 0 0</translate><instance_geometry url="#cube"><bind_material><technique_common><instance_material symbol="grey-material" target="#grey-material"/></technique_common></bind_material></instance_geometry></node>
    <node id="camera-1" name="Camera_001"><instance_camera url="#cam"/></node>
    <node id="camera-2" name=")" +
         s.second_node_name + R"("><instance_camera url="#cam"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)";
}

class ColladaLeniency : public ::testing::Test
{
protected:
  void SetUp() override
  {
    dir_ = fs::temp_directory_path() / ("map_builder_collada_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text)
  {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path.string();
  }

  /// Loads `lenient` and `clean`, and checks that they give the same triangles bit for bit, that
  /// relaxing `lenient` gives exactly `clean`, and that `clean` needs no relaxing.
  void expectReadAsClean(const std::string& lenient, const std::string& clean, int rule, std::size_t line)
  {
    std::string relaxed;
    std::vector<detail::ColladaRelaxation> applied;
    ASSERT_TRUE(detail::relaxColladaForAssimp(lenient, relaxed, applied));
    EXPECT_EQ(relaxed, clean);
    ASSERT_FALSE(applied.empty());
    EXPECT_EQ(applied.front().rule, rule);
    EXPECT_EQ(applied.front().line, line);
    std::string untouched;
    std::vector<detail::ColladaRelaxation> none;
    EXPECT_FALSE(detail::relaxColladaForAssimp(clean, untouched, none));
    EXPECT_TRUE(untouched.empty() && none.empty());

    const LoadedModel a = loadModel(write("lenient.dae", lenient));
    const LoadedModel b = loadModel(write("clean.dae", clean));
    ASSERT_EQ(a.mesh.size(), 12u);
    ASSERT_EQ(b.mesh.size(), 12u);
    for (std::size_t t = 0; t < 12; ++t)
      for (int v = 0; v < 3; ++v)
        EXPECT_EQ(a.mesh.triangles[t][v], b.mesh.triangles[t][v]) << "triangle " << t << " vertex " << v;
    EXPECT_TRUE(a.warnings.empty());                   // Gazebo reads the file without a word: so does map_builder
    EXPECT_DOUBLE_EQ(a.mesh.bounds().min().x(), 2.0);  // the node's translate applies as before
  }

  fs::path dir_;
};

TEST_F(ColladaLeniency, LeadingBlankInAColourAsTheHospitalCurtains)
{
  ColladaSlots lenient;
  lenient.color = "<color> 0.30000 0.30000 0.30000 1</color>";
  ColladaSlots clean;
  clean.color = "<color>0.30000 0.30000 0.30000 1</color>";
  expectReadAsClean(cubeDocument(lenient), cubeDocument(clean), 1, 6);
}

TEST_F(ColladaLeniency, ImageWithoutFileOrDataIsDropped)
{
  ColladaSlots lenient;
  lenient.images = R"(<image id="tray" name="tray"><!--<init_from>trayParts.png</init_from>--></image>)";
  expectReadAsClean(cubeDocument(lenient), cubeDocument(ColladaSlots()), 2, 5);
  // An empty <init_from/> aborts Debian's assimp (an assertion): it must not reach assimp.
  lenient.images = R"(<image id="tray"><init_from/></image>)";
  expectReadAsClean(cubeDocument(lenient), cubeDocument(ColladaSlots()), 2, 5);
}

TEST_F(ColladaLeniency, CamerasOfNodesThatShareANameAreDropped)
{
  ColladaSlots lenient;
  lenient.second_node_name = "Camera_001";
  std::string clean = cubeDocument(lenient);
  for (const std::string instance : { R"(<node id="camera-1" name="Camera_001"><instance_camera url="#cam"/></node>)",
                                      R"(<node id="camera-2" name="Camera_001"><instance_camera url="#cam"/></node>)" })
  {
    const std::size_t at = clean.find(instance);
    ASSERT_NE(at, std::string::npos);
    const std::size_t tag = clean.find("<instance_camera", at);
    clean.erase(tag, std::string(R"(<instance_camera url="#cam"/>)").size());
  }
  expectReadAsClean(cubeDocument(lenient), clean, 3, 19);
}

TEST_F(ColladaLeniency, CommentAmongTheVerticesInputs)
{
  ColladaSlots lenient;
  lenient.vertices_comment = "\n      <!-- positions only -->";
  ColladaSlots clean;
  clean.vertices_comment = "\n      ";
  expectReadAsClean(cubeDocument(lenient), cubeDocument(clean), 4, 12);
}

TEST_F(ColladaLeniency, NamesAndTextOutsideTheRulesStayAsTheyAre)
{
  // A blank inside a colour, nameless camera nodes, comments elsewhere and images with a file
  // are what assimp reads already: nothing to rewrite.
  ColladaSlots s;
  s.color = "<color>0.3  0.3\t0.3 1 </color>";
  s.images = R"(<image id="wood"><init_from>wood.png</init_from></image><!-- a comment -->)";
  s.second_node_name = "";
  std::string relaxed;
  std::vector<detail::ColladaRelaxation> applied;
  EXPECT_FALSE(detail::relaxColladaForAssimp(cubeDocument(s), relaxed, applied));
}

TEST_F(ColladaLeniency, EveryRepositoryColladaFileIsReadUntouched)
{
  std::size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(fs::path(MAP_BUILDER_SOURCE_DIR) / "test" / "data"))
  {
    if (entry.path().extension() != ".dae")
      continue;
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::string relaxed;
    std::vector<detail::ColladaRelaxation> applied;
    EXPECT_FALSE(detail::relaxColladaForAssimp(text, relaxed, applied)) << entry.path();
    ++files;
  }
  EXPECT_GE(files, 2u);  // submesh_names.dae, wall_y_up_cm.dae
}

}  // namespace
}  // namespace map_builder::core
