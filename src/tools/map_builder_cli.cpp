// map_builder_cli: builds every map of one grid from a model file without ROS and writes them as
// files (map_server PGM + YAML, OctoMap .bt/.ot, binvox, PNG), with the same core as the node.

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <new>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "map_builder/build/grid_fitting.h"
#include "map_builder/build/map_building.h"
#include "map_builder/io/map_files.h"
#include "map_builder/loaders/load_worker.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/loaders/scene.h"
#include "map_builder/map_builder_config.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"
#include "map_builder/util/text.h"
#include "map_builder/util/timing.h"

namespace
{
using map_builder::core::formatFixed;
using map_builder::core::formatRoundTrip;
using map_builder::core::GridSpec;
using map_builder::core::MapBuilderError;
using map_builder::core::secondsSince;

constexpr int EXIT_OK = 0;
constexpr int EXIT_FAILED = 1;
constexpr int EXIT_USAGE = 2;

const char* const USAGE =
    "usage: map_builder_cli --model FILE --grid OX OY OZ G NX NY HI LO --out DIR [options]\n"
    "       map_builder_cli --model FILE --fit CELL [--margin M] [--z-range LO HI] --out DIR [options]\n"
    "       map_builder_cli --add-model FILE X Y Z R P Y S [--add-model ...] --grid ... --out DIR [options]\n"
    "       map_builder_cli --load-only --model FILE [--strict] [--verbose] [--exclude-models ...]\n"
    "\n"
    "Builds the maps of one grid from an environment model, as map_builder's set_grid service does,\n"
    "and writes DIR/NAME.pgm + NAME.yaml (map_server), NAME.bt + NAME.ot (OctoMap), NAME.binvox\n"
    "(the dense 3D grid; left out for grids with a side over 2048 cells or built in tiles) and NAME.png\n"
    "(the 2D map).\n"
    "\n"
    "  --model FILE                  VRML97 (.wrl, .wrl.gz), a Gazebo world (.world, .sdf) or any mesh\n"
    "                                format assimp reads\n"
    "  --add-model FILE X Y Z R P Y S  one file of a composed scene (map_models) with its pose [m, rad]\n"
    "                                and scale; repeat for every file, instead of --model\n"
    "  --exclude-models A,B*         SDF models left out (names or glob patterns, comma-separated)\n"
    "  --geometry-source collision|visual  SDF geometry mapped (default collision)\n"
    "  --strict                      refuse a Gazebo world with a fault Gazebo tolerates (a mesh it\n"
    "                                cannot find or read, ...) instead of mapping the rest (strict_world)\n"
    "  --scene-name NAME             model name of the scene (default: the first file's stem)\n"
    "  --grid OX OY OZ G NX NY HI LO origin_x origin_y origin_z grid_size [m], grid_number_x\n"
    "                                grid_number_y grid_number_z_hi grid_number_z_lo (as SetGrid)\n"
    "  --fit CELL                    instead of --grid: the grid of CELL [m] fitted to the model's finite\n"
    "                                geometry, origin on the CELL lattice (as the fit_grid service)\n"
    "  --margin M                    --fit: free space around the geometry on every side [m] (default 0)\n"
    "  --z-range LO HI               --fit: the z range to cover [m] (default: the geometry's, with margin)\n"
    "  --origin-z Z                  --fit: origin_z, a multiple of CELL (default: from the ground plane)\n"
    "  --out DIR                     output directory, created if missing\n"
    "  --basename NAME               output file name without extension (default: the model's stem)\n"
    "  --model-pose X Y Z R P Y      model pose in the map frame [m, rad] (default 0 0 0 0 0 0)\n"
    "  --model-scale S               uniform scale applied before the pose (default 1)\n"
    "  --fill-interior               occupy cells enclosed by the model (default off)\n"
    "  --ground-clearance M          2D map: ignore the model below origin_z + M [m] (default 0)\n"
    "  --projection-max-height M     2D map: ignore the model above origin_z + M [m] (default 0 = none)\n"
    "  --max-cells N                 largest grid accepted (default 500000000)\n"
    "  --max-dense-cells N           larger grids are built tile by tile, without the dense grid\n"
    "                                (no .binvox, no --fill-interior; default 268435456)\n"
    "  --threads N                   voxeliser threads, 0 = one per core (default 0)\n"
    "  --no-load-cache               read every file of the model, keep nothing (load_cache: false)\n"
    "  --load-cache-dir DIR          the load cache's folder (default: map_builder/load_cache in\n"
    "                                $XDG_CACHE_HOME, else in $ROS_HOME, else in ~/.cache)\n"
    "  --load-cache-max-mb N         the load cache's size in MiB, least recently used out first (default 1024)\n"
    "  --no-load-worker              run the model parsers in this process (load_in_worker: false)\n"
    "  --load-memory-limit-mb N      the load worker's address space in MiB (default 4096)\n"
    "  --load-time-limit S           the longest a load may take [s] (default 120)\n"
    "  --load-output-limit-mb N      the largest model the load worker may hand back, in MiB (default 2048)\n"
    "  --verbose                     list every load warning (by default they are counted)\n"
    "  --load-only                   only load the model: print its summary, load time and warnings\n"
    "                                (no --grid, no --out; exit 0 loaded, 1 refused)\n"
    "  --quiet                       print only errors\n"
    "  --help                        this text\n"
    "\n"
    "Options set the map_builder parameters of the same name (model_pose, fill_interior, ...).\n"
    "A FILE that does not exist, such as worlds/empty.world, is looked up as gzserver looks up its\n"
    "world: in GAZEBO_RESOURCE_PATH and the gazebo_media_path exports of the ROS_PACKAGE_PATH packages.\n"
    "A progress bar is shown on a terminal for builds longer than a second.\n"
    "Exit status: 0 maps written, 1 the model could not be loaded or a map not built or written,\n"
    "2 usage error (unknown option, missing or malformed value, invalid grid or parameter, a refused\n"
    "fit: its message names the cell count and the finest cell that fits).\n";

const char* const GRID_FIELDS[8] = { "origin_x",      "origin_y",      "origin_z",         "grid_size",
                                     "grid_number_x", "grid_number_y", "grid_number_z_hi", "grid_number_z_lo" };
const char* const POSE_FIELDS[6] = { "x", "y", "z", "roll", "pitch", "yaw" };

/// A command-line mistake; main() prints it with the usage hint and exits with EXIT_USAGE.
struct UsageError
{
  std::string message;
};

/// What the command line asks for.
struct Options
{
  std::string model;
  std::string out;
  std::string basename;
  bool has_grid = false;
  GridSpec grid;
  bool has_fit = false;  ///< --fit: `grid` is fitted after loading
  map_builder::core::GridFitRequest fit;
  map_builder::core::MapBuilderConfig config;
  bool quiet = false;
  bool verbose = false;
  bool load_only = false;
};

std::string describe(const std::string& option, const std::string& field)
{
  return field.empty() ? option : option + " " + field;
}

double parseDouble(const std::string& option, const std::string& field, const std::string& text)
{
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  const std::string shown = "'" + map_builder::core::clipped(text) + "'";
  if (text.empty() || end != text.c_str() + text.size() || std::isspace(static_cast<unsigned char>(text[0])))
    throw UsageError{ describe(option, field) + ": " + shown + " is not a number" };
  // strtod sets ERANGE for an overflow (then inf) and for a number below the smallest normal
  // double, such as 4e-320: that one is finite, read as the nearest double as Python, YAML and
  // rosparam read it.
  if (!std::isfinite(value))
    throw UsageError{ describe(option, field) + ": " + shown + " is not a finite number" };
  return value;
}

long long parseInteger(const std::string& option, const std::string& field, const std::string& text, long long min,
                       long long max)
{
  errno = 0;
  char* end = nullptr;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || std::isspace(static_cast<unsigned char>(text[0])))
    throw UsageError{ describe(option, field) + ": '" + map_builder::core::clipped(text) + "' is not an integer" };
  if (errno == ERANGE || value < min || value > max)
    throw UsageError{ describe(option, field) + ": " + map_builder::core::clipped(text) + " is out of range [" +
                      std::to_string(min) + ", " + std::to_string(max) + "]" };
  return value;
}

