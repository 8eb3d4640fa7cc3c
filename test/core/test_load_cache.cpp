// The load cache (load_cache.h) on the project's fixtures, copied into a temporary folder so that
// each kind of file a world reads can be edited: a hit gives the uncached load's model, an edit
// of any file misses, a corrupt, truncated or foreign entry is never trusted and is rebuilt, a full
// cache evicts the least recently used entry, processes storing one entry at once leave it whole,
// and with the cache off nothing is kept. Every test names a cache folder of its own.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "loaders/internal/load_cache_entry.h"
#include "loaders/internal/load_inputs.h"
#include "map_builder/loaders/load_cache.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/text.h"
#include "png_test_image.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;

const std::string SDF_DATA = std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/sdf";

/// The detail of the load's `cache` stage, "" when it has none.
std::string cacheOutcome(const LoadedModel& model)
{
  for (const LoadStage& stage : model.stages)
    if (stage.name == "cache")
      return stage.detail;
  return "";
}

bool startsWith(const std::string& text, const std::string& prefix)
{
  return text.compare(0, prefix.size(), prefix) == 0;
}

/// Every field of a LoadedModel but the timings, the triangles bit for bit.
void expectSameModel(const LoadedModel& cached, const LoadedModel& loaded)
{
  EXPECT_EQ(cached.path, loaded.path);
  EXPECT_EQ(cached.name, loaded.name);
  EXPECT_EQ(cached.format, loaded.format);
  EXPECT_EQ(cached.degenerate_triangles, loaded.degenerate_triangles);
  EXPECT_EQ(cached.excluded_models, loaded.excluded_models);
  EXPECT_EQ(cached.warnings, loaded.warnings);
  ASSERT_EQ(cached.mesh.size(), loaded.mesh.size());
  EXPECT_EQ(
      std::memcmp(cached.mesh.triangles.data(), loaded.mesh.triangles.data(), loaded.mesh.size() * sizeof(Triangle)),
      0);
  ASSERT_EQ(cached.planes.size(), loaded.planes.size());
  for (std::size_t p = 0; p < loaded.planes.size(); ++p)
  {
    EXPECT_EQ(cached.planes[p].point, loaded.planes[p].point);
    EXPECT_EQ(cached.planes[p].normal, loaded.planes[p].normal);
    EXPECT_EQ(cached.planes[p].source, loaded.planes[p].source);
  }
}

