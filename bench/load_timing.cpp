#include "load_timing.h"

#include <stdlib.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>

#include "cases.h"
#include "map_builder/loaders/load_cache.h"
#include "map_builder/loaders/load_worker.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"
#include "map_builder/util/subprocess.h"

namespace map_builder::bench
{
namespace mb = map_builder::core;
namespace
{
namespace fs = std::filesystem;

/// GAZEBO_MODEL_PATH set for one world's loads and restored after.
class ModelPathForWorld
{
public:
  explicit ModelPathForWorld(const std::string& value)
  {
    if (value.empty())
      return;
    if (const char* old = std::getenv("GAZEBO_MODEL_PATH"))
      old_ = std::string(old);
    setenv("GAZEBO_MODEL_PATH", value.c_str(), 1);
    set_ = true;
  }
  ~ModelPathForWorld()
  {
    if (!set_)
      return;
    if (old_)
      setenv("GAZEBO_MODEL_PATH", old_->c_str(), 1);
    else
      unsetenv("GAZEBO_MODEL_PATH");
  }
  ModelPathForWorld(const ModelPathForWorld&) = delete;
  ModelPathForWorld& operator=(const ModelPathForWorld&) = delete;

private:
  std::optional<std::string> old_;
  bool set_ = false;
};

/// The peak the worker stage reports ("a process of its own: peak 310 MiB, ..."), 0 when none.
double workerPeakMib(const mb::LoadedModel& model)
{
  for (const mb::LoadStage& stage : model.stages)
    if (stage.name == "worker")
    {
      const std::size_t at = stage.detail.find("peak ");
      return at == std::string::npos ? 0.0 : std::strtod(stage.detail.c_str() + at + 5, nullptr);
    }
  return 0.0;
}

std::string cacheOutcome(const mb::LoadedModel& model)
{
  for (const mb::LoadStage& stage : model.stages)
    if (stage.name == "cache")
      return stage.detail;
  return "";
}

bool sameModel(const mb::LoadedModel& a, const mb::LoadedModel& b)
{
  return a.mesh.size() == b.mesh.size() &&
         std::memcmp(a.mesh.triangles.data(), b.mesh.triangles.data(), a.mesh.size() * sizeof(mb::Triangle)) == 0 &&
         a.planes.size() == b.planes.size() && a.warnings == b.warnings && a.excluded_models == b.excluded_models &&
         a.format == b.format;
}
/// map_builder_cli beside this program (both are built into one folder), "" when it is not there.
std::string cliBesideBench()
{
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  const fs::path cli = self.parent_path() / "map_builder_cli";
  return !error && fs::exists(cli) ? cli.string() : "";
}

/// Times map_builder_cli from `world` to every map file, `runs` processes, each into `out`.
Timing timeCli(const std::string& cli, const std::string& world, const std::vector<std::string>& cache_args,
               const std::string& out, int runs, std::string& error)
{
  std::vector<std::string> argv = { cli, "--quiet", "--model", world, "--fit", core::formatRoundTrip(CLI_GRID_SIZE_M) };
  for (const std::string& arg :
       { std::string("--z-range"), core::formatRoundTrip(CLI_Z_MIN_M), core::formatRoundTrip(CLI_Z_MAX_M),
         std::string("--out"), out, std::string("--basename"), std::string("world") })
    argv.push_back(arg);
  argv.insert(argv.end(), cache_args.begin(), cache_args.end());
  return timeRuns(runs,
                  [&]()
                  {
                    const core::SubprocessResult run = core::runSubprocess(cli, argv);
                    if (!run.succeeded() && error.empty())
                      error = "map_builder_cli ended with " + run.describeEnd();
                  });
}
}  // namespace

WorldLoad measureWorldLoad(const WorldToLoad& world, int runs)
{
  WorldLoad result;
  result.world = world;
  const ModelPathForWorld model_path(world.gazebo_model_path);
  std::string folder = (fs::temp_directory_path() / "map_builder_bench_load_cache_XXXXXX").string();
  if (mkdtemp(&folder[0]) == nullptr)
  {
    result.error = "cannot create a folder for the load cache";
    return result;
  }
  mb::LoadCacheSettings cache;
  cache.directory = folder;
  try
  {
    progress("loading " + world.file + " with sdformat reading every include, without the load cache");
    mb::ModelLoadOptions sdformat_alone;
    sdformat_alone.read_includes_in_world = true;
    mb::LoadedModel reference;
    result.before = timeRuns(runs, [&]() { reference = mb::loadModel(world.file, {}, sdformat_alone); });
    result.before_stages = reference.timingSummary();
    progress("loading " + world.file + " without the load cache");
    mb::LoadedModel uncached;
    result.first = timeRuns(runs, [&]() { uncached = mb::loadModel(world.file); });
    result.first_stages = uncached.timingSummary();
    if (!sameModel(reference, uncached))
      result.error = "the load with placed includes differs from sdformat reading every include";
    result.triangles = uncached.mesh.size();
    result.warnings = uncached.warnings.size();
    progress("loading " + world.file + " through an empty load cache, then from it");
    mb::LoadedModel through;
    result.stored = timeRuns(1, [&]() { through = mb::loadModelCached(world.file, {}, {}, cache); });
    result.same_model = true;
    result.cached = timeRuns(runs,
                             [&]()
                             {
                               through = mb::loadModelCached(world.file, {}, {}, cache);
                               result.same_model = result.same_model && sameModel(through, uncached);
                             });
    progress("loading " + world.file + " in a load worker, without and through the load cache");
    mb::LoadedModel in_worker;
    const std::vector<mb::SceneEntry> scene = { { world.file, {} } };
    result.worker_first = timeRuns(
        runs, [&]()
        { in_worker = mb::loadSceneInWorker(scene, {}, "", mb::LoadCacheSettings::off(), mb::LoadWorkerSettings()); });
    result.worker_same_model = sameModel(in_worker, uncached);
    result.worker_peak_mib = workerPeakMib(in_worker);
    result.worker_cached =
        timeRuns(runs, [&]() { in_worker = mb::loadSceneInWorker(scene, {}, "", cache, mb::LoadWorkerSettings()); });
    result.worker_same_model = result.worker_same_model && sameModel(in_worker, uncached);
    result.cached_outcome = cacheOutcome(through);
    result.cached_stages = through.timingSummary();
    const bool hit = result.cached_outcome.compare(0, 5, "hit: ") == 0;
    if (!hit && result.error.empty())
      result.error = "a load through the cache did not hit: " + result.cached_outcome;
    if (hit)
      result.files = std::size_t(std::strtoul(result.cached_outcome.c_str() + 5, nullptr, 10));
  }
  catch (const mb::MapBuilderError& e)
  {
    result.error = e.what();
  }
  const std::string cli = cliBesideBench();
  if (cli.empty())
    result.cli_error = "no map_builder_cli beside map_builder_bench";
  else if (result.error.empty())
  {
    progress("map_builder_cli from " + world.file + " to every map file, without and through the load cache");
    const std::string out = folder + "/maps";
    const std::string cli_cache = folder + "/cli_cache";
    result.cli_first = timeCli(cli, world.file, { "--no-load-cache" }, out, runs, result.cli_error);
    timeCli(cli, world.file, { "--load-cache-dir", cli_cache }, out, 1, result.cli_error);  // fills the cache
    result.cli_cached = timeCli(cli, world.file, { "--load-cache-dir", cli_cache }, out, runs, result.cli_error);
  }
  std::error_code ignored;
  fs::remove_all(folder, ignored);
  return result;
}

}  // namespace map_builder::bench
