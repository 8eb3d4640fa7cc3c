// <include>s the loader places itself (sdf_includes.h): every world must load exactly as when
// sdformat reads every <include> inside it (ModelLoadOptions::read_includes_in_world), and the
// rules decide which includes take the faster path.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "sdf_test_helpers.h"
#include "test_helpers.h"

namespace map_builder::core::test
{
namespace
{
namespace fs = std::filesystem;

/// The parse stage's count of placed includes ("N of M includes placed by map_builder"), 0 without one.
std::size_t placedIncludes(const LoadedModel& model)
{
  for (const LoadStage& stage : model.stages)
  {
    const std::size_t at = stage.detail.find(" includes placed by map_builder");
    if (stage.name != "parse" || at == std::string::npos)
      continue;
    const std::size_t of = stage.detail.rfind(" of ", at);
    const std::size_t comma = stage.detail.rfind(", ", of);
    return std::stoul(stage.detail.substr(comma + 2, of - comma - 2));
  }
  return 0;
}

/// Loads `path` both ways and expects the same model, bit for bit; returns the faster path's load.
LoadedModel expectSameAsSdformat(const std::string& path, ModelLoadOptions options = ModelLoadOptions())
{
  options.read_includes_in_world = true;
  std::string reference_error;
  LoadedModel reference;
  try
  {
    reference = loadModel(path, ModelPlacement(), options);
  }
  catch (const ModelLoadError& e)
  {
    reference_error = e.what();
  }
  options.read_includes_in_world = false;
  LoadedModel placed;
  try
  {
    placed = loadModel(path, ModelPlacement(), options);
  }
  catch (const ModelLoadError& e)
  {
    EXPECT_EQ(reference_error, e.what()) << path;
    return placed;
  }
  EXPECT_EQ(reference_error, "") << path;
  EXPECT_EQ(reference.format, placed.format);
  EXPECT_EQ(reference.warnings, placed.warnings);
  EXPECT_EQ(reference.excluded_models, placed.excluded_models);
  EXPECT_EQ(reference.degenerate_triangles, placed.degenerate_triangles);
  EXPECT_EQ(reference.mesh.size(), placed.mesh.size()) << path;
  std::size_t differing = 0;
  if (reference.mesh.size() == placed.mesh.size())
    for (std::size_t t = 0; t < placed.mesh.size(); ++t)
      differing +=
          std::memcmp(reference.mesh.triangles[t].data(), placed.mesh.triangles[t].data(), sizeof(Triangle)) != 0;
  EXPECT_EQ(differing, 0u) << path << ": triangles not bit for bit the same";
  EXPECT_EQ(reference.planes.size(), placed.planes.size());
  for (std::size_t p = 0; p < std::min(reference.planes.size(), placed.planes.size()); ++p)
  {
    EXPECT_EQ(reference.planes[p].point, placed.planes[p].point);
    EXPECT_EQ(reference.planes[p].normal, placed.planes[p].normal);
    EXPECT_EQ(reference.planes[p].source, placed.planes[p].source);
  }
  // Every stage but the parse says the same (mesh files, triangles and the number of models).
  EXPECT_EQ(reference.stages.size(), placed.stages.size());
  for (std::size_t s = 1; s < std::min(reference.stages.size(), placed.stages.size()); ++s)
    EXPECT_EQ(reference.stages[s].detail, placed.stages[s].detail);
  EXPECT_EQ(placedIncludes(reference), 0u);
  return placed;
}

std::string boxLink(const std::string& name, const std::string& pose, const std::string& size)
{
  return "<link name=\"" + name + "\"><pose>" + pose + "</pose><collision name=\"c\"><pose>0.1 0 0 0 0 0.3</pose>" +
         "<geometry><box><size>" + size + "</size></box></geometry></collision></link>";
}

class PlacedIncludes : public SdfFiles
{
protected:
  void SetUp() override
  {
    model("crate", "1.6",
          "<model name=\"crate\"><pose>0 0 0.5 0 0 0.2</pose>" + boxLink("link", "0 0 0 0 0 0", "1 1 1") + "</model>");
    // Frames and relative_to inside the model file are the file's own business.
    model("table", "1.7",
          "<model name=\"table\"><frame name=\"top\"><pose>0 0 0.7 0 0 0</pose></frame>" +
              boxLink("leg", "0.3 0.2 0 0 0 0", "0.05 0.05 0.7") +
              "<link name=\"board\"><pose relative_to=\"top\">0 0 0 0 0.1 0</pose><collision name=\"c\"><geometry>"
              "<cylinder><radius>0.6</radius><length>0.04</length></cylinder></geometry></collision></link></model>");
    // A mesh named relative to the model file.
    write("models/lamp/meshes/shade.obj", "v 0 0 0\nv 1 0 0\nv 0 1 1\nf 1 2 3\n");
    model("lamp", "1.6",
          "<model name=\"lamp\"><link name=\"shade\"><collision name=\"c\"><geometry><mesh><uri>meshes/shade.obj</uri>"
          "<scale>2 1 1</scale></mesh></geometry></collision></link></model>");
    // sdformat reports its inertia (tolerated, with a warning): read inside the world.
    model("wobbly", "1.6",
          "<model name=\"wobbly\"><link name=\"l\"><inertial><mass>-1</mass></inertial><collision name=\"c\">"
          "<geometry><sphere><radius>0.2</radius></sphere></geometry></collision></link></model>");
    model("holder", "1.6",
          "<model name=\"holder\">" + boxLink("l", "0 0 0 0 0 0", "0.2 0.2 0.2") +
              "<include><uri>model://crate</uri><pose>0 0 1 0 0 0</pose></include></model>");
    model("sunlight", "1.6", "<light type=\"directional\" name=\"sunlight\"><direction>0 0 -1</direction></light>");
  }