/// "<p> is a symbolic link to <target>, which does not exist" for the first such part of `path`, else "".
std::string danglingLinkIn(const std::string& path)
{
  namespace fs = std::filesystem;
  fs::path prefix;
  for (const fs::path& part : fs::path(path))
  {
    prefix /= part;
    std::error_code error;
    if (!fs::is_symlink(fs::symlink_status(prefix, error)) || fs::exists(prefix, error))
      continue;
    const fs::path target = fs::read_symlink(prefix, error);
    return prefix.string() + " is a symbolic link to " +
           (error ? std::string("a target it cannot read") : target.string()) +
           ", which does not exist; create that folder (or give the folder itself as --out)";
  }
  return "";
}

Options parseArguments(const std::vector<std::string>& args)
{
  Options options;
  std::vector<std::string> seen;
  for (std::size_t a = 0; a < args.size(); ++a)
  {
    const std::string& option = args[a];
    if (option != "--add-model" && std::find(seen.begin(), seen.end(), option) != seen.end())
      throw UsageError{ option + " is given more than once" };
    seen.push_back(option);
    // Takes the option's n values; a following "--option" means the values are missing (a
    // negative number has a single dash, so "--grid -3.25 ..." still works).
    auto values = [&](std::size_t n, const char* what)
    {
      std::vector<std::string> taken;
      while (taken.size() < n && a + 1 < args.size() && args[a + 1].rfind("--", 0) != 0)
        taken.push_back(args[++a]);
      if (taken.size() < n)
        throw UsageError{ option + " needs " + what + ", got " +
                          (taken.empty() ? std::string("nothing") : std::to_string(taken.size()) + " value(s)") };
      return taken;
    };
    if (option == "--model")
      options.model = values(1, "a file")[0];
    else if (option == "--add-model")
    {
      const std::vector<std::string> v = values(8, "8 values: FILE X Y Z ROLL PITCH YAW SCALE");
      map_builder::core::SceneEntry entry;
      entry.file = v[0];
      for (int c = 0; c < 6; ++c)
        entry.placement.pose[c] = parseDouble(option, POSE_FIELDS[c], v[std::size_t(1 + c)]);
      entry.placement.scale = parseDouble(option, "scale", v[7]);
      options.config.map_models.push_back(entry);
    }
    else if (option == "--exclude-models")
    {
      std::istringstream list(values(1, "a comma-separated list")[0]);
      for (std::string pattern; std::getline(list, pattern, ',');)
        options.config.model_options.exclude_models.push_back(pattern);
    }
    else if (option == "--geometry-source")
    {
      const std::string source = values(1, "collision or visual")[0];
      if (source != "collision" && source != "visual")
        throw UsageError{ option + ": '" + source + "' is not collision or visual" };
      options.config.model_options.geometry_source = map_builder::core::parseGeometrySource(source);
    }
    else if (option == "--scene-name")
      options.config.scene_name = values(1, "a name")[0];
    else if (option == "--out")
      options.out = values(1, "a directory")[0];
    else if (option == "--basename")
      options.basename = values(1, "a name")[0];
    else if (option == "--grid")
    {
      const std::vector<std::string> v = values(8, "8 values: OX OY OZ G NX NY HI LO");
      GridSpec& g = options.grid;
      g.origin_x = parseDouble(option, GRID_FIELDS[0], v[0]);
      g.origin_y = parseDouble(option, GRID_FIELDS[1], v[1]);
      g.origin_z = parseDouble(option, GRID_FIELDS[2], v[2]);
      g.grid_size = parseDouble(option, GRID_FIELDS[3], v[3]);
      std::int16_t* counts[4] = { &g.grid_number_x, &g.grid_number_y, &g.grid_number_z_hi, &g.grid_number_z_lo };
      for (int c = 0; c < 4; ++c)
        *counts[c] = std::int16_t(parseInteger(option, GRID_FIELDS[4 + c], v[std::size_t(4 + c)],
                                               std::numeric_limits<std::int16_t>::min(),
                                               std::numeric_limits<std::int16_t>::max()));
      options.has_grid = true;
    }
    else if (option == "--fit")
    {
      options.fit.grid_size = parseDouble(option, "", values(1, "a cell size")[0]);
      options.has_fit = true;
    }
    else if (option == "--margin")
      options.fit.margin_m = parseDouble(option, "", values(1, "a number")[0]);
    else if (option == "--z-range")
    {
      const std::vector<std::string> v = values(2, "2 values: LO HI");
      options.fit.z_min = parseDouble(option, "LO", v[0]);
      options.fit.z_max = parseDouble(option, "HI", v[1]);
    }
    else if (option == "--origin-z")
      options.fit.origin_z = parseDouble(option, "", values(1, "a number")[0]);
    else if (option == "--model-pose")
    {
      const std::vector<std::string> v = values(6, "6 values: X Y Z ROLL PITCH YAW");
      for (int c = 0; c < 6; ++c)
        options.config.placement.pose[c] = parseDouble(option, POSE_FIELDS[c], v[std::size_t(c)]);
    }
    else if (option == "--model-scale")
      options.config.placement.scale = parseDouble(option, "", values(1, "a number")[0]);
    else if (option == "--fill-interior")
      options.config.fill_interior = true;
    else if (option == "--ground-clearance")
      options.config.ground_clearance = parseDouble(option, "", values(1, "a number")[0]);
    else if (option == "--projection-max-height")
      options.config.projection_max_height = parseDouble(option, "", values(1, "a number")[0]);
    else if (option == "--max-cells")
      options.config.max_cells =
          std::uint64_t(parseInteger(option, "", values(1, "a number")[0], 1, std::numeric_limits<long long>::max()));
    else if (option == "--max-dense-cells")
      options.config.max_dense_cells =
          std::uint64_t(parseInteger(option, "", values(1, "a number")[0], 1, std::numeric_limits<long long>::max()));
    else if (option == "--threads")
      options.config.threads = int(parseInteger(option, "", values(1, "a number")[0], 0, 4096));
    else if (option == "--no-load-cache")
      options.config.load_cache.enabled = false;
    else if (option == "--load-cache-dir")
      options.config.load_cache.directory = values(1, "a directory")[0];
    else if (option == "--load-cache-max-mb")
      options.config.load_cache.max_mb =
          parseInteger(option, "", values(1, "a number")[0], 1, map_builder::core::MAX_LOAD_CACHE_MAX_MB);
    else if (option == "--no-load-worker")
      options.config.load_worker.enabled = false;
    else if (option == "--load-memory-limit-mb")
      options.config.load_worker.memory_limit_mb =
          parseInteger(option, "", values(1, "a number")[0], 256, map_builder::core::MAX_LOAD_LIMIT_MB);
    else if (option == "--load-time-limit")
      options.config.load_worker.time_limit_s = parseDouble(option, "", values(1, "a number")[0]);
    else if (option == "--load-output-limit-mb")
      options.config.load_worker.output_limit_mb =
          parseInteger(option, "", values(1, "a number")[0], 1, map_builder::core::MAX_LOAD_LIMIT_MB);
    else if (option == "--quiet")
      options.quiet = true;
    else if (option == "--verbose")
      options.verbose = true;
    else if (option == "--strict")
      options.config.model_options.strict_world = true;
    else if (option == "--load-only")
      options.load_only = true;
    else
      throw UsageError{ "unknown option '" + option + "'" };
  }
  if (options.model.empty() && options.config.map_models.empty())
    throw UsageError{ "--model (or --add-model) is required" };
  if (!options.model.empty() && !options.config.map_models.empty())
    throw UsageError{ "give either --model or --add-model, not both" };
  if (options.load_only)
  {
    if (options.has_grid || options.has_fit || !options.out.empty())
      throw UsageError{ "--load-only builds no map: it takes no --grid, --fit or --out" };
  }
  else
  {
    if (options.has_grid == options.has_fit)
      throw UsageError{ options.has_grid ? "give either --grid or --fit, not both" : "--grid (or --fit) is required" };
    if (options.out.empty())
      throw UsageError{ "--out is required" };
  }
  for (const char* fit_option : { "--margin", "--z-range", "--origin-z" })
    if (!options.has_fit && std::find(seen.begin(), seen.end(), fit_option) != seen.end())
      throw UsageError{ std::string(fit_option) + " needs --fit" };
  if (options.quiet && options.verbose)
    throw UsageError{ "give either --quiet or --verbose, not both" };
  options.model = options.model.empty() ? "" : map_builder::core::resolveModelFileName(options.model);
  for (map_builder::core::SceneEntry& entry : options.config.map_models)
    entry.file = map_builder::core::resolveModelFileName(entry.file);
  options.config.map_model = options.model;
  if (options.basename.empty())
    options.basename = !options.config.scene_name.empty()
                           ? options.config.scene_name
                           : map_builder::core::modelNameFromPath(options.config.sceneEntries().front().file);
  return options;
}

