// The load worker (load_worker.h): the model it hands back is the one this process would load,
// its errors are the same, and a load that exhausts a limit (memory, time, output) or a worker that
// is killed becomes a ModelLoadError naming the model, the limit and the file, while this process
// goes on. The large loads are real: heightmaps of many vertices, written as small PNGs.

#include <dirent.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <future>
#include <limits>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "map_builder/io/loaded_model_codec.h"
#include "map_builder/loaders/load_worker.h"
#include "map_builder/loaders/scene.h"
#include "map_builder/util/errors.h"
#include "png_test_image.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
const std::string DATA = std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/";

LoadWorkerSettings inWorker()
{
  return LoadWorkerSettings();
}

/// What must be equal: everything but the times (and the worker's own stage).
void expectSameModel(const LoadedModel& in_worker, const LoadedModel& here)
{
  ASSERT_EQ(in_worker.mesh.size(), here.mesh.size());
  EXPECT_EQ(encodeLoadedModel(
                [&]
                {
                  LoadedModel a;
                  a.mesh = in_worker.mesh;
                  a.planes = in_worker.planes;
                  return a;
                }()),
            encodeLoadedModel(
                [&]
                {
                  LoadedModel b;
                  b.mesh = here.mesh;
                  b.planes = here.planes;
                  return b;
                }()))
      << "triangles or planes differ";
  EXPECT_EQ(in_worker.path, here.path);
  EXPECT_EQ(in_worker.name, here.name);
  EXPECT_EQ(in_worker.format, here.format);
  EXPECT_EQ(in_worker.degenerate_triangles, here.degenerate_triangles);
  EXPECT_EQ(in_worker.excluded_models, here.excluded_models);
  // Gazebo's stand-in models live in a folder of each process's own.
  const auto local = [](std::vector<std::string> warnings)
  {
    for (std::string& warning : warnings)
      warning = std::regex_replace(warning, std::regex("map_builder_gazebo_models_[A-Za-z0-9]+"), "STAND_INS");
    return warnings;
  };
  EXPECT_EQ(local(in_worker.warnings), local(here.warnings));
  std::vector<std::string> worker_stages, here_stages;
  for (const LoadStage& stage : in_worker.stages)
    worker_stages.push_back(stage.name);
  for (const LoadStage& stage : here.stages)
    here_stages.push_back(stage.name);
  ASSERT_FALSE(worker_stages.empty());
  EXPECT_EQ(worker_stages.back(), "worker");
  worker_stages.pop_back();
  EXPECT_EQ(worker_stages, here_stages);
}

std::string loadError(const std::vector<SceneEntry>& entries, const LoadWorkerSettings& worker,
                      const ModelLoadOptions& options = ModelLoadOptions())
{
  try
  {
    loadSceneInWorker(entries, options, "", LoadCacheSettings::off(), worker);
  }
  catch (const ModelLoadError& e)
  {
    return e.what();
  }
  return "no ModelLoadError";
}

class LoadWorkerTest : public ::testing::Test
{
protected:
  /// A world of one heightmap `side` x `side` pixels (flat but for one bump), sampled `sampling` times:
  /// 2 (side - 1)^2 sampling^2 triangles and their cell solids, from a PNG of a few kilobytes.
  /// Three entries of heightmapWorld(1025, 2): 25 million triangles, far more than a second's work.
  std::vector<SceneEntry> heavyScene()
  {
    const std::string world = heightmapWorld(1025, 2);
    return { { world, {} }, { world, {} }, { world, {} } };
  }

  std::string heightmapWorld(int side, int sampling)
  {
    std::vector<std::uint32_t> pixels(std::size_t(side) * std::size_t(side), 0);
    pixels[std::size_t(side) * std::size_t(side / 2) + std::size_t(side / 2)] = 255;
    image_ = temp_.file("terrain.png");
    test::writePng(image_, side, side, 8, 0, pixels);
    const std::string path = temp_.file("terrain.world");
    std::ofstream(path) << "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"><world name=\"w\"><model name=\"terrain\">"
                        << "<static>true</static><link name=\"link\"><collision name=\"c\"><geometry><heightmap><uri>"
                        << image_ << "</uri><size>100 100 1</size><sampling>" << sampling
                        << "</sampling></heightmap></geometry></collision></link></model></world></sdf>\n";
    return path;
  }