void writeText(const std::string& path, const std::string& text)
{
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

void replaceInFile(const std::string& path, const std::string& from, const std::string& to)
{
  std::string text = test::readBytes(path);
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " in " << path;
  text.replace(at, from.size(), to);
  writeText(path, text);
}

/// An OBJ of `count` separate triangles, the first vertex at x = `x0` (about 72 bytes per triangle in an entry).
std::string triangleSoup(int count, double x0)
{
  std::string obj;
  for (int t = 0; t < count; ++t)
  {
    const double x = x0 + 0.01 * t;
    obj += "v " + std::to_string(x) + " 0 0\nv " + std::to_string(x + 0.005) + " 0 0\nv " + std::to_string(x) +
           " 0.005 0\n";
  }
  for (int t = 0; t < count; ++t)
    obj += "f " + std::to_string(3 * t + 1) + " " + std::to_string(3 * t + 2) + " " + std::to_string(3 * t + 3) + "\n";
  return obj;
}

const char* const TERRAIN_WORLD =
    "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"><world name=\"terrain\"><model name=\"hill\">"
    "<static>true</static><link name=\"link\"><collision name=\"collision\"><geometry><heightmap>"
    "<uri>hill.png</uri><size>4 4 1</size></heightmap></geometry></collision></link></model></world></sdf>\n";

/// A world with a box and a mesh in a model folder nobody has: Gazebo maps the box with a warning
/// that lists every model folder searched (the stand-ins' temporary one among them).
const char* const MISSING_MODEL_WORLD =
    "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"><world name=\"w\">"
    "<model name=\"block\"><static>true</static><link name=\"link\"><collision name=\"c\">"
    "<geometry><box><size>2 1 1</size></box></geometry></collision></link></model>"
    "<model name=\"lamp\"><static>true</static><link name=\"link\"><collision name=\"c\">"
    "<geometry><mesh><uri>model://no_such_lamp/lamp.obj</uri></mesh></geometry></collision></link></model>"
    "</world></sdf>\n";

class LoadCache : public ::testing::Test
{
protected:
  void SetUp() override
  {
    fs::create_directories(temp_.file("models"));
    fs::create_directories(temp_.file("first"));
    fs::copy(SDF_DATA + "/sdf_test_crate", temp_.file("models/sdf_test_crate"), fs::copy_options::recursive);
    fs::create_directories(temp_.file("world"));
    fs::copy_file(SDF_DATA + "/test_world.world", world_);
    settings_.directory = temp_.file("cache");
  }

  LoadedModel load(const std::string& path, const ModelLoadOptions& options = ModelLoadOptions()) const
  {
    return loadModelCached(path, ModelPlacement(), options, settings_);
  }

  /// The names of the cache's entries.
  std::vector<std::string> entries() const
  {
    std::vector<std::string> names;
    std::error_code error;
    for (fs::directory_iterator it(settings_.directory, error), end; !error && it != end; it.increment(error))
      names.push_back(it->path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

  /// Loads `path` through the cache until it hits, checks the hit against an uncached load, and returns it.
  LoadedModel expectHit(const std::string& path)
  {
    const LoadedModel cached = load(path);
    EXPECT_TRUE(startsWith(cacheOutcome(cached), "hit: ")) << cacheOutcome(cached);
    EXPECT_EQ(cached.stages.size(), 1u);
    expectSameModel(cached, loadModel(path));
    return cached;
  }

  /// After an edit: the load misses naming `file`, stores again, and the next one hits.
  void expectMissNaming(const std::string& path, const std::string& file)
  {
    const LoadedModel missed = load(path);
    EXPECT_EQ(cacheOutcome(missed).rfind("miss: " + file + " changed; stored ", 0), 0u) << cacheOutcome(missed);
    expectSameModel(missed, loadModel(path));
    expectHit(path);
  }

  const test::TempDir temp_{ "map_builder_load_cache" };
  // A home of the test's own: the Fuel configuration and ~/.gazebo/models the lookups read are its.
  const test::ScopedEnv home_{ "HOME", temp_.file("home") };
  // The lookups search temp/first before temp/models: a model put into first/ later shadows one in models/.
  const test::ScopedEnv model_path_{ "GAZEBO_MODEL_PATH", temp_.file("first") + ":" + temp_.file("models") };
  const std::string world_ = temp_.file("world/test_world.world");
  LoadCacheSettings settings_;
};

TEST_F(LoadCache, HitGivesTheTrianglesPlanesAndWarningsOfAnUncachedLoad)
{
  const LoadedModel first = load(world_);
  EXPECT_EQ(cacheOutcome(first).rfind("miss: no entry; stored ", 0), 0u) << cacheOutcome(first);
  expectSameModel(first, loadModel(world_));
  EXPECT_FALSE(first.planes.empty());
  ASSERT_EQ(entries().size(), 1u);
  EXPECT_TRUE(endsWith(entries()[0], ".load")) << entries()[0];

  const LoadedModel hit = expectHit(world_);
  // The world, the included model.config and model.sdf, the mesh, and the two Fuel configuration
  // files of ~/.gz/fuel, missing (and to stay so: one would move the Fuel cache).
  EXPECT_NE(cacheOutcome(hit).find("6 files unchanged"), std::string::npos) << cacheOutcome(hit);
  EXPECT_NE(hit.timingSummary().find("cache "), std::string::npos) << hit.timingSummary();

  // Warnings come back as they were: a model whose mesh no model folder holds.
  const std::string missing = temp_.file("world/missing_model.world");
  writeText(missing, MISSING_MODEL_WORLD);
  const LoadedModel warned = load(missing);
  ASSERT_EQ(warned.warnings.size(), 1u);
  EXPECT_NE(warned.warnings[0].find("no_such_lamp"), std::string::npos) << warned.warnings[0];
  EXPECT_EQ(expectHit(missing).warnings, warned.warnings);
}

TEST_F(LoadCache, ADateWithoutAnEditStillHits)
{
  load(world_);
  const std::string mesh = temp_.file("models/sdf_test_crate/meshes/wedge.obj");
  fs::last_write_time(mesh, fs::last_write_time(mesh) + std::chrono::hours(1));
  expectHit(world_);
}

TEST_F(LoadCache, AnEditOfTheWorldMisses)
{
  load(world_);
  replaceInFile(world_, "<radius>0.25</radius>", "<radius>0.3</radius>");
  expectMissNaming(world_, world_);
}

TEST_F(LoadCache, AnEditOfAnIncludedModelSdfMisses)
{
  const LoadedModel before = load(world_);
  const std::string sdf = temp_.file("models/sdf_test_crate/model.sdf");
  replaceInFile(sdf, "<scale>0.5 0.5 0.5</scale>", "<scale>0.25 0.25 0.25</scale>");
  expectMissNaming(world_, sdf);
  // The crate's triangles are smaller now.
  const LoadedModel after = load(world_);
  ASSERT_EQ(after.mesh.size(), before.mesh.size());
  EXPECT_NE(
      std::memcmp(after.mesh.triangles.data(), before.mesh.triangles.data(), before.mesh.size() * sizeof(Triangle)), 0);
}

TEST_F(LoadCache, AnEditOfAModelConfigMisses)
{
  load(world_);
  // model.config names the SDF file sdformat reads: a second one, of another scale, is read now.
  const std::string dir = temp_.file("models/sdf_test_crate/");
  std::string sdf = test::readBytes(dir + "model.sdf");
  sdf.replace(sdf.find("<scale>0.5 0.5 0.5</scale>"), 26, "<scale>0.75 0.75 0.75</scale>");
  writeText(dir + "model_large.sdf", sdf);
  replaceInFile(dir + "model.config", ">model.sdf<", ">model_large.sdf<");
  expectMissNaming(world_, dir + "model.config");
}

TEST_F(LoadCache, AnEditOfAMeshMisses)
{
  load(world_);
  const std::string mesh = temp_.file("models/sdf_test_crate/meshes/wedge.obj");
  replaceInFile(mesh, "v 0.5 -0.5 0", "v 0.75 -0.5 0");
  expectMissNaming(world_, mesh);
}

TEST_F(LoadCache, AnEditOfAHeightmapImageMisses)
{
  const std::string world = temp_.file("world/terrain.world");
  writeText(world, TERRAIN_WORLD);
  test::writeGrey8(temp_.file("world/hill.png"), 3, { 0, 0, 255, 0, 0, 0, 0, 0, 0 });
  const LoadedModel before = load(world);
  expectHit(world);
  test::writeGrey8(temp_.file("world/hill.png"), 3, { 0, 0, 255, 0, 128, 0, 0, 0, 0 });
  expectMissNaming(world, temp_.file("world/hill.png"));
  // The new heights: the terrain's top surface moved.
  const LoadedModel after = load(world);
  ASSERT_EQ(after.mesh.size(), before.mesh.size());
  EXPECT_NE(
      std::memcmp(after.mesh.triangles.data(), before.mesh.triangles.data(), before.mesh.size() * sizeof(Triangle)), 0);
}

TEST_F(LoadCache, AModelFolderThatShadowsTheOneFoundMisses)
{
  load(world_);
  expectHit(world_);
  // Gazebo's search finds first/ before models/ now: the world includes another file.
  fs::copy(temp_.file("models/sdf_test_crate"), temp_.file("first/sdf_test_crate"), fs::copy_options::recursive);
  const LoadedModel missed = load(world_);
  EXPECT_EQ(cacheOutcome(missed).rfind("miss: 'model://sdf_test_crate", 0), 0u) << cacheOutcome(missed);
  EXPECT_NE(cacheOutcome(missed).find("' now resolves to " + temp_.file("first/sdf_test_crate")), std::string::npos)
      << cacheOutcome(missed);
  expectHit(world_);
}

TEST_F(LoadCache, AFileThatWasMissingAndAppearsMisses)
{
  const std::string world = temp_.file("world/missing_model.world");
  writeText(world, MISSING_MODEL_WORLD);
  EXPECT_EQ(load(world).warnings.size(), 1u);
  writeText(temp_.file("models/no_such_lamp/lamp.obj"), "v 0 0 3\nv 1 0 3\nv 0 1 3\nf 1 2 3\n");
  const LoadedModel found = load(world);
  EXPECT_EQ(cacheOutcome(found).rfind("miss: 'model://no_such_lamp/lamp.obj' now resolves to ", 0), 0u)
      << cacheOutcome(found);
  EXPECT_TRUE(found.warnings.empty());
  EXPECT_EQ(found.mesh.size(), 13u);
}

TEST_F(LoadCache, OtherOptionsAndPlacementsAreEntriesOfTheirOwn)
{
  load(world_);
  ModelLoadOptions without_crate;
  without_crate.exclude_models = { "crate" };
  EXPECT_EQ(cacheOutcome(load(world_, without_crate)).rfind("miss: no entry", 0), 0u);
  ModelLoadOptions visual;
  visual.geometry_source = GeometrySource::VISUAL;
  EXPECT_EQ(cacheOutcome(load(world_, visual)).rfind("miss: no entry", 0), 0u);
  ModelPlacement moved;
  moved.pose[0] = 1.0;
  const LoadedModel placed = loadModelCached(world_, moved, ModelLoadOptions(), settings_);
  EXPECT_EQ(cacheOutcome(placed).rfind("miss: no entry", 0), 0u);
  EXPECT_EQ(entries().size(), 4u);
  const LoadedModel again = loadModelCached(world_, moved, ModelLoadOptions(), settings_);
  EXPECT_EQ(cacheOutcome(again).rfind("hit: ", 0), 0u);
  expectSameModel(again, loadModel(world_, moved));
  // The environment the lookups read is part of the key too.
  const test::ScopedEnv other_path("GAZEBO_MODEL_PATH", temp_.file("models"));
  EXPECT_EQ(cacheOutcome(load(world_)).rfind("miss: no entry", 0), 0u);
}

TEST_F(LoadCache, ACorruptEntryIsNeverTrustedAndIsRebuilt)
{
  load(world_);
  const std::string entry = settings_.directory + "/" + entries().at(0);
  std::string bytes = test::readBytes(entry);
  const std::string whole = bytes;
  bytes[bytes.size() / 2] ^= 0x10;  // one bit of the triangles
  writeText(entry, bytes);
  const LoadedModel flipped = load(world_);
  EXPECT_EQ(cacheOutcome(flipped).rfind("miss: the entry is not usable: its checksum does not match", 0), 0u)
      << cacheOutcome(flipped);
  expectSameModel(flipped, loadModel(world_));
  EXPECT_NE(test::readBytes(entry), bytes);  // rebuilt
  expectHit(world_);

  writeText(entry, whole.substr(0, whole.size() - 100));
  EXPECT_EQ(cacheOutcome(load(world_)).rfind("miss: the entry is not usable: its checksum does not match", 0), 0u);
  writeText(entry, "");
  EXPECT_EQ(cacheOutcome(load(world_)).rfind("miss: the entry is not usable: it is truncated", 0), 0u);
  expectHit(world_);
}

TEST_F(LoadCache, AForeignEntryIsNeverTrusted)
{
  const std::string model = temp_.file("soup.obj");
  writeText(model, triangleSoup(4, 0.0));
  load(world_);
  const std::string world_entry = settings_.directory + "/" + entries().at(0);
  load(model);
  ASSERT_EQ(entries().size(), 2u);
  const std::string soup_entry =
      settings_.directory + "/" + (entries()[0] == fs::path(world_entry).filename() ? entries()[1] : entries()[0]);

  // Another load's entry under this load's name: whole, and still not this load's.
  fs::copy_file(soup_entry, world_entry, fs::copy_options::overwrite_existing);
  const LoadedModel other = load(world_);
  EXPECT_EQ(cacheOutcome(other).rfind("miss: the entry is not usable: it is the entry of another load", 0), 0u)
      << cacheOutcome(other);
  expectSameModel(other, loadModel(world_));

  // Bytes whose checksum holds but that are no entry at all.
  std::string foreign = "NOTANENTRY, but with a checksum";
  const detail::ContentHash hash = detail::hashBytes(foreign.data(), foreign.size());
  for (std::uint64_t half : hash)
    for (int b = 0; b < 8; ++b)
      foreign += char((half >> (8 * b)) & 0xff);
  writeText(world_entry, foreign);
  const LoadedModel garbage = load(world_);
  EXPECT_EQ(cacheOutcome(garbage).rfind("miss: the entry is not usable: it is not a load cache entry", 0), 0u)
      << cacheOutcome(garbage);
  expectHit(world_);

  // A folder where the entry should be: a miss, and nothing stored.
  fs::remove(world_entry);
  fs::create_directories(world_entry);
  const LoadedModel blocked = load(world_);
  EXPECT_NE(cacheOutcome(blocked).find("not stored: "), std::string::npos) << cacheOutcome(blocked);
  expectSameModel(blocked, loadModel(world_));
}

TEST_F(LoadCache, AFullCacheEvictsTheLeastRecentlyUsedEntryFirst)
{
  // Three meshes of about 0.42 MiB of entry each: two fit in 1 MiB, three do not.
  settings_.max_mb = 1;
  std::vector<std::string> models;
  for (int m = 0; m < 3; ++m)
  {
    models.push_back(temp_.file("soup" + std::to_string(m) + ".obj"));
    writeText(models.back(), triangleSoup(6000, 100.0 * m));
  }
  std::vector<std::string> names(3);
  auto added = [this](const std::vector<std::string>& before)
  {
    for (const std::string& name : entries())
      if (std::find(before.begin(), before.end(), name) == before.end())
        return name;
    return std::string();
  };
  auto age = [this](const std::string& name, std::chrono::hours hours)
  { fs::last_write_time(settings_.directory + "/" + name, fs::file_time_type::clock::now() - hours); };

  load(models[0]);
  names[0] = added({});
  std::vector<std::string> before = entries();
  load(models[1]);
  names[1] = added(before);
  ASSERT_FALSE(names[0].empty());
  ASSERT_FALSE(names[1].empty());
  age(names[0], std::chrono::hours(3));
  age(names[1], std::chrono::hours(2));
  before = entries();
  const LoadedModel third = load(models[2]);
  EXPECT_NE(cacheOutcome(third).find("stored "), std::string::npos) << cacheOutcome(third);
  names[2] = added(before);
  // The oldest went; the other two fit.
  EXPECT_EQ(entries(), (std::vector<std::string>{ std::min(names[1], names[2]), std::max(names[1], names[2]) }));

  // A hit is a use: soup1, hit now, outlives soup2, stored after it but not used since.
  age(names[2], std::chrono::hours(1));
  expectHit(models[1]);
  load(models[0]);
  EXPECT_EQ(entries(), (std::vector<std::string>{ std::min(names[0], names[1]), std::max(names[0], names[1]) }));

  // An entry larger than the whole cache is not stored, and evicts nothing.
  const std::string huge = temp_.file("huge.obj");
  writeText(huge, triangleSoup(16000, 1000.0));
  const LoadedModel unkept = load(huge);
  EXPECT_NE(cacheOutcome(unkept).find("not stored: the entry of "), std::string::npos) << cacheOutcome(unkept);
  EXPECT_EQ(entries().size(), 2u);
}

TEST_F(LoadCache, OffKeepsNothing)
{
  const LoadedModel model = loadModelCached(world_, ModelPlacement(), ModelLoadOptions(), LoadCacheSettings::off());
  EXPECT_EQ(cacheOutcome(model), "");
  for (const LoadStage& stage : model.stages)
    EXPECT_NE(stage.name, "cache");
  LoadCacheSettings off = settings_;
  off.enabled = false;
  loadModelCached(world_, ModelPlacement(), ModelLoadOptions(), off);
  EXPECT_FALSE(fs::exists(settings_.directory));
  expectSameModel(model, loadModel(world_));
}

TEST_F(LoadCache, TheDefaultFolderFollowsXdgCacheHomeThenRosHomeThenHome)
{
  const test::ScopedEnv xdg("XDG_CACHE_HOME", temp_.file("xdg"));
  const test::ScopedEnv ros_home("ROS_HOME", temp_.file("ros"));
  EXPECT_EQ(defaultLoadCacheDirectory(), temp_.file("xdg") + "/map_builder/load_cache");
  {
    const test::ScopedEnv relative("XDG_CACHE_HOME", "relative/cache");  // the XDG specification ignores it
    EXPECT_EQ(defaultLoadCacheDirectory(), temp_.file("ros") + "/map_builder/load_cache");
    const test::ScopedEnv no_ros_home("ROS_HOME", "");
    const test::ScopedEnv home("HOME", temp_.file("home"));
    EXPECT_EQ(defaultLoadCacheDirectory(), temp_.file("home") + "/.cache/map_builder/load_cache");
    const test::ScopedEnv no_home("HOME", "");
    EXPECT_EQ(defaultLoadCacheDirectory(), "");
    const LoadedModel model = loadModelCached(world_, ModelPlacement(), ModelLoadOptions(), LoadCacheSettings());
    EXPECT_EQ(cacheOutcome(model).rfind("off: no folder for it", 0), 0u) << cacheOutcome(model);
  }
  // Without load_cache_dir, the entries go to the default folder.
  LoadCacheSettings defaults;
  EXPECT_EQ(cacheOutcome(loadModelCached(world_, ModelPlacement(), ModelLoadOptions(), defaults)).rfind("miss", 0), 0u);
  EXPECT_EQ(cacheOutcome(loadModelCached(world_, ModelPlacement(), ModelLoadOptions(), defaults)).rfind("hit", 0), 0u);
  EXPECT_TRUE(fs::is_directory(temp_.file("xdg") + "/map_builder/load_cache"));
}

TEST_F(LoadCache, ASizeOutsideItsRangeIsRefusedByName)
{
  for (const std::int64_t mb : { std::int64_t(0), std::int64_t(-1), MAX_LOAD_CACHE_MAX_MB + 1 })
  {
    LoadCacheSettings settings;
    settings.max_mb = mb;
    try
    {
      settings.validate();
      ADD_FAILURE() << mb << " accepted";
    }
    catch (const ParameterError& e)
    {
      EXPECT_EQ(std::string(e.what()),
                "invalid parameter load_cache_max_mb = " + std::to_string(mb) + ": must be 1 to 1048576 (MiB)");
    }
  }
}

TEST_F(LoadCache, AFileThatChangesWhileItIsLoadedIsNotStored)
{
  const std::string mesh = temp_.file("models/sdf_test_crate/meshes/wedge.obj");
  detail::LoadInputs inputs;
  inputs.files[mesh] = detail::stampOf(mesh);
  detail::LoadCacheManifest manifest;
  EXPECT_EQ(detail::manifestOf(inputs, "", manifest), "");
  ASSERT_EQ(manifest.files.size(), 1u);
  EXPECT_EQ(manifest.files[0].kind, detail::FileDigest::Kind::FILE);
  // Rewritten after the loader read it: its stat is not the one recorded.
  writeText(mesh, test::readBytes(mesh) + "# edited\n");
  fs::last_write_time(mesh, fs::last_write_time(mesh) + std::chrono::seconds(2));
  EXPECT_EQ(detail::manifestOf(inputs, "", manifest), mesh + " changed while it was loaded, or cannot be read");
}

TEST_F(LoadCache, EveryRecordingAliveHearsEveryRead)
{
  const detail::LoadInputsRecording outer;
  {
    const detail::LoadInputsRecording inner;
    loadModel(world_);
    EXPECT_EQ(inner.inputs().files.size(), 6u);
    EXPECT_FALSE(inner.inputs().resolutions.empty());
  }
  const detail::LoadInputs heard = outer.inputs();
  EXPECT_EQ(heard.files.size(), 6u);
  EXPECT_TRUE(heard.files.count(temp_.file("home/.gz/fuel/config.yaml")));
  EXPECT_FALSE(heard.files.at(temp_.file("home/.gz/fuel/config.yaml")).exists);
  EXPECT_TRUE(heard.files.count(world_));
  EXPECT_TRUE(heard.files.count(temp_.file("models/sdf_test_crate/model.config")));
  EXPECT_TRUE(heard.files.count(temp_.file("models/sdf_test_crate/model.sdf")));
  EXPECT_TRUE(heard.files.count(temp_.file("models/sdf_test_crate/meshes/wedge.obj")));
  EXPECT_TRUE(heard.uncacheable.empty());
}

TEST_F(LoadCache, VrmlInlinesAreInputs)
{
  const std::string data = std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data";
  fs::copy_file(data + "/inline_parent.wrl", temp_.file("inline_parent.wrl"));
  fs::copy(data + "/inline", temp_.file("inline"), fs::copy_options::recursive);
  load(temp_.file("inline_parent.wrl"));
  const LoadedModel hit = expectHit(temp_.file("inline_parent.wrl"));
  std::string inlined;
  for (const auto& entry : fs::recursive_directory_iterator(temp_.file("inline")))
    if (entry.is_regular_file())
      inlined = entry.path().string();
  ASSERT_FALSE(inlined.empty());
  writeText(inlined, test::readBytes(inlined) + "\n# edited\n");
  expectMissNaming(temp_.file("inline_parent.wrl"), inlined);
}

TEST_F(LoadCache, XacroIsLoadedAndNotKept)
{
  bool found = false;
  for (const std::string& dir : splitNonEmpty(std::getenv("PATH") ? std::getenv("PATH") : "", ':'))
    found = found || access((dir + "/xacro").c_str(), X_OK) == 0;
  if (!found)
    GTEST_SKIP() << "no xacro command on PATH (scripts/test installs pip's into .ws)";
  const std::string urdf = std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/urdf";
  const test::ScopedEnv packages("ROS_PACKAGE_PATH", urdf + "/packages");
  for (int run = 0; run < 2; ++run)
  {
    const LoadedModel model = load(urdf + "/workcell.urdf.xacro");
    EXPECT_EQ(cacheOutcome(model), "bypassed: xacro reads files and settings map_builder cannot list");
  }
  EXPECT_TRUE(entries().empty());
}

// ------------------------------------------------------------------------- processes

struct CliRun
{
  int status = -1;
  std::string out, err;
};

/// Starts map_builder_cli with `args` (stdout and stderr into files below `dir`), without waiting.
pid_t startCli(const std::string& cli, const std::vector<std::string>& args, const std::string& dir, int index)
{
  const std::string out = dir + "/out" + std::to_string(index), err = dir + "/err" + std::to_string(index);
  std::vector<std::string> argv_strings = { cli };
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& arg : argv_strings)
    argv.push_back(&arg[0]);
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0)
  {
    // Only async-signal-safe calls between fork and exec.
    const int out_fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err_fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out_fd < 0 || err_fd < 0 || dup2(out_fd, 1) < 0 || dup2(err_fd, 2) < 0)
      _exit(127);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

CliRun finish(pid_t pid, const std::string& dir, int index)
{
  CliRun run;
  int status = 0;
  if (waitpid(pid, &status, 0) == pid && WIFEXITED(status))
    run.status = WEXITSTATUS(status);
  run.out = test::readBytes(dir + "/out" + std::to_string(index));
  run.err = test::readBytes(dir + "/err" + std::to_string(index));
  return run;
}

/// `text` with the stand-ins' folder (a temporary one of each process) written as one token.
std::string withStandInsAsToken(const std::string& text)
{
  static const std::regex STAND_INS("map_builder_gazebo_models_[A-Za-z0-9]{6}");
  return std::regex_replace(text, STAND_INS, "<stand-ins>");
}

/// The line of `text` that starts with `prefix`, "" when none does.
std::string lineStarting(const std::string& text, const std::string& prefix)
{
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);)
    if (startsWith(line, prefix))
      return line;
  return "";
}