/// A one-line status on stderr (a terminal only): the voxeliser's progress bar, then the later
/// stages, which report no progress (a tiled build's bar covers every stage). Nothing is drawn
/// during the first second of a build.
class ProgressLine
{
public:
  ProgressLine(bool enabled, bool tiled) : enabled_(enabled), tiled_(tiled) {}

  void voxelizing(double fraction)
  {
    const auto now = std::chrono::steady_clock::now();
    if (!enabled_ || now - start_ < std::chrono::seconds(1) || (fraction < 1.0 && now - drawn_ < DRAW_INTERVAL))
      return;
    constexpr int WIDTH = 40;
    fraction = std::clamp(fraction, 0.0, 1.0);
    const int filled = int(fraction * WIDTH);
    std::string text = std::string(tiled_ ? "building tile by tile [" : "voxelizing [") +
                       std::string(std::size_t(filled), '#') + std::string(std::size_t(WIDTH - filled), ' ') + "] " +
                       std::to_string(int(fraction * 100.0)) + "%";
    if (fraction >= 1.0)
      text += tiled_ ? ", joining the OctoMap ..." : ", building the 2D map and the OctoMap ...";
    draw(text);
    drawn_ = now;
  }

  /// Shows a stage that reports no progress, once the build has taken more than a second.
  void stage(const std::string& text)
  {
    if (enabled_ && (shown_ || std::chrono::steady_clock::now() - start_ >= std::chrono::seconds(1)))
      draw(text);
  }