  const test::TempDir temp_{ "map_builder_load_worker_test" };
  std::string image_;
};

TEST_F(LoadWorkerTest, TheWorkersModelIsTheOneThisProcessLoads)
{
  ModelLoadOptions visual;
  visual.geometry_source = GeometrySource::VISUAL;
  ModelLoadOptions excluding;
  excluding.exclude_models = { "no_such_model", "crate*" };
  ModelPlacement moved;
  moved.pose[0] = 1.5;
  moved.pose[5] = 0.25;
  moved.scale = 2.0;
  const std::vector<std::pair<std::vector<SceneEntry>, ModelLoadOptions>> cases = {
    { { { DATA + "primitives.wrl", {} } }, {} },
    { { { DATA + "transformed.wrl", moved } }, {} },
    { { { DATA + "wall_y_up_cm.dae", {} } }, {} },
    { { { DATA + "sdf/test_world.world", {} } }, {} },
    { { { DATA + "sdf/test_world.world", {} } }, visual },
    { { { DATA + "sdf/test_world.world", moved } }, excluding },
    { { { DATA + "urdf/workcell.urdf", {} } }, {} },
    { { { DATA + "box.wrl.gz", {} }, { DATA + "cube_quads.obj", moved } }, {} },
  };
  for (const auto& [entries, options] : cases)
  {
    SCOPED_TRACE(entries[0].file);
    const LoadedModel here = loadScene(entries, options, "scene", LoadCacheSettings::off());
    const LoadedModel in_worker = loadSceneInWorker(entries, options, "scene", LoadCacheSettings::off(), inWorker());
    expectSameModel(in_worker, here);
    EXPECT_NE(in_worker.stages.back().detail.find("a process of its own: peak "), std::string::npos)
        << in_worker.stages.back().detail;
  }
}

TEST_F(LoadWorkerTest, TheWorkersErrorsAreThoseOfThisProcess)
{
  const std::vector<std::string> files = { DATA + "garbled.wrl",     DATA + "truncated.wrl",
                                           DATA + "no_geometry.wrl", DATA + "nan_coordinate.obj",
                                           DATA + "garbage.stl",     temp_.file("missing.world") };
  for (const std::string& file : files)
  {
    std::string here;
    try
    {
      loadScene({ { file, {} } }, {}, "", LoadCacheSettings::off());
      here = "no ModelLoadError";
    }
    catch (const ModelLoadError& e)
    {
      here = e.what();
    }
    EXPECT_NE(here, "no ModelLoadError") << file;
    EXPECT_EQ(loadError({ { file, {} } }, inWorker()), here) << file;
  }
  // A scene's error names its entry, as loadScene() does.
  const std::vector<SceneEntry> scene = { { DATA + "primitives.wrl", {} }, { DATA + "garbled.wrl", {} } };
  const std::string error = loadError(scene, inWorker());
  EXPECT_EQ(error.rfind("map_models[1]: ", 0), 0u) << error;
}

TEST_F(LoadWorkerTest, TheLoadCacheIsReadByTheWorker)
{
  LoadCacheSettings cache;
  cache.directory = temp_.file("cache");
  const std::vector<SceneEntry> entries = { { DATA + "sdf/test_world.world", {} } };
  const LoadedModel first = loadSceneInWorker(entries, {}, "", cache, inWorker());
  ASSERT_GE(first.stages.size(), 2u);
  EXPECT_EQ(first.stages.back().name, "worker");  // a miss: the worker loaded and stored it
  // A hit is taken from the cache here, without a worker: its single stage is the cache's.
  const LoadedModel second = loadSceneInWorker(entries, {}, "", cache, inWorker());
  ASSERT_EQ(second.stages.size(), 1u);
  EXPECT_EQ(second.stages[0].name, "cache");
  EXPECT_EQ(second.stages[0].detail.rfind("hit: ", 0), 0u) << second.stages[0].detail;
  EXPECT_EQ(second.mesh.triangles, first.mesh.triangles);
  // A scene of a hit and a miss goes to the worker, which takes the hit from the cache itself.
  const std::vector<SceneEntry> scene = { entries[0], { DATA + "primitives.wrl", {} } };
  const LoadedModel mixed = loadSceneInWorker(scene, {}, "", cache, inWorker());
  EXPECT_EQ(mixed.stages.back().name, "worker");
  EXPECT_EQ(mixed.mesh.size(),
            first.mesh.size() + loadScene({ scene[1] }, {}, "", LoadCacheSettings::off()).mesh.size());
}