  void model(const std::string& name, const std::string& version, const std::string& body)
  {
    write("models/" + name + "/model.config", "<?xml version=\"1.0\"?>\n<model><name>" + name +
                                                  "</name><sdf version=\"" + version + "\">model.sdf</sdf></model>\n");
    write("models/" + name + "/model.sdf",
          "<?xml version=\"1.0\"?>\n<sdf version=\"" + version + "\">\n" + body + "\n</sdf>\n");
  }

  const ScopedEnv model_path_{ "GAZEBO_MODEL_PATH", dir_ + "/models" };
};

/// An AWS RoboMaker-style world: models that each wrap one include, plus the plain include forms.
const char* const WRAPPED_WORLD = R"(
  <include><uri>model://sunlight</uri></include>
  <include><uri>model://crate</uri></include>
  <include><uri>model://crate</uri><name>crate_2</name><static>true</static><pose>2 0 0 0 0 0.5</pose></include>
  <model name='w1'><static>true</static><include><uri>model://table</uri></include><pose frame=''>1 2 0 0 0 1</pose></model>
  <model name='w2'><include><uri>model://crate</uri><pose>0 3 0 0 0 0</pose></include></model>
  <model name='w4'><include><uri>model://lamp</uri></include><pose>5 -3 0.2 0.1 0 0.3</pose></model>
  <model name='m3'><link name='base'><collision name='c'><geometry><box><size>1 1 0.1</size></box></geometry></collision></link>
    <include><uri>model://lamp</uri><pose>0.5 0 0.1 0 0 0</pose></include><pose>-3 0 0 0 0 0.7</pose></model>
  <include><uri>model://wobbly</uri><pose>4 4 0 0 0 0</pose></include>
  <include><uri>model://holder</uri><pose>-4 4 0 0 0 0</pose></include>
  <include><uri>model://crate</uri><name>twin</name><pose>6 0 0 0 0 0</pose></include>
  <include><uri>model://crate</uri><name>twin</name><pose>7 0 0 0 0 0</pose></include>
  <state world_name='w'><model name='crate_2'><pose>2 -2 0 0 0 -0.5</pose></model>
    <model name='w1'><pose>1 2.5 0 0 0 1.2</pose><model name='table'><link name='leg'><pose>1.2 2.7 0 0 0 0</pose></link></model></model></state>
)";

TEST_F(PlacedIncludes, WrappedWorldLoadsAsSdformatReadsIt)
{
  const std::string world = writeWorld("worlds/wrapped.world", WRAPPED_WORLD, "1.6");
  const LoadedModel placed = expectSameAsSdformat(world);
  // crate, crate_2, w1 (with its table), w2 (with its crate), w4 (its lamp) and m3's lamp. Left to sdformat: the
  // light, wobbly (sdformat reports its inertia), holder (it includes another file) and both
  // twins (one name for two models).
  EXPECT_EQ(placedIncludes(placed), 6u);
  const auto warned = [&placed](const std::string& fragment)
  {
    return std::any_of(placed.warnings.begin(), placed.warnings.end(),
                       [&fragment](const std::string& w) { return w.find(fragment) != std::string::npos; });
  };
  EXPECT_TRUE(warned("wobbly"));
  EXPECT_TRUE(warned("twin"));
}

TEST_F(PlacedIncludes, ExcludedModelsAreLeftOutAlike)
{
  const std::string world = writeWorld("worlds/wrapped.world", WRAPPED_WORLD, "1.6");
  ModelLoadOptions options;
  options.exclude_models = { "w1", "crate", "m3::lamp" };
  const LoadedModel placed = expectSameAsSdformat(world, options);
  // 'crate' matches every model of that name, nested ones too.
  EXPECT_EQ(placed.excluded_models,
            (std::vector<std::string>{ "crate", "w1", "w2::crate", "m3::lamp", "holder::crate" }));
}

TEST_F(PlacedIncludes, VisualGeometryToo)
{
  const std::string world = writeWorld("worlds/wrapped.world", WRAPPED_WORLD, "1.6");
  ModelLoadOptions options;
  options.geometry_source = GeometrySource::VISUAL;
  expectSameAsSdformat(world, options);
}

TEST_F(PlacedIncludes, IncludesThatNeedTheWorldAreLeftToSdformat)
{
  // SDF 1.8: frame references into and out of included models, placement frames and reserved names.
  const std::string world = writeWorld("worlds/frames.world", R"(
  <include><uri>model://crate</uri><name>base</name><pose>1 1 0 0 0 0.4</pose></include>
  <include><uri>model://crate</uri><name>on_base</name><pose relative_to='base'>0 0 1 0 0 0</pose></include>
  <include><uri>model://table</uri><name>pinned</name><pose>3 0 0 0 0 0</pose><placement_frame>top</placement_frame></include>
  <include><uri>model://crate</uri><name>watched</name><pose>-2 0 0 0 0 0</pose></include>
  <frame name='camera_spot' attached_to='watched'><pose>0 0 2 0 0 0</pose></frame>
  <include><uri>model://table</uri><name>turned</name><pose degrees='true'>0 -3 0 0 0 90</pose></include>
  <include><uri>model://lamp</uri><name>plain</name><pose>0 5 0 0 0 0</pose></include>
  )",
                                       "1.8");
  const LoadedModel placed = expectSameAsSdformat(world);
  // base is placed (on_base only names it from an include sdformat reads, which is left to
  // sdformat too: 'base' named elsewhere keeps base in the world as well), so only 'plain' is.
  EXPECT_EQ(placedIncludes(placed), 1u);
}