  /// Erases the line (the summary that follows gives every stage's time).
  void clear()
  {
    if (shown_)
      std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
    shown_ = false;
  }

private:
  static constexpr std::chrono::milliseconds DRAW_INTERVAL{ 100 };

  void draw(const std::string& text)
  {
    std::fprintf(stderr, "\r\033[K%s", text.c_str());
    std::fflush(stderr);
    shown_ = true;
  }

  bool enabled_;
  bool tiled_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point drawn_;
  bool shown_ = false;
};

std::string seconds(double value)
{
  return formatFixed(value, 3) + " s";
}

int fail(const std::string& message)
{
  std::cerr << "map_builder_cli: " << message << "\n";
  return EXIT_FAILED;
}

/// The load warnings on stderr: every one with --verbose, else their count (none with --quiet).
void reportWarnings(const Options& options, const map_builder::core::LoadedModel& model)
{
  if (options.verbose)
    for (const std::string& warning : model.warnings)
      std::cerr << "map_builder_cli: warning: " << warning << "\n";
  else if (!options.quiet && !model.warnings.empty())
    std::cerr << "map_builder_cli: warning: " << model.warnings.size()
              << " load warning(s): the model is mapped without what they name (--verbose lists them)\n";
}

/// --load-only: the model's summary, load stages and warnings, nothing built.
int loadOnly(const Options& options)
{
  map_builder::core::LoadedModel model;
  try
  {
    model = map_builder::core::loadSceneInWorker(options.config.sceneEntries(), options.config.model_options,
                                                 options.config.scene_name, options.config.load_cache,
                                                 options.config.load_worker);
  }
  catch (const MapBuilderError& e)
  {
    return fail(e.what());
  }
  reportWarnings(options, model);
  std::cout << "model     " << model.summary() << "\n"
            << "load      " << model.timingSummary() << "\n"
            << "warnings  " << model.warnings.size() << "\n";
  std::cout.flush();
  return std::cout ? EXIT_OK : fail("cannot write to standard output");
}