#ifdef __SANITIZE_ADDRESS__
constexpr bool ADDRESS_SANITIZER = true;  // no address-space limit, and its own handler for SIGSEGV
#else
constexpr bool ADDRESS_SANITIZER = false;
#endif

TEST_F(LoadWorkerTest, OutOfMemoryIsAnErrorNamingTheLimit)
{
  if (ADDRESS_SANITIZER)
    GTEST_SKIP() << "an AddressSanitizer build sets no address-space limit (its shadow memory needs terabytes)";
  // 2 * 1024^2 * 4 triangles = 8.4 million, 600 MB of them alone: beyond 512 MiB of address space.
  const std::string world = heightmapWorld(1025, 2);
  LoadWorkerSettings worker;
  worker.memory_limit_mb = 512;
  const std::string error = loadError({ { world, {} } }, worker);
  EXPECT_EQ(error.rfind("Cannot load model \"" + world + "\"", 0), 0u) << error;
  EXPECT_NE(error.find("load_memory_limit_mb = 512 MiB"), std::string::npos) << error;
  EXPECT_NE(error.find("raise load_memory_limit_mb"), std::string::npos) << error;
  EXPECT_LT(error.size(), 1000u) << error;
  // And this process goes on loading.
  EXPECT_GT(
      loadSceneInWorker({ { DATA + "primitives.wrl", {} } }, {}, "", LoadCacheSettings::off(), inWorker()).mesh.size(),
      0u);
}

TEST_F(LoadWorkerTest, ALoadLongerThanTheTimeLimitIsStopped)
{
  // Three times 2 * 2048^2 = 8.4 million triangles and their cell solids: far longer than a second.
  const std::vector<SceneEntry> scene = heavyScene();
  const std::string& world = scene[0].file;
  LoadWorkerSettings worker;
  worker.time_limit_s = 1.0;
  worker.memory_limit_mb = 16384;
  const auto start = std::chrono::steady_clock::now();
  const std::string error = loadError(scene, worker);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 10.0);
  EXPECT_EQ(error.rfind("Cannot load scene \"" + world + "\" + \"" + world, 0), 0u) << error;
  EXPECT_NE(error.find("it took longer than load_time_limit = 1 s and was stopped"), std::string::npos) << error;
  EXPECT_NE(error.find("raise load_time_limit"), std::string::npos) << error;
  EXPECT_NE(error.find("terrain.png"), std::string::npos) << "the last file opened is the image: " << error;
}

TEST_F(LoadWorkerTest, AModelLargerThanTheOutputLimitIsRefused)
{
  // 2 * 256^2 triangles plus the solids' sides: over 9 MB packed, beyond 1 MiB.
  const std::string world = heightmapWorld(257, 1);
  LoadWorkerSettings worker;
  worker.output_limit_mb = 1;
  const std::string error = loadError({ { world, {} } }, worker);
  EXPECT_NE(error.find("the loaded model is larger than load_output_limit_mb = 1 MiB"), std::string::npos) << error;
  worker.output_limit_mb = 64;
  EXPECT_GT(loadSceneInWorker({ { world, {} } }, {}, "", LoadCacheSettings::off(), worker).mesh.size(), 2u * 256 * 256);
}

/// The pid of this process's child named map_builder_load_worker, or 0.
pid_t findWorker()
{
  DIR* proc = opendir("/proc");
  pid_t found = 0;
  while (dirent* entry = proc ? readdir(proc) : nullptr)
  {
    const pid_t pid = pid_t(std::atol(entry->d_name));
    if (pid <= 0)
      continue;
    std::ifstream stat("/proc/" + std::string(entry->d_name) + "/stat");
    std::string line;
    std::getline(stat, line);
    // pid (comm) state ppid ...; comm is cut at 15 bytes.
    const std::size_t close = line.rfind(')');
    if (close == std::string::npos || line.find("(map_builder_loa") == std::string::npos)
      continue;
    std::istringstream rest(line.substr(close + 2));
    char state = 0;
    long ppid = 0;
    rest >> state >> ppid;
    if (ppid == long(::getpid()))
      found = pid;
  }
  if (proc)
    closedir(proc);
  return found;
}