TEST_F(LoadCache, ProcessesStoringOneEntryAtOnceLeaveItWhole)
{
  const std::string cli = (fs::read_symlink("/proc/self/exe").parent_path() / "map_builder_cli").string();
  if (!fs::exists(cli))
    GTEST_SKIP() << "map_builder_cli not built next to the test binary (" << cli << ")";
  // The warning lists the model folders, the stand-ins' among them, which every process makes for itself.
  const std::string world = temp_.file("world/missing_model.world");
  writeText(world, MISSING_MODEL_WORLD);
  const std::vector<std::string> args = { "--load-only", "--verbose",        "--model",
                                          world,         "--load-cache-dir", settings_.directory };
  const std::string logs = temp_.file("logs");
  fs::create_directories(logs);
  std::vector<std::string> entries_seen;
  constexpr int PROCESSES = 4;
  for (int round = 0; round < 3; ++round)
  {
    fs::remove_all(settings_.directory);
    std::vector<pid_t> pids;
    for (int p = 0; p < PROCESSES; ++p)
      pids.push_back(startCli(cli, args, logs, p));
    int stored = 0;
    std::string stored_warning;
    for (int p = 0; p < PROCESSES; ++p)
    {
      const CliRun run = finish(pids[std::size_t(p)], logs, p);
      ASSERT_EQ(run.status, 0) << run.err;
      stored += lineStarting(run.out, "load ").find("stored ") != std::string::npos;
      stored_warning = lineStarting(run.err, "map_builder_cli: warning: ");
    }
    EXPECT_GE(stored, 1);
    // One entry, whole (a later load trusts it), and no writer's temporary file left.
    ASSERT_EQ(entries().size(), 1u) << "round " << round;
    entries_seen.push_back(entries()[0]);
    const CliRun hit = finish(startCli(cli, args, logs, 9), logs, 9);
    ASSERT_EQ(hit.status, 0) << hit.err;
    EXPECT_NE(lineStarting(hit.out, "load ").find("cache "), std::string::npos) << hit.out;
    EXPECT_NE(lineStarting(hit.out, "load ").find("(hit: "), std::string::npos) << hit.out;
    // The warnings, stand-ins' folder included, are this process's as an uncached load gives them.
    std::vector<std::string> uncached_args = args;
    uncached_args.push_back("--no-load-cache");
    const CliRun uncached = finish(startCli(cli, uncached_args, logs, 10), logs, 10);
    ASSERT_EQ(uncached.status, 0) << uncached.err;
    EXPECT_NE(hit.err.find("no_such_lamp"), std::string::npos) << hit.err;
    const std::string hit_warning = lineStarting(hit.err, "map_builder_cli: warning: ");
    const std::string fresh_warning = lineStarting(uncached.err, "map_builder_cli: warning: ");
    ASSERT_NE(hit_warning.find("map_builder_gazebo_models_"), std::string::npos) << hit_warning;
    EXPECT_EQ(withStandInsAsToken(hit_warning), withStandInsAsToken(fresh_warning));
    EXPECT_EQ(withStandInsAsToken(hit_warning), withStandInsAsToken(stored_warning));
    // The hit names its own stand-ins' folder, not that of the process that stored the entry (gone now).
    EXPECT_NE(hit_warning, stored_warning);
    EXPECT_EQ(lineStarting(hit.out, "model "), lineStarting(uncached.out, "model "));
  }
  EXPECT_EQ(entries_seen[0], entries_seen[1]);
}

}  // namespace
}  // namespace map_builder::core