int run(const Options& options)
{
  if (options.load_only)
    return loadOnly(options);
  GridSpec spec = options.grid;
  const map_builder::core::MapBuilderConfig& config = options.config;

  // Fail on an unusable output directory before a possibly long build, not after it.
  std::error_code error;
  std::filesystem::create_directories(options.out, error);
  if (error)
  {
    // create_directories(), like mkdir -p, does not follow a link to a folder that does not
    // exist, and says only "File exists": name the link and where it points.
    const std::string dangling = danglingLinkIn(options.out);
    return fail("cannot create output directory " + options.out + ": " +
                (dangling.empty() ? error.message() : dangling));
  }
  if (!std::filesystem::is_directory(options.out, error))
    return fail("output directory " + options.out + " is not a directory");

  auto start = std::chrono::steady_clock::now();
  map_builder::core::LoadedModel model;
  try
  {
    model = map_builder::core::loadSceneInWorker(config.sceneEntries(), config.model_options, config.scene_name,
                                                 config.load_cache, config.load_worker);
  }
  catch (const MapBuilderError& e)
  {
    return fail(e.what());
  }
  const double load_seconds = secondsSince(start);
  map_builder::core::releaseFreedMemory();
  reportWarnings(options, model);
  std::string fit_summary;
  if (options.has_fit)
  {
    try
    {
      const map_builder::core::FittedGrid fit =
          map_builder::core::fitGrid(model, options.fit, config.ground_clearance, config.max_cells);
      spec = fit.spec;
      fit_summary = fit.summary();
    }
    catch (const MapBuilderError& e)
    {
      // A refused fit is a request that cannot be met, like an invalid --grid.
      std::cerr << "map_builder_cli: " << e.what() << "\n";
      return EXIT_USAGE;
    }
  }

  map_builder::core::BuildOptions build;
  build.voxelize.fill_interior = config.fill_interior;
  build.voxelize.threads = config.threads;
  build.projection.ground_clearance_m = config.ground_clearance;
  build.projection.max_height_m = config.projection_max_height;
  build.max_cells = config.max_cells;
  build.max_dense_cells = config.max_dense_cells;
  if (options.has_fit)
  {
    try
    {
      map_builder::core::checkBuild(spec, build);
    }
    catch (const MapBuilderError& e)
    {
      std::cerr << "map_builder_cli: " << e.what() << "\n";
      return EXIT_USAGE;
    }
  }
  // The .ot is written from the binary payload as it is made: the full one is never held.
  build.octomap_full = false;
  const bool tiled = map_builder::core::buildsInTiles(spec, build.max_dense_cells);
  ProgressLine progress(!options.quiet && isatty(STDERR_FILENO), tiled);
  build.voxelize.progress = [&progress](double fraction) { progress.voxelizing(fraction); };

  map_builder::core::BuiltMaps maps;
  try
  {
    map_builder::core::TriangleMesh with_planes;
    maps = map_builder::core::buildMaps(map_builder::core::meshForGrid(model, spec, with_planes), spec, build);
  }
  catch (const MapBuilderError& e)
  {
    progress.clear();
    return fail(e.what());
  }
  catch (const std::bad_alloc&)
  {
    progress.clear();
    return fail("out of memory building the " + std::to_string(spec.cellCount()) + "-cell grid");
  }

  progress.stage("writing the map files ...");
  start = std::chrono::steady_clock::now();
  const std::uint64_t occupied_3d = maps.occupied_3d, occupied_2d = maps.occupied_2d;
  const double voxelize_seconds = maps.voxelize_seconds, project_seconds = maps.project_seconds,
               octomap_seconds = maps.octomap_seconds;
  std::vector<std::string> files;
  try
  {
    // Each map is freed once its files are written.
    files = map_builder::core::writeAllMapFiles(options.out, options.basename, std::move(maps));
  }
  catch (const MapBuilderError& e)
  {
    progress.clear();
    return fail(e.what());
  }
  progress.clear();
  const double write_seconds = secondsSince(start);

  if (options.quiet)
    return EXIT_OK;
  if (!map_builder::core::isLatticeAligned(spec))
    std::cerr << "map_builder_cli: warning: the origin is not a multiple of grid_size " << spec.grid_size
              << ": the OctoMap (.bt, .ot) lattice is shifted from the grid by less than half a cell; the .binvox,"
                 " .pgm and .png are exact\n";
  std::cout << "model     " << model.summary() << "\n"
            << "load      " << model.timingSummary() << "\n";
  if (options.has_fit)
    std::cout << "fit       " << fit_summary << "\n"
              << "          (--grid " << formatRoundTrip(spec.origin_x) << " " << formatRoundTrip(spec.origin_y) << " "
              << formatRoundTrip(spec.origin_z) << " " << formatRoundTrip(spec.grid_size) << " " << spec.grid_number_x
              << " " << spec.grid_number_y << " " << spec.grid_number_z_hi << " " << spec.grid_number_z_lo << ")\n";
  if (!model.warnings.empty())
    std::cout << "warnings  " << model.warnings.size() << (options.verbose ? "" : " (--verbose lists them)") << "\n";
  std::cout << "grid      " << spec.toString() << ", " << spec.cellCount() << " cells\n"
            << "occupied  3D " << occupied_3d << " of " << spec.cellCount() << " cells, 2D " << occupied_2d << " of "
            << spec.layerCellCount() << " cells\n"
            << "time      load " << seconds(load_seconds) << ", voxelize " << seconds(voxelize_seconds) << ", project "
            << seconds(project_seconds) << ", octomap " << seconds(octomap_seconds) << ", write "
            << seconds(write_seconds) << "\n";
  for (std::size_t f = 0; f < files.size(); ++f)
    std::cout << (f == 0 ? "files     " : "          ") << files[f] << "\n";
  const int dim = map_builder::core::binvoxDimension(spec);
  if (tiled)
    std::cout << "          (no .binvox: the grid was built tile by tile, having more than max_dense_cells = "
              << config.max_dense_cells << " cells)\n";
  else if (dim > map_builder::core::MAX_BINVOX_DIM)
    std::cout << "          (no .binvox: its cube would be " << dim << "^3 voxels, over the limit of "
              << map_builder::core::MAX_BINVOX_DIM << "^3)\n";
  std::cout.flush();
  if (!std::cout)
    return fail("cannot write to standard output");
  return EXIT_OK;
}

}  // namespace