TEST_F(LoadWorkerTest, AWorkerThatDiesIsAnErrorNamingTheSignalAndTheFile)
{
  if (ADDRESS_SANITIZER)
    GTEST_SKIP() << "AddressSanitizer catches SIGSEGV itself and exits with a status instead";
  // What a parser's crash (or the kernel's out-of-memory killer) does to the worker, done from outside.
  const std::vector<SceneEntry> scene = heavyScene();
  LoadWorkerSettings worker;
  worker.memory_limit_mb = 16384;
  auto error = std::async(std::launch::async, [&] { return loadError(scene, worker); });
  pid_t pid = 0;
  for (int tries = 0; tries < 500 && pid == 0; ++tries)
  {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    pid = findWorker();
  }
  ASSERT_NE(pid, 0) << "no worker process seen";
  // Into the heightmap: once it holds 300 MB, it has long opened the image.
  for (int tries = 0; tries < 1000; ++tries)
  {
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    long rss_kb = 0;
    for (std::string line; std::getline(status, line);)
      if (line.rfind("VmRSS:", 0) == 0)
        rss_kb = std::atol(line.c_str() + 6);
    if (rss_kb > 300 * 1024)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGSEGV);
  const std::string message = error.get();
  EXPECT_NE(message.find("the parser crashed (signal 11 (SIGSEGV))"), std::string::npos) << message;
  EXPECT_NE(message.find("map_builder itself is unharmed"), std::string::npos) << message;
  EXPECT_NE(message.find("(the last file it opened: \"" + image_ + "\")"), std::string::npos) << message;
}

TEST_F(LoadWorkerTest, AMissingWorkerProgramIsNamed)
{
  ::setenv("MAP_BUILDER_LOAD_WORKER", "/nonexistent/map_builder_load_worker", 1);
  const std::string error = loadError({ { DATA + "primitives.wrl", {} } }, inWorker());
  ::unsetenv("MAP_BUILDER_LOAD_WORKER");
  EXPECT_NE(error.find("/nonexistent/map_builder_load_worker"), std::string::npos) << error;
  EXPECT_NE(error.find("load_in_worker"), std::string::npos) << error;
  std::string searched;
  EXPECT_NE(findLoadWorker(searched), "") << searched;
}

TEST_F(LoadWorkerTest, KeptParsesAndTheSwitchLoadInThisProcess)
{
  const std::vector<SceneEntry> entries = { { DATA + "sdf/test_world.world", {} } };
  ModelLoadOptions keeping;
  keeping.keep_parsed_model_files = true;
  const LoadedModel kept = loadSceneInWorker(entries, keeping, "", LoadCacheSettings::off(), inWorker());
  releaseKeptModelFiles();
  const LoadedModel off = loadSceneInWorker(entries, {}, "", LoadCacheSettings::off(), LoadWorkerSettings::off());
  for (const LoadedModel* model : { &kept, &off })
    for (const LoadStage& stage : model->stages)
      EXPECT_NE(stage.name, "worker");
}

TEST(LoadWorkerSettings, EveryLimitIsChecked)
{
  const auto refused = [](LoadWorkerSettings settings, const std::string& fragment)
  {
    try
    {
      settings.validate();
      ADD_FAILURE() << "accepted: " << fragment;
    }
    catch (const ParameterError& e)
    {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  LoadWorkerSettings settings;
  settings.validate();
  settings.memory_limit_mb = 255;
  refused(settings, "load_memory_limit_mb = 255");
  settings = {};
  settings.time_limit_s = 0.5;
  refused(settings, "load_time_limit = 0.5");
  settings.time_limit_s = std::numeric_limits<double>::quiet_NaN();
  refused(settings, "load_time_limit = nan");
  settings = {};
  settings.output_limit_mb = 0;
  refused(settings, "load_output_limit_mb = 0");
}

}  // namespace
}  // namespace map_builder::core