TEST_F(PlacedIncludes, ModelFilesAreKeptAcrossLoadsOnlyWhileTheirTextIsTheSame)
{
  const std::string world = writeWorld("worlds/wrapped.world", WRAPPED_WORLD, "1.6");
  ModelLoadOptions keep;
  keep.keep_parsed_model_files = true;
  const LoadedModel first = expectSameAsSdformat(world, keep);
  const LoadedModel again = expectSameAsSdformat(world, keep);
  EXPECT_EQ(first.mesh.size(), again.mesh.size());

  // A crate twice as tall: the kept parse must not be used.
  model("crate", "1.6",
        "<model name=\"crate\"><pose>0 0 0.5 0 0 0.2</pose>" + boxLink("link", "0 0 0 0 0 0", "1 1 2") + "</model>");
  const LoadedModel edited = expectSameAsSdformat(world, keep);
  EXPECT_GT(edited.mesh.bounds().max().z(), first.mesh.bounds().max().z());
  releaseKeptModelFiles();
  expectSameAsSdformat(world, keep);
  releaseKeptModelFiles();
}

TEST(PlacedIncludesFixtures, EveryFixtureWorldLoadsAsSdformatReadsIt)
{
  const std::string data = std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data";
  std::size_t worlds = 0;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(data))
  {
    const std::string path = entry.path().string();
    if (!entry.is_regular_file() || !isSdfFile(path))
      continue;
    const ScopedEnv models("GAZEBO_MODEL_PATH", data + "/gazebo/map_builder_test_world/models:" + data + "/sdf");
    SCOPED_TRACE(path);
    expectSameAsSdformat(path);
    ++worlds;
  }
  EXPECT_GE(worlds, 10u);
}

}  // namespace
}  // namespace map_builder::core::test
