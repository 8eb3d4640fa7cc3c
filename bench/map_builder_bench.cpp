// map_builder_bench: times the FCL reference and the fast voxeliser, the 2D projection, the OctoMap
// build, the message serialisation and the whole set_grid path on real models, checks the fast
// voxeliser against the reference, times loading real worlds with and without the load cache, and
// compares every figure with the performance targets (doc/benchmark.md). No roscore needed. The cases live in
// cases.cpp; the measurement in measurement.cpp (timing.h, reference_check.cpp, memory_peaks.cpp in child processes,
// build_paths.cpp, load_timing.cpp); the report in text_report.cpp, targets.cpp, json_report.cpp and case_export.cpp.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "case_export.h"
#include "cases.h"
#include "json_report.h"
#include "load_timing.h"
#include "map_builder/build/map_building.h"
#include "map_builder/voxel/voxelizer.h"
#include "measurement.h"
#include "targets.h"
#include "text_report.h"

namespace
{
namespace fs = std::filesystem;
namespace mb = map_builder::core;
using namespace map_builder::bench;

const char* const USAGE =
    "usage: map_builder_bench [options]\n"
    "\n"
    "Times the FCL reference and the fast voxeliser, the 2D projection, the OctoMap build (and the\n"
    "updateNode-per-cell baseline), the message serialisation and the whole set_grid path, checks\n"
    "the fast voxeliser against the reference and prints the figures against the targets.\n"
    "Each grid is the model's bounds plus a margin, its origin (0.37, 0.61, 0.23) cell off the lattice.\n"
    "\n"
    "  --model FILE        a model to measure (repeatable; default: the sample world and every\n"
    "                      fixture in test/data that loads)\n"
    "  --cell G            a cell size in metres (repeatable; default 0.10 0.05 0.02)\n"
    "  --house             add the synthetic 20 m x 20 m x 3 m house at 0.05 m (10.2M cells) and\n"
    "                      0.02 m (155M cells)\n"
    "  --terrain           add the synthetic 300 m x 300 m outdoor terrain with 30 m of air at 0.1 m\n"
    "                      (2.7G cells: measured through the node's and the CLI's paths only)\n"
    "  --repo DIR          the map_builder checkout (default: $MAP_BUILDER_REPO, the current\n"
    "                      directory, or the source folder of the build folder holding this tool)\n"
    "  --runs N            runs per stage, medians printed (default 5; 3 with --quick; stages of\n"
    "                      microseconds repeat for 20 ms, up to 200 runs)\n"
    "  --threads N         worker threads, 0 = all cores (default 0)\n"
    "  --quick             fewer cases and a smaller reference sample (CI smoke)\n"
    "  --fast-only         time only the fast voxeliser (with --export-mesh, for scripts/bench_peers)\n"
    "  --max-cells N       skip model and fixture cases with more cells (default 60000000)\n"
    "  --json FILE         also write every figure as JSON\n"
    "  --export-mesh DIR   write each case's triangles (<case>.ply), grid (<case>.json), fast\n"
    "                      occupancy (<case>.occ, one byte per cell) and cases.json into DIR\n"
    "  --load-world FILE [PATH]  also time loading a real world (repeatable): without the load cache,\n"
    "                      into an empty one and from it; PATH is its GAZEBO_MODEL_PATH\n"
    "  --loads-only        time only the --load-world loads (no voxelisation cases)\n"
    "  --check             exit 1 when a measured target fails or the voxelisers disagree\n"
    "  --help              this text\n";

struct Settings
{
  CaseSelection cases;
  MeasureSettings measure;
  std::string json_path;
  std::string export_dir;
  std::vector<WorldToLoad> worlds;
  bool loads_only = false;
  bool runs_given = false;
  bool check = false;
};

int usageError(const std::string& reason)
{
  std::cerr << "map_builder_bench: " << reason << "\n(--help for the options)\n";
  return 2;
}

bool parseNumber(const std::string& text, double& value)
{
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return !text.empty() && end && *end == '\0' && std::isfinite(value);
}

}  // namespace