int main(int argc, char** argv)
{
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (std::any_of(args.begin(), args.end(), [](const std::string& a) { return a == "--help" || a == "-h"; }))
  {
    std::cout << USAGE;
    std::cout.flush();
    return std::cout ? EXIT_OK : EXIT_FAILED;
  }
  Options options;
  try
  {
    options = parseArguments(args);
    options.config.validate();
    if (options.has_fit)
      options.fit.validate();
    else if (options.has_grid)
    {
      // A fitted grid is checked once it is fitted.
      map_builder::core::BuildOptions build;
      build.max_cells = options.config.max_cells;
      build.max_dense_cells = options.config.max_dense_cells;
      build.voxelize.fill_interior = options.config.fill_interior;
      map_builder::core::checkBuild(options.grid, build);
    }
    map_builder::core::validateMapBasename(options.basename);
  }
  catch (const UsageError& e)
  {
    std::cerr << "map_builder_cli: " << e.message << "\n"
              << "usage: map_builder_cli --model FILE (--grid OX OY OZ G NX NY HI LO | --fit CELL) --out DIR [options]"
                 "   (--help for details)\n";
    return EXIT_USAGE;
  }
  catch (const MapBuilderError& e)
  {
    std::cerr << "map_builder_cli: " << e.what() << "\n";
    return EXIT_USAGE;
  }
  return run(options);
}