int main(int argc, char** argv)
{
  mb::keepFreedMemoryForReuse();  // as the node does at start-up: set_grid after set_grid reuses the heap
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() == 5 && args[0] == "--memory-child")
  {
    return memoryChild(args[1], args[2], std::atoi(args[3].c_str()), args[4]);
  }

  Settings settings;
  std::string repo_given;
  for (std::size_t n = 0; n < args.size(); ++n)
  {
    const std::string& arg = args[n];
    auto value = [&](std::string& out)
    {
      if (n + 1 >= args.size())
      {
        return false;
      }
      out = args[++n];
      return true;
    };
    std::string text;
    double number = 0.0;
    if (arg == "--help" || arg == "-h")
    {
      std::cout << USAGE;
      return 0;
    }
    else if (arg == "--model")
    {
      if (!value(text))
      {
        return usageError("--model needs a file");
      }
      settings.cases.models.push_back(text);
    }
    else if (arg == "--cell")
    {
      if (!value(text) || !parseNumber(text, number) || !(number > 0.0))
      {
        return usageError("--cell needs a cell size in metres > 0, got '" + text + "'");
      }
      settings.cases.cell_sizes.push_back(number);
    }
    else if (arg == "--repo")
    {
      if (!value(repo_given))
      {
        return usageError("--repo needs a directory");
      }
    }
    else if (arg == "--runs")
    {
      if (!value(text) || !parseNumber(text, number) || number < 1 || number != std::floor(number))
      {
        return usageError("--runs needs a whole number >= 1, got '" + text + "'");
      }
      settings.measure.runs = int(number);
      settings.runs_given = true;
    }
    else if (arg == "--threads")
    {
      if (!value(text) || !parseNumber(text, number) || number < 0 || number != std::floor(number))
      {
        return usageError("--threads needs a whole number >= 0, got '" + text + "'");
      }
      settings.measure.threads = int(number);
    }
    else if (arg == "--max-cells")
    {
      if (!value(text) || !parseNumber(text, number) || number < 1)
      {
        return usageError("--max-cells needs a number >= 1, got '" + text + "'");
      }
      settings.cases.max_cells = std::uint64_t(number);
    }
    else if (arg == "--json")
    {
      if (!value(settings.json_path))
      {
        return usageError("--json needs a file");
      }
    }
    else if (arg == "--export-mesh")
    {
      if (!value(settings.export_dir))
      {
        return usageError("--export-mesh needs a directory");
      }
    }
    else if (arg == "--quick")
    {
      settings.cases.quick = true;
    }
    else if (arg == "--house")
    {
      settings.cases.house = true;
    }
    else if (arg == "--terrain")
    {
      settings.cases.terrain = true;
    }
    else if (arg == "--fast-only")
    {
      settings.measure.fast_only = true;
    }
    else if (arg == "--load-world")
    {
      WorldToLoad world;
      if (!value(world.file))
      {
        return usageError("--load-world needs a world file");
      }
      if (n + 1 < args.size() && args[n + 1].rfind("--", 0) != 0)
      {
        world.gazebo_model_path = args[++n];
      }
      settings.worlds.push_back(world);
    }
    else if (arg == "--loads-only")
    {
      settings.loads_only = true;
    }
    else if (arg == "--check")
    {
      settings.check = true;
    }
    else
    {
      return usageError("unknown option '" + arg + "'");
    }
  }
  if (settings.cases.quick)
  {
    settings.measure.reference_sample = QUICK_REFERENCE_SAMPLE_CELLS;
    if (!settings.runs_given)
    {
      settings.measure.runs = 3;
    }
  }
  MeasureSettings& measure = settings.measure;
  measure.resolved_threads =
      measure.threads > 0 ? measure.threads : std::max(1, int(std::thread::hardware_concurrency()));
  settings.cases.repo = findRepo(repo_given);
  if (!isRepo(settings.cases.repo) && settings.cases.models.empty() && !settings.loads_only)
  {
    return usageError("no map_builder checkout at '" + settings.cases.repo + "' (" + SAMPLE_WORLD +
                      " missing): pass --repo DIR or set MAP_BUILDER_REPO");
  }
  if (!settings.export_dir.empty())
  {
    std::error_code error;
    fs::create_directories(settings.export_dir, error);
    if (error)
    {
      return usageError("cannot create '" + settings.export_dir + "': " + error.message());
    }
  }

  std::vector<CaseResult> results;
  std::vector<std::string> manifest;
  bool failed = false;
  for (const Case& c : settings.loads_only ? std::vector<Case>() : selectCases(settings.cases))
  {
    CaseResult r;
    r.c = c;
    r.cells = c.cells;
    r.skipped = c.unusable;
    if (!r.skipped.empty())
    {
      progress("skipped " + r.c.id + ": " + r.skipped);
      results.push_back(r);
      continue;
    }
    try
    {
      r = measureCase(measure, c);
      r.cells = c.cells;
      if (r.thread_differences)
      {
        r.notes.push_back("the fast voxeliser's grid depends on the thread count");
      }
      if (!settings.export_dir.empty() && r.skipped.empty())
      {
        // A large case's triangles and grid only: its occupancy would not fit.
        mb::VoxelizeOptions options;
        options.threads = measure.threads;
        const mb::DenseGrid grid = r.large ? mb::DenseGrid() : mb::FastVoxelizer().voxelize(*c.mesh, c.spec, options);
        manifest.push_back(exportCase(settings.export_dir, r, r.large ? nullptr : &grid));
      }
    }
    catch (const std::exception& e)
    {
      r.skipped = std::string("failed: ") + e.what();
      progress(r.c.id + " " + r.skipped);
      failed = true;
    }
    results.push_back(r);
  }

  std::vector<WorldLoad> loads;
  for (const WorldToLoad& world : settings.worlds)
  {
    loads.push_back(measureWorldLoad(world, measure.runs));
  }

  printPreamble(std::cout, results, measure.resolved_threads, measure.runs);
  if (!settings.loads_only)
  {
    printTables(std::cout, results, measure.resolved_threads, measure.fast_only);
  }
  printWorldLoads(std::cout, loads);

  std::vector<TargetLine> targets;
  if (!measure.fast_only)
  {
    targets = settings.loads_only ? std::vector<TargetLine>() : evaluateTargets(results);
    const std::vector<TargetLine> load_targets = worldLoadTargets(loads);
    targets.insert(targets.end(), load_targets.begin(), load_targets.end());
    printTargets(std::cout, targets);
    for (const TargetLine& t : targets)
    {
      failed = failed || t.status == "FAIL";
    }
  }
  for (const CaseResult& r : results)
  {
    failed = failed || r.mismatches() > 0 || r.thread_differences > 0;
  }

  if (!settings.json_path.empty() || !settings.export_dir.empty())
  {
    const std::string json = jsonReport(results, targets, measure.resolved_threads, measure.runs, measure.fast_only);
    if (!settings.json_path.empty())
    {
      std::ofstream out(settings.json_path);
      out << json;
      if (!out)
      {
        return usageError("cannot write '" + settings.json_path + "'");
      }
    }
    if (!settings.export_dir.empty())
    {
      std::ofstream out(fs::path(settings.export_dir) / "cases.json");
      out << exportManifest(manifest, measure.resolved_threads);
      std::ofstream bench(fs::path(settings.export_dir) / "bench.json");
      bench << json;
    }
  }
  std::cout.flush();
  return settings.check && failed ? 1 : 0;
}
