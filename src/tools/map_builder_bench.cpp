// map_builder_bench: times the FCL reference and the fast voxeliser, the 2D projection, the OctoMap
// build, the message serialisation and the whole set_grid path on real models, checks the fast
// voxeliser against the reference, and compares every figure with the performance targets
// (README, "Benchmark"). No roscore needed.

#include "map_builder/core/dense_grid.h"
#include "map_builder/core/errors.h"
#include "map_builder/core/grid_spec.h"
#include "map_builder/core/map_building.h"
#include "map_builder/core/model_loader.h"
#include "map_builder/core/octomap_conversion.h"
#include "map_builder/core/projection_2d.h"
#include "map_builder/core/triangle_mesh.h"
#include "map_builder/core/voxelizer.h"
#include "map_builder/ros/msg_conversions.h"
#include "map_builder/ros/serialized_messages.h"
#include "map_builder/ros/set_grid_messages.h"

#include <octomap/OcTree.h>

#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace
{
namespace fs = std::filesystem;
namespace mb = map_builder::core;
namespace mr = map_builder;
using Clock = std::chrono::steady_clock;

constexpr const char* SAMPLE_WORLD = "models/EnvSampleWithBumpAndObstacle.wrl";
constexpr const char* FIXTURE_DIR = "test/data";
constexpr const char* HOUSE_SOURCE = "house";
const std::vector<double> DEFAULT_CELL_SIZES = { 0.10, 0.05, 0.02 };
constexpr double HOUSE_CELL_M = 0.05;

/// Grids up to this size are voxelised whole by the reference; larger ones are sampled.
constexpr std::uint64_t FULL_REFERENCE_MAX_CELLS = 200000;
constexpr std::size_t REFERENCE_SAMPLE_CELLS = 200000;
constexpr std::size_t QUICK_REFERENCE_SAMPLE_CELLS = 20000;
/// FCL's contact tolerance; SPEC section 2 allows differences only this close to touching [m].
constexpr double FCL_TOLERANCE_M = 1e-6;
constexpr std::size_t MAX_LISTED_MISMATCHES = 1000;
constexpr std::size_t MAX_NOTED_MISMATCHES = 5;
/// A stage whose first run takes longer than this is run once (the median of one run).
constexpr double LONG_RUN_S = 10.0;
/// Stages faster than this in all their runs get more runs (bench_peers times Open3D the same way).
constexpr double SHORT_STAGE_S = 0.02;
constexpr int MAX_SHORT_RUNS = 200;
/// The grid origin sits this fraction of a cell off the g lattice (SPEC section 2, generic position).
// Different shifts per axis: with one shift on all three, an edge along x = y through cell
// corners stays on the lattice (the tests use the same generic position).
constexpr double LATTICE_SHIFT[3] = { 0.37, 0.61, 0.23 };
/// Cases above this many cells are skipped (time and memory on a 2-core, 24 GB machine).
constexpr std::uint64_t DEFAULT_MAX_BENCH_CELLS = 60000000;

// Targets.
constexpr double TARGET_REFERENCE_SPEEDUP = 1000.0;
constexpr std::uint64_t REFERENCE_TARGET_MIN_CELLS = 1000000;
constexpr double TARGET_SETGRID_OVER_VOXELIZE = 3.0;
constexpr std::uint64_t SETGRID_TARGET_MIN_CELLS = 10000000;
constexpr double TARGET_OCTOMAP_SPEEDUP = 20.0;
constexpr double MEMORY_BYTES_PER_CELL = 2.0;
constexpr double MEMORY_SLACK_BYTES = 64.0 * 1024.0 * 1024.0;
constexpr double TARGET_PER_CELL_GROWTH = 1.0;
constexpr double LINEARITY_COARSE_M = 0.05;
constexpr double LINEARITY_FINE_M = 0.02;

constexpr double MIB = 1024.0 * 1024.0;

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
    "  --house             add the synthetic 20 m x 20 m x 3 m house at 0.05 m (10.2M cells)\n"
    "  --repo DIR          the map_builder checkout (default: $MAP_BUILDER_REPO, the current\n"
    "                      directory, or the source folder of the build folder holding this tool)\n"
    "  --runs N            runs per stage, medians printed (default 5; 3 with --quick; stages of\n"
    "                      microseconds repeat for 20 ms, up to 200 runs)\n"
    "  --threads N         worker threads, 0 = all cores (default 0)\n"
    "  --quick             fewer cases and a smaller reference sample (CI smoke)\n"
    "  --fast-only         time only the fast voxeliser (with --export-mesh, for scripts/bench_peers)\n"
    "  --max-cells N       skip cases with more cells (default 60000000)\n"
    "  --json FILE         also write every figure as JSON\n"
    "  --export-mesh DIR   write each case's triangles (<case>.ply), grid (<case>.json), fast\n"
    "                      occupancy (<case>.occ, one byte per cell) and cases.json into DIR\n"
    "  --check             exit 1 when a measured target fails or the voxelisers disagree\n"
    "  --help              this text\n";

// ------------------------------------------------------------------------------------------ timing

double secondsSince(Clock::time_point start)
{
  return std::chrono::duration<double>(Clock::now() - start).count();
}

struct Timing
{
  std::vector<double> seconds;
  bool single_long_run = false;  // stopped after one run longer than LONG_RUN_S

  bool measured() const { return !seconds.empty(); }
  double median() const
  {
    if (seconds.empty())
    {
      return 0.0;
    }
    std::vector<double> sorted = seconds;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t n = sorted.size();
    return n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  }
};

/// Runs `body` up to `runs` times; a first run longer than LONG_RUN_S is enough on its own.
template <typename Body>
Timing timeRuns(int runs, Body body)
{
  Timing timing;
  double total = 0.0;
  // A stage of microseconds is repeated until SHORT_STAGE_S have passed (up to MAX_SHORT_RUNS runs),
  // so that one scheduler hiccup on these VMs is not its median.
  for (int r = 0; r < runs || (runs > 1 && total < SHORT_STAGE_S && r < MAX_SHORT_RUNS); ++r)
  {
    const Clock::time_point start = Clock::now();
    body();
    timing.seconds.push_back(secondsSince(start));
    total += timing.seconds.back();
    if (r == 0 && runs > 1 && timing.seconds[0] > LONG_RUN_S)
    {
      timing.single_long_run = true;
      break;
    }
  }
  return timing;
}

// ------------------------------------------------------------------------------------------ memory

/// A "VmXXX:" field of /proc/self/status in bytes, or -1.
double procStatusBytes(const char* field)
{
  std::ifstream status("/proc/self/status");
  std::string line;
  const std::size_t length = std::strlen(field);
  while (std::getline(status, line))
  {
    if (line.compare(0, length, field) == 0 && line.size() > length && line[length] == ':')
    {
      return std::atof(line.c_str() + length + 1) * 1024.0;
    }
  }
  return -1.0;
}

/// Resets VmHWM to the current RSS (Linux >= 4.0), so the peak seen afterwards is this stage's.
bool resetPeakRss()
{
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.flush();
  return bool(clear);
}

double maxRssBytes()
{
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) * 1024.0;
}

/// Peak and live RSS above the baseline after one stage of the set_grid path.
struct StagePeak
{
  std::string name;
  double peak_bytes = 0.0;
  double live_bytes = 0.0;
};

struct MemoryResult
{
  bool measured = false;
  std::string error;
  bool peak_reset = false;  // false: the peak may include the model loader's own peak
  double model_bytes = 0.0;
  double baseline_bytes = 0.0;  // RSS with the model loaded, before the set_grid path
  double peak_bytes = 0.0;      // peak RSS during the set_grid path
  double budget_bytes = 0.0;    // model + 2 bytes/cell + 64 MiB
  std::vector<StagePeak> stages;  // the same stages run one by one
  double grid_bytes = 0.0, octomap_binary_bytes = 0.0, octomap_full_bytes = 0.0, marker_bytes = 0.0;

  double deltaBytes() const { return peak_bytes - baseline_bytes; }
  bool withinBudget() const { return deltaBytes() <= budget_bytes; }
};

double memoryBudgetBytes(double model_bytes, std::uint64_t cells)
{
  return model_bytes + MEMORY_BYTES_PER_CELL * double(cells) + MEMORY_SLACK_BYTES;
}

// ------------------------------------------------------------------------------------------ house

/// Adds a box as 12+ triangles: every face split into near-square pieces of at most `max_edge`,
/// as a mesh exported from a modelling tool would be, so triangles stay small and many.
void addBox(mb::TriangleMesh& mesh, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double max_edge)
{
  for (int a = 0; a < 3; ++a)
  {
    const int u = (a + 1) % 3, v = (a + 2) % 3;
    const int nu = std::max(1, int(std::ceil((hi[u] - lo[u]) / max_edge - 1e-9)));
    const int nv = std::max(1, int(std::ceil((hi[v] - lo[v]) / max_edge - 1e-9)));
    for (int side = 0; side < 2; ++side)
    {
      auto point = [&](int iu, int iv) {
        Eigen::Vector3d p;
        p[a] = side ? hi[a] : lo[a];
        p[u] = lo[u] + (hi[u] - lo[u]) * double(iu) / double(nu);
        p[v] = lo[v] + (hi[v] - lo[v]) * double(iv) / double(nv);
        return p;
      };
      for (int iu = 0; iu < nu; ++iu)
      {
        for (int iv = 0; iv < nv; ++iv)
        {
          const Eigen::Vector3d p00 = point(iu, iv), p10 = point(iu + 1, iv), p11 = point(iu + 1, iv + 1),
                                p01 = point(iu, iv + 1);
          // Outward normals: u x v points along +a.
          if (side)
          {
            mesh.triangles.push_back({ p00, p10, p11 });
            mesh.triangles.push_back({ p00, p11, p01 });
          }
          else
          {
            mesh.triangles.push_back({ p00, p11, p10 });
            mesh.triangles.push_back({ p00, p01, p11 });
          }
        }
      }
    }
  }
}

/**
 * A synthetic single-storey house, 20 m x 20 m x 3 m: a floor slab, exterior walls with an
 * entrance, interior walls with doors forming 12 rooms, and furniture in each room; about 17k
 * triangles. Deterministic (a fixed LCG places the furniture).
 */
mb::TriangleMesh makeHouse()
{
  constexpr double SIZE = 20.0, HEIGHT = 3.0, SLAB = 0.1, OUTER = 0.2, INNER = 0.1, INNER_TOP = 2.7;
  constexpr double DOOR_HALF_WIDTH = 0.45, DOOR_TOP = SLAB + 2.1, MAX_EDGE = 0.6;
  mb::TriangleMesh mesh;
  auto box = [&](double x0, double y0, double z0, double x1, double y1, double z1) {
    addBox(mesh, Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1), MAX_EDGE);
  };
  // A wall along x (axis 0) or y (axis 1) from `from` to `to`, `across` its centre line, with a door
  // centred at `door` unless door is NaN.
  auto wall = [&](int axis, double across, double thickness, double from, double to, double top, double door) {
    auto piece = [&](double a0, double a1, double z0, double z1) {
      if (axis == 0)
      {
        box(a0, across - thickness / 2, z0, a1, across + thickness / 2, z1);
      }
      else
      {
        box(across - thickness / 2, a0, z0, across + thickness / 2, a1, z1);
      }
    };
    if (std::isnan(door))
    {
      piece(from, to, SLAB, top);
      return;
    }
    piece(from, door - DOOR_HALF_WIDTH, SLAB, top);
    piece(door + DOOR_HALF_WIDTH, to, SLAB, top);
    piece(door - DOOR_HALF_WIDTH, door + DOOR_HALF_WIDTH, DOOR_TOP, top);
  };
  const double none = std::nan("");

  box(0, 0, 0, SIZE, SIZE, SLAB);
  wall(0, OUTER / 2, OUTER, 0, SIZE, HEIGHT, 2.5);  // south, entrance
  wall(0, SIZE - OUTER / 2, OUTER, 0, SIZE, HEIGHT, none);
  wall(1, OUTER / 2, OUTER, OUTER, SIZE - OUTER, HEIGHT, none);
  wall(1, SIZE - OUTER / 2, OUTER, OUTER, SIZE - OUTER, HEIGHT, none);

  const std::vector<double> xs = { OUTER, 5.0, 10.0, 15.0, SIZE - OUTER };
  const std::vector<double> ys = { OUTER, 7.0, 13.0, SIZE - OUTER };
  for (std::size_t r = 1; r + 1 < ys.size(); ++r)
  {
    for (std::size_t s = 0; s + 1 < xs.size(); ++s)
    {
      wall(0, ys[r], INNER, xs[s], xs[s + 1], INNER_TOP, 0.5 * (xs[s] + xs[s + 1]));
    }
  }
  for (std::size_t c = 1; c + 1 < xs.size(); ++c)
  {
    for (std::size_t s = 0; s + 1 < ys.size(); ++s)
    {
      wall(1, xs[c], INNER, ys[s], ys[s + 1], INNER_TOP, 0.5 * (ys[s] + ys[s + 1]));
    }
  }

  std::uint32_t lcg = 12345u;
  auto jitter = [&](double amplitude) {
    lcg = lcg * 1664525u + 1013904223u;
    return amplitude * (double(lcg >> 8) / double(1u << 24) - 0.5);
  };
  for (std::size_t r = 0; r + 1 < ys.size(); ++r)
  {
    for (std::size_t c = 0; c + 1 < xs.size(); ++c)
    {
      const double x0 = xs[c] + 0.1, x1 = xs[c + 1] - 0.1, y0 = ys[r] + 0.1, y1 = ys[r + 1] - 0.1;
      const double cx = 0.5 * (x0 + x1) + jitter(0.6), cy = 0.5 * (y0 + y1) + jitter(0.6);
      // Table: top and four legs.
      box(cx - 0.7, cy - 0.4, SLAB + 0.72, cx + 0.7, cy + 0.4, SLAB + 0.76);
      for (double lx : { cx - 0.65, cx + 0.6 })
      {
        for (double ly : { cy - 0.35, cy + 0.3 })
        {
          box(lx, ly, SLAB, lx + 0.05, ly + 0.05, SLAB + 0.72);
        }
      }
      // Two chairs: seat, back, four legs.
      for (double side : { -1.0, 1.0 })
      {
        const double sx = cx + side * 0.2 + jitter(0.2), sy = cy + side * 0.75;
        box(sx - 0.22, sy - 0.22, SLAB + 0.45, sx + 0.22, sy + 0.22, SLAB + 0.49);
        const double by = sy + side * 0.2;
        box(sx - 0.22, by - 0.02, SLAB + 0.49, sx + 0.22, by + 0.02, SLAB + 0.95);
        for (double lx : { sx - 0.2, sx + 0.17 })
        {
          for (double ly : { sy - 0.2, sy + 0.17 })
          {
            box(lx, ly, SLAB, lx + 0.03, ly + 0.03, SLAB + 0.45);
          }
        }
      }
      // A shelf against the room's north wall and a bed or sofa against its west wall.
      const double shelf_x = x0 + 0.3 + std::abs(jitter(1.0));
      box(shelf_x, y1 - 0.35, SLAB, shelf_x + 1.2, y1, SLAB + 1.9);
      const double bed_y = y0 + 0.3 + std::abs(jitter(1.0));
      box(x0, bed_y, SLAB, x0 + 0.9, bed_y + 2.0, SLAB + 0.5);
    }
  }
  return mesh;
}

// ------------------------------------------------------------------------------------------ cases

struct Case
{
  std::string id;      // "<model>@<g>"
  std::string model;   // the model's name
  std::string source;  // the file loaded, or HOUSE_SOURCE
  bool sample_world = false;
  bool default_case = false;  // part of the default set the targets are stated for
  std::shared_ptr<const mb::TriangleMesh> mesh;
  double cell_m = 0.0;
  mb::GridSpec spec;
};

/**
 * The model's bounds plus at least one cell on every side, with the origin LATTICE_SHIFT[axis]
 * cells off the g lattice. origin_z is the off-lattice plane nearest above z = 0 (so a floor whose top
 * is at z = 0 lies below it, as a robot's grid would be placed).
 * @throws mb::GridSpecError when a side needs more than 32767 cells.
 */
mb::GridSpec genericGrid(const Eigen::AlignedBox3d& bounds, double g)
{
  int count[3];
  double lower[3];
  for (int a = 0; a < 3; ++a)
  {
    lower[a] = (std::floor(bounds.min()[a] / g) - 2.0 + LATTICE_SHIFT[a]) * g;
    const double cells = std::ceil((bounds.max()[a] + g - lower[a]) / g);
    if (!(cells <= 32767.0))
    {
      std::ostringstream msg;
      msg << "the model spans " << bounds.max()[a] - bounds.min()[a] << " m along " << "xyz"[a] << ": " << cells
          << " cells of " << g << " m, more than a grid side holds (32767)";
      throw mb::GridSpecError(msg.str());
    }
    count[a] = int(cells);
  }
  mb::GridSpec spec;
  spec.grid_size = g;
  spec.origin_x = lower[0];
  spec.origin_y = lower[1];
  const double bottom_cells = std::floor(bounds.min()[2] / g) - 2.0;
  const int lo = std::clamp(int(-bottom_cells), 0, count[2] - 1);
  spec.origin_z = (bottom_cells + LATTICE_SHIFT[2] + double(lo)) * g;
  spec.grid_number_x = std::int16_t(count[0]);
  spec.grid_number_y = std::int16_t(count[1]);
  spec.grid_number_z_lo = std::int16_t(lo);
  spec.grid_number_z_hi = std::int16_t(count[2] - lo);
  return spec;
}

std::string formatCell(double g)
{
  std::ostringstream out;
  out << std::fixed << std::setprecision(g < 0.01 ? 3 : 2) << g;
  return out.str();
}

// ------------------------------------------------------------------------------------------ messages

// The node's own code (src/ros/set_grid_messages.cpp): every message serialised as publish() gets it.
std_msgs::Header benchHeader()
{
  std_msgs::Header header;
  header.frame_id = "map";
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  header.stamp.fromNSec(std::uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(now).count()));
  return header;
}

/// What OcTree::writeBinaryData() / writeData() write for `tree` (the updateNode baseline's bytes, to
/// compare the payloads with).
std::vector<std::int8_t> treeBytes(const octomap::OcTree& tree, bool binary)
{
  std::stringstream stream;
  if (!(binary ? tree.writeBinaryData(stream) : tree.writeData(stream)))
  {
    throw mb::MapBuilderError("OctoMap failed to serialise the tree");
  }
  const std::string bytes = stream.str();
  return std::vector<std::int8_t>(bytes.begin(), bytes.end());
}

/// The bytes publish() sends for each message of a set_grid, kept as the latched topics keep them.
struct PublishedBytes
{
  mr::SetGridMessages messages;
  std::vector<ros::SerializedMessage> sent;
};

/**
 * What a set_grid does up to the network (MapBuilderServer::buildAndPublish()): validate, build
 * every map and message (buildSetGridMessages()), then what publish() does with each: roscpp
 * serialises the small structs, and takes the large messages' buffers as they are.
 */
PublishedBytes runSetGrid(const mb::TriangleMesh& mesh, const mb::GridSpec& spec, int threads)
{
  spec.validate(mb::DEFAULT_MAX_CELLS);
  (void)mb::isLatticeAligned(spec);  // the node warns on it
  mb::BuildOptions options;  // the node's defaults: surface mode, original 2D rule
  options.voxelize.threads = threads;
  PublishedBytes out{ mr::buildSetGridMessages(mesh, spec, options, benchHeader(), true), {} };
  const mr::SetGridMessages& m = out.messages;
  namespace ser = ros::serialization;
  out.sent = { ser::serializeMessage(m.map),           ser::serializeMessage(m.map.info),
               ser::serializeMessage(m.octomap_binary), ser::serializeMessage(m.octomap_full),
               ser::serializeMessage(m.grid_3d),        ser::serializeMessage(m.map_offset),
               ser::serializeMessage(m.markers) };
  return out;
}

// ------------------------------------------------------------------------------------------ octomap baseline

/// The naive OctoMap build the fast conversion replaces: updateNode() on every cell (lazy), then
/// updateInnerOccupancy() and prune(). Same leaf values (clamping max / min) as toOcTree().
std::unique_ptr<octomap::OcTree> octreeByUpdateNode(const mb::DenseGrid& grid)
{
  const mb::GridSpec& spec = grid.spec();
  auto tree = std::make_unique<octomap::OcTree>(spec.grid_size);
  const float occupied = tree->getClampingThresMaxLog(), free = tree->getClampingThresMinLog();
  for (int k = 0; k < spec.nz(); ++k)
  {
    for (int j = 0; j < spec.ny(); ++j)
    {
      for (int i = 0; i < spec.nx(); ++i)
      {
        const Eigen::Vector3d c = mb::cellCenter(spec, i, j, k);
        tree->updateNode(tree->coordToKey(c.x(), c.y(), c.z()), grid.occupied(i, j, k) ? occupied : free, true);
      }
    }
  }
  tree->updateInnerOccupancy();
  tree->prune();
  return tree;
}

// ------------------------------------------------------------------------------------------ measuring

struct CaseResult
{
  Case c;
  std::uint64_t cells = 0;
  std::uint64_t occupied_3d = 0;
  std::uint64_t occupied_2d = 0;
  std::string skipped;  // non-empty: why the case was not measured
  std::vector<std::string> notes;

  // Reference.
  bool reference_sampled = false;
  Timing reference;            // full voxelise, or the sample's probes
  double reference_build_s = 0.0;  // sampled: one CellProbe construction (BVH build)
  double reference_s = 0.0;    // full median, or build + per-cell time x cells
  std::uint64_t compared = 0;
  std::uint64_t fast_only = 0;       // fast 1, reference 0
  std::uint64_t reference_only = 0;  // fast 0, reference 1
  std::vector<std::uint64_t> mismatch_cells;  // the first MAX_LISTED_MISMATCHES cell indices
  std::uint64_t near_touching = 0;  // mismatches decided differently by moving the box faces <= 1e-6 m

  // Fast voxeliser.
  Timing fast;
  Timing fast_1thread;
  std::uint64_t thread_differences = 0;  // cells differing between the N-thread and 1-thread grids

  Timing project;
  Timing octomap;  // serializeOctomap(), both payloads, as buildMaps() calls it
  Timing octomap_update_node;
  bool octomap_equal = false;  // payloads byte for byte the updateNode tree's, node counts equal
  std::size_t octree_nodes = 0;

  Timing msg_occupancy, msg_octomap_binary, msg_octomap_full, msg_grid_3d, msg_markers;
  std::size_t bytes_occupancy = 0, bytes_octomap_binary = 0, bytes_octomap_full = 0, bytes_grid_3d = 0,
              bytes_markers = 0;

  Timing setgrid;
  // Medians of each set_grid stage over the set_grid runs.
  double stage_voxelize = 0.0, stage_project = 0.0, stage_octomap = 0.0, stage_messages = 0.0;

  MemoryResult memory;

  std::uint64_t mismatches() const { return fast_only + reference_only; }
  double speedup() const { return fast.measured() && fast.median() > 0.0 ? reference_s / fast.median() : 0.0; }
  double setgridOverVoxelize() const { return fast.median() > 0.0 ? setgrid.median() / fast.median() : 0.0; }
  double octomapSpeedup() const
  {
    return octomap.median() > 0.0 ? octomap_update_node.median() / octomap.median() : 0.0;
  }
};

struct Settings
{
  std::vector<std::string> models;
  std::vector<double> cell_sizes;
  std::string repo;
  std::string json_path;
  std::string export_dir;
  int runs = 5;
  bool runs_given = false;
  int threads = 0;
  int resolved_threads = 1;
  bool quick = false;
  bool house = false;
  bool fast_only = false;
  bool check = false;
  std::uint64_t max_cells = DEFAULT_MAX_BENCH_CELLS;
  std::size_t reference_sample = REFERENCE_SAMPLE_CELLS;
};

mb::VoxelizeOptions voxelizeOptions(int threads)
{
  mb::VoxelizeOptions options;
  options.threads = threads;
  return options;
}

void countMismatch(bool fast, bool reference, std::uint64_t index, CaseResult& result)
{
  if (fast == reference)
  {
    return;
  }
  (fast ? result.fast_only : result.reference_only) += 1;
  if (result.mismatch_cells.size() < MAX_LISTED_MISMATCHES)
  {
    result.mismatch_cells.push_back(index);
  }
}

void compareFull(const mb::DenseGrid& fast, const mb::DenseGrid& reference, CaseResult& result)
{
  const std::vector<std::uint8_t>& a = fast.cells();
  const std::vector<std::uint8_t>& b = reference.cells();
  result.compared = std::min(a.size(), b.size());
  for (std::size_t n = 0; n < result.compared; ++n)
  {
    countMismatch(a[n] != 0, b[n] != 0, n, result);
  }
}

struct CellIndex
{
  int i, j, k;
};

CellIndex splitIndex(const mb::GridSpec& spec, std::uint64_t index)
{
  const std::uint64_t nx = std::uint64_t(spec.nx()), nxy = nx * std::uint64_t(spec.ny());
  return { int(index % nx), int((index % nxy) / nx), int(index / nxy) };
}

/// Whether the closed cell box grown by `margin` on every side (shrunk when negative) meets the mesh.
bool boxMeetsMesh(const mb::TriangleMesh& mesh, const mb::GridSpec& spec, const CellIndex& c, double margin)
{
  const Eigen::Vector3d lo(mb::cellLowerX(spec, c.i), mb::cellLowerY(spec, c.j), mb::cellLowerZ(spec, c.k));
  const Eigen::Vector3d hi(mb::cellLowerX(spec, c.i + 1), mb::cellLowerY(spec, c.j + 1),
                           mb::cellLowerZ(spec, c.k + 1));
  const Eigen::Vector3d pad = Eigen::Vector3d::Constant(margin);
  for (const mb::Triangle& triangle : mesh.triangles)
  {
    if (mb::triangleIntersectsBox(triangle, lo - pad, hi + pad))
    {
      return true;
    }
  }
  return false;
}

/// SPEC section 2 allows differences only where FCL's tolerance decides: a cell the fast voxeliser
/// marks must stop meeting the mesh when shrunk by 1e-6 m, a cell only the reference marks must
/// meet it when grown by 1e-6 m. Adds notes listing the first mismatched cells.
void classifyMismatches(const mb::TriangleMesh& mesh, const mb::GridSpec& spec, CaseResult& result)
{
  for (std::size_t n = 0; n < result.mismatch_cells.size(); ++n)
  {
    const CellIndex c = splitIndex(spec, result.mismatch_cells[n]);
    const bool fast = boxMeetsMesh(mesh, spec, c, 0.0);
    const bool near =
        fast ? !boxMeetsMesh(mesh, spec, c, -FCL_TOLERANCE_M) : boxMeetsMesh(mesh, spec, c, FCL_TOLERANCE_M);
    result.near_touching += near;
    if (n < MAX_NOTED_MISMATCHES)
    {
      std::ostringstream note;
      note << "mismatch at cell (" << c.i << ", " << c.j << ", " << c.k << "): fast " << (fast ? 1 : 0)
           << ", reference " << (fast ? 0 : 1) << (near ? ", within 1e-6 m of touching" : ", NOT near touching");
      result.notes.push_back(note.str());
    }
  }
}

/// Sampled reference: `count` distinct uniformly random cells (fixed seed), probed by one
/// CellProbe per thread; the time per cell is extrapolated to the whole grid.
void measureSampledReference(const Settings& settings, const mb::TriangleMesh& mesh, const mb::DenseGrid& fast,
                             CaseResult& result)
{
  const mb::GridSpec& spec = fast.spec();
  const std::uint64_t cells = spec.cellCount();
  std::mt19937_64 random(20240501u);
  std::uniform_int_distribution<std::uint64_t> pick(0, cells - 1);
  std::vector<std::uint64_t> sample;
  sample.reserve(settings.reference_sample + settings.reference_sample / 8);
  while (sample.size() < settings.reference_sample)
  {
    for (std::size_t n = sample.size(); n < settings.reference_sample; ++n)
    {
      sample.push_back(pick(random));
    }
    std::sort(sample.begin(), sample.end());
    sample.erase(std::unique(sample.begin(), sample.end()), sample.end());
  }

  const Clock::time_point build_start = Clock::now();
  std::vector<std::unique_ptr<mb::ReferenceVoxelizer::CellProbe>> probes;
  probes.push_back(std::make_unique<mb::ReferenceVoxelizer::CellProbe>(mesh));
  result.reference_build_s = secondsSince(build_start);
  const int threads = settings.resolved_threads;
  while (int(probes.size()) < threads)
  {
    probes.push_back(std::make_unique<mb::ReferenceVoxelizer::CellProbe>(mesh));
  }

  std::vector<std::uint8_t> decided(sample.size(), 0);
  auto probeRange = [&](int t) {
    for (std::size_t n = std::size_t(t); n < sample.size(); n += std::size_t(threads))
    {
      const CellIndex c = splitIndex(spec, sample[n]);
      decided[n] = probes[t]->occupied(spec, c.i, c.j, c.k) ? 1 : 0;
    }
  };
  result.reference = timeRuns(settings.runs, [&]() {
    std::vector<std::thread> workers;
    for (int t = 1; t < threads; ++t)
    {
      workers.emplace_back(probeRange, t);
    }
    probeRange(0);
    for (std::thread& worker : workers)
    {
      worker.join();
    }
  });
  result.reference_sampled = true;
  result.reference_s =
      result.reference_build_s + result.reference.median() * double(cells) / double(sample.size());
  result.compared = sample.size();
  for (std::size_t n = 0; n < sample.size(); ++n)
  {
    countMismatch(fast.cells()[sample[n]] != 0, decided[n] != 0, sample[n], result);
  }
}

MemoryResult measureMemoryInChild(const Case& c, int threads);

std::size_t countDifferences(const mb::DenseGrid& a, const mb::DenseGrid& b)
{
  if (a.cells().size() != b.cells().size())
  {
    return std::max(a.cells().size(), b.cells().size());
  }
  std::size_t differences = 0;
  for (std::size_t n = 0; n < a.cells().size(); ++n)
  {
    differences += (a.cells()[n] != 0) != (b.cells()[n] != 0);
  }
  return differences;
}

void progress(const std::string& text)
{
  std::cerr << "[bench] " << text << std::endl;
}

CaseResult measureCase(const Settings& settings, const Case& c)
{
  CaseResult result;
  result.c = c;
  const mb::TriangleMesh& mesh = *c.mesh;
  const mb::GridSpec& spec = c.spec;
  result.cells = spec.cellCount();
  const int runs = settings.runs;
  progress(c.id + ": " + spec.toString() + ", " + std::to_string(result.cells) + " cells, " +
           std::to_string(mesh.size()) + " triangles");

  // Fast voxeliser, all threads and one thread (the result must not depend on the count).
  mb::DenseGrid grid;
  const mb::FastVoxelizer fast;
  result.fast = timeRuns(runs, [&]() { grid = fast.voxelize(mesh, spec, voxelizeOptions(settings.threads)); });
  result.occupied_3d = grid.occupiedCount();
  mb::DenseGrid grid_1thread;
  result.fast_1thread = timeRuns(runs, [&]() { grid_1thread = fast.voxelize(mesh, spec, voxelizeOptions(1)); });
  result.thread_differences = countDifferences(grid, grid_1thread);
  grid_1thread = mb::DenseGrid();
  if (settings.fast_only)
  {
    std::vector<std::uint8_t> map2d = mb::project2d(mesh, grid, mb::ProjectionOptions(), false, settings.threads);
    result.occupied_2d = std::uint64_t(std::count_if(map2d.begin(), map2d.end(), [](std::uint8_t v) { return v; }));
    return result;
  }

  // Reference: whole grid when small, else a uniform sample extrapolated.
  progress(c.id + ": reference");
  if (result.cells <= FULL_REFERENCE_MAX_CELLS)
  {
    const mb::ReferenceVoxelizer reference;
    mb::DenseGrid reference_grid;
    result.reference = timeRuns(runs, [&]() {
      reference_grid = reference.voxelize(mesh, spec, voxelizeOptions(settings.threads));
    });
    result.reference_s = result.reference.median();
    compareFull(grid, reference_grid, result);
  }
  else
  {
    measureSampledReference(settings, mesh, grid, result);
  }
  classifyMismatches(mesh, spec, result);

  progress(c.id + ": 2D projection, OctoMap, messages");
  std::vector<std::uint8_t> map2d;
  result.project = timeRuns(runs, [&]() {
    map2d = mb::project2d(mesh, grid, mb::ProjectionOptions(), false, settings.threads);
  });
  result.occupied_2d = std::uint64_t(std::count_if(map2d.begin(), map2d.end(), [](std::uint8_t v) { return v; }));

  mb::OctomapPayload payload;
  result.octomap = timeRuns(runs, [&]() {
    payload = mb::OctomapPayload();
    payload = mb::serializeOctomap(grid, true, true, settings.threads);
  });
  result.octree_nodes = payload.node_count;
  progress(c.id + ": OctoMap by updateNode per cell");
  std::unique_ptr<octomap::OcTree> baseline;
  result.octomap_update_node = timeRuns(runs, [&]() { baseline = octreeByUpdateNode(grid); });
  result.octomap_equal = baseline->size() == payload.node_count && treeBytes(*baseline, true) == payload.binary &&
                         treeBytes(*baseline, false) == payload.full;
  baseline.reset();

  // Each message as the node makes it for publish(): the small ones serialised by roscpp, the large
  // ones straight from the maps (a fresh buffer per run, as publish() makes).
  const std_msgs::Header header = benchHeader();
  ros::SerializedMessage message;
  const auto timeMessage = [&](auto make) {
    return timeRuns(runs, [&]() {
      message = ros::SerializedMessage();
      message = make();
    });
  };
  result.msg_occupancy = timeMessage([&]() {
    const nav_msgs::OccupancyGrid map = mr::toOccupancyGrid(spec, map2d, header);
    ros::serialization::serializeMessage(map.info);
    ros::serialization::serializeMessage(mr::toMapOffset(spec, header));
    return ros::serialization::serializeMessage(map);
  });
  result.bytes_occupancy = message.num_bytes;
  result.msg_octomap_binary = timeMessage([&]() { return mr::serializeOctomap(payload, true, header).bytes; });
  result.bytes_octomap_binary = message.num_bytes;
  result.msg_octomap_full = timeMessage([&]() { return mr::serializeOctomap(payload, false, header).bytes; });
  result.bytes_octomap_full = message.num_bytes;
  result.msg_grid_3d = timeMessage([&]() { return mr::serializeGrid3D(grid, header).bytes; });
  result.bytes_grid_3d = message.num_bytes;
  result.msg_markers = timeMessage([&]() { return mr::serializeOccupiedCellsMarkers(grid, header).bytes; });
  result.bytes_markers = message.num_bytes;
  message = ros::SerializedMessage();
  payload = mb::OctomapPayload();
  map2d = std::vector<std::uint8_t>();
  grid = mb::DenseGrid();

  progress(c.id + ": set_grid path");
  std::vector<double> voxelize_s, project_s, octomap_s, messages_s;
  result.setgrid = timeRuns(runs, [&]() {
    const PublishedBytes run = runSetGrid(mesh, spec, settings.threads);
    voxelize_s.push_back(run.messages.maps->voxelize_seconds);
    project_s.push_back(run.messages.maps->project_seconds);
    octomap_s.push_back(run.messages.maps->octomap_seconds);
    messages_s.push_back(run.messages.messages_seconds);
  });
  auto median = [](const std::vector<double>& values) {
    Timing t;
    t.seconds = values;
    return t.median();
  };
  result.stage_voxelize = median(voxelize_s);
  result.stage_project = median(project_s);
  result.stage_octomap = median(octomap_s);
  result.stage_messages = median(messages_s);

  progress(c.id + ": set_grid peak memory (child process)");
  result.memory = measureMemoryInChild(c, settings.threads);
  return result;
}

// ------------------------------------------------------------------------------------------ memory child

std::string specArgument(const mb::GridSpec& spec)
{
  std::ostringstream out;
  out << std::setprecision(17) << spec.origin_x << ',' << spec.origin_y << ',' << spec.origin_z << ','
      << spec.grid_size << ',' << spec.grid_number_x << ',' << spec.grid_number_y << ',' << spec.grid_number_z_hi
      << ',' << spec.grid_number_z_lo;
  return out.str();
}

bool parseSpecArgument(const std::string& text, mb::GridSpec& spec)
{
  std::istringstream in(text);
  char comma[7];
  int nx, ny, hi, lo;
  in >> spec.origin_x >> comma[0] >> spec.origin_y >> comma[1] >> spec.origin_z >> comma[2] >> spec.grid_size >>
      comma[3] >> nx >> comma[4] >> ny >> comma[5] >> hi >> comma[6] >> lo;
  spec.grid_number_x = std::int16_t(nx);
  spec.grid_number_y = std::int16_t(ny);
  spec.grid_number_z_hi = std::int16_t(hi);
  spec.grid_number_z_lo = std::int16_t(lo);
  return bool(in);
}

mb::TriangleMesh loadSource(const std::string& source)
{
  return source == HOUSE_SOURCE ? makeHouse() : mb::loadModel(source).mesh;
}

/// The peak RSS above `baseline` so far, and the RSS above it now.
std::string stageLine(const char* stage, double baseline)
{
  std::ostringstream line;
  line << std::setprecision(17) << "STAGE " << stage << ' ' << procStatusBytes("VmHWM") - baseline << ' '
       << procStatusBytes("VmRSS") - baseline << '\n';
  return line.str();
}

/**
 * The child process: loads the model, resets the peak, then either runs one set_grid path with every
 * message alive at once, as the node holds them while publishing (mode "setgrid"), or the same
 * stages one call at a time, reporting the peak after each (mode "stages"). Prints on stdout.
 */
int memoryChild(const std::string& source, const std::string& spec_text, int threads, const std::string& mode)
{
  mb::GridSpec spec;
  if (!parseSpecArgument(spec_text, spec) || (mode != "setgrid" && mode != "stages"))
  {
    std::cerr << "map_builder_bench: bad --memory-child arguments '" << spec_text << "' '" << mode << "'\n";
    return 2;
  }
  try
  {
    const mb::TriangleMesh mesh = loadSource(source);
    malloc_trim(0);  // give the loader's freed memory back, so the baseline is what stays
    const bool reset = resetPeakRss();
    const double baseline = procStatusBytes("VmRSS");
    std::string report;
    if (mode == "setgrid")
    {
      const PublishedBytes run = runSetGrid(mesh, spec, threads);
      const double peak = std::max(procStatusBytes("VmHWM"), procStatusBytes("VmRSS"));
      std::ostringstream line;
      line << std::setprecision(17) << "MEMORY " << double(mesh.size() * sizeof(mb::Triangle)) << ' ' << baseline
           << ' ' << peak << ' ' << (reset ? 1 : 0) << ' ' << maxRssBytes() << '\n';
      report = line.str();
    }
    else
    {
      // The calls buildMaps() and the node make, in their order, everything kept alive.
      spec.validate(mb::DEFAULT_MAX_CELLS);
      const mb::DenseGrid grid = mb::FastVoxelizer().voxelize(mesh, spec, voxelizeOptions(threads));
      report += stageLine("voxelize", baseline);
      const std::vector<std::uint8_t> map2d = mb::project2d(mesh, grid, mb::ProjectionOptions(), false, threads);
      report += stageLine("project_2d", baseline);
      const mb::OctomapPayload payload = mb::serializeOctomap(grid, true, true, threads);
      report += stageLine("octomap", baseline);
      const std_msgs::Header header = benchHeader();
      const ros::SerializedMessage occupancy =
          ros::serialization::serializeMessage(mr::toOccupancyGrid(spec, map2d, header));
      const ros::SerializedMessage binary = mr::serializeOctomap(payload, true, header).bytes;
      report += stageLine("msg_octomap_binary", baseline);
      const ros::SerializedMessage full = mr::serializeOctomap(payload, false, header).bytes;
      report += stageLine("msg_octomap_full", baseline);
      const ros::SerializedMessage grid_3d = mr::serializeGrid3D(grid, header).bytes;
      report += stageLine("msg_grid_3d", baseline);
      const ros::SerializedMessage markers = mr::serializeOccupiedCellsMarkers(grid, header).bytes;
      report += stageLine("msg_markers", baseline);
      std::ostringstream line;
      line << "SIZES " << grid.cells().size() << ' ' << binary.num_bytes << ' ' << full.num_bytes << ' '
           << markers.num_bytes << '\n';
      report += line.str();
    }
    std::cout << report << std::flush;
  }
  catch (const std::exception& e)
  {
    std::cerr << "map_builder_bench: memory child: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

/// Runs this executable as `--memory-child SOURCE SPEC THREADS MODE` and returns its stdout, or
/// throws with the reason.
std::string runChild(const Case& c, int threads, const std::string& mode)
{
  // Everything the child needs is built before fork(): the child only calls async-signal-safe functions.
  const std::vector<std::string> args = { "map_builder_bench", "--memory-child", c.source, specArgument(c.spec),
                                          std::to_string(threads), mode };
  std::vector<char*> argv;
  for (const std::string& arg : args)
  {
    argv.push_back(const_cast<char*>(arg.c_str()));
  }
  argv.push_back(nullptr);
  int fds[2];
  if (pipe(fds) != 0)
  {
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  }
  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = fork();
  if (pid < 0)
  {
    close(fds[0]);
    close(fds[1]);
    throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0)
  {
    dup2(fds[1], STDOUT_FILENO);
    close(fds[0]);
    close(fds[1]);
    execv("/proc/self/exe", argv.data());
    _exit(127);
  }
  close(fds[1]);
  std::string output;
  char buffer[4096];
  ssize_t got;
  while ((got = read(fds[0], buffer, sizeof(buffer))) > 0 || (got < 0 && errno == EINTR))
  {
    if (got > 0)
    {
      output.append(buffer, std::size_t(got));
    }
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR)
  {
  }
  if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0))
  {
    throw std::runtime_error("the memory child process failed (wait status " + std::to_string(status) + ")");
  }
  return output;
}

MemoryResult measureMemoryInChild(const Case& c, int threads)
{
  MemoryResult result;
  result.model_bytes = double(c.mesh->size() * sizeof(mb::Triangle));
  result.budget_bytes = memoryBudgetBytes(result.model_bytes, c.spec.cellCount());
  try
  {
    const std::string output = runChild(c, threads, "setgrid");
    std::istringstream in(output.substr(std::min(output.find("MEMORY "), output.size())));
    std::string tag;
    int reset = 0;
    double model = 0.0, max_rss = 0.0;
    if (!(in >> tag >> model >> result.baseline_bytes >> result.peak_bytes >> reset >> max_rss))
    {
      throw std::runtime_error("the memory child printed no MEMORY line");
    }
    result.peak_reset = reset != 0;
    result.measured = true;

    std::istringstream stages(runChild(c, threads, "stages"));
    std::string line;
    while (std::getline(stages, line))
    {
      std::istringstream fields(line);
      StagePeak stage;
      if (fields >> tag && tag == "STAGE" && fields >> stage.name >> stage.peak_bytes >> stage.live_bytes)
      {
        result.stages.push_back(stage);
      }
      else if (tag == "SIZES")
      {
        fields >> result.grid_bytes >> result.octomap_binary_bytes >> result.octomap_full_bytes >>
            result.marker_bytes;
      }
    }
  }
  catch (const std::exception& e)
  {
    result.error = e.what();
  }
  return result;
}

// ------------------------------------------------------------------------------------------ export

void writeBinary(std::ofstream& out, const void* data, std::size_t size)
{
  out.write(static_cast<const char*>(data), std::streamsize(size));
}

/// Binary little-endian PLY, a vertex per triangle corner (double precision), faces 3 indices.
void writePly(const std::string& path, const Case& c)
{
  const mb::TriangleMesh& mesh = *c.mesh;
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\ncomment map_builder_bench case " << c.id << "\nelement vertex "
      << 3 * mesh.size() << "\nproperty double x\nproperty double y\nproperty double z\nelement face " << mesh.size()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const mb::Triangle& triangle : mesh.triangles)
  {
    for (const Eigen::Vector3d& vertex : triangle)
    {
      const double xyz[3] = { vertex.x(), vertex.y(), vertex.z() };
      writeBinary(out, xyz, sizeof(xyz));
    }
  }
  for (std::size_t t = 0; t < mesh.size(); ++t)
  {
    const std::uint8_t three = 3;
    const std::int32_t indices[3] = { std::int32_t(3 * t), std::int32_t(3 * t + 1), std::int32_t(3 * t + 2) };
    writeBinary(out, &three, 1);
    writeBinary(out, indices, sizeof(indices));
  }
  out.flush();
  if (!out)
  {
    throw mb::MapBuilderError("cannot write '" + path + "'");
  }
}

// ------------------------------------------------------------------------------------------ JSON

std::string jsonString(const std::string& text)
{
  std::ostringstream out;
  out << '"';
  for (const unsigned char ch : text)
  {
    if (ch == '"' || ch == '\\')
    {
      out << '\\' << ch;
    }
    else if (ch < 0x20)
    {
      out << "\\u" << std::hex << std::setw(4) << std::setfill('0') << int(ch) << std::dec << std::setfill(' ');
    }
    else
    {
      out << ch;
    }
  }
  out << '"';
  return out.str();
}

std::string jsonNumber(double value)
{
  if (!std::isfinite(value))
  {
    return "null";
  }
  std::ostringstream out;
  out << std::setprecision(17) << value;
  return out.str();
}

/// A JSON object built field by field; values are already-encoded JSON.
class JsonObject
{
public:
  JsonObject& raw(const std::string& key, const std::string& json)
  {
    fields_.emplace_back(key, json);
    return *this;
  }
  JsonObject& add(const std::string& key, double value) { return raw(key, jsonNumber(value)); }
  JsonObject& add(const std::string& key, std::uint64_t value) { return raw(key, std::to_string(value)); }
  JsonObject& add(const std::string& key, int value) { return raw(key, std::to_string(value)); }
  JsonObject& add(const std::string& key, bool value) { return raw(key, value ? "true" : "false"); }
  JsonObject& add(const std::string& key, const std::string& value) { return raw(key, jsonString(value)); }
  JsonObject& add(const std::string& key, const char* value) { return raw(key, jsonString(value)); }
  std::string str(int indent = 0) const
  {
    const std::string pad(std::size_t(indent + 2), ' ');
    std::string out = "{\n";
    for (std::size_t n = 0; n < fields_.size(); ++n)
    {
      out += pad + jsonString(fields_[n].first) + ": " + fields_[n].second + (n + 1 < fields_.size() ? ",\n" : "\n");
    }
    return out + std::string(std::size_t(indent), ' ') + "}";
  }

private:
  std::vector<std::pair<std::string, std::string>> fields_;
};

std::string jsonArray(const std::vector<std::string>& items, int indent = 0)
{
  if (items.empty())
  {
    return "[]";
  }
  const std::string pad(std::size_t(indent + 2), ' ');
  std::string out = "[\n";
  for (std::size_t n = 0; n < items.size(); ++n)
  {
    out += pad + items[n] + (n + 1 < items.size() ? ",\n" : "\n");
  }
  return out + std::string(std::size_t(indent), ' ') + "]";
}

std::string jsonVector(const Eigen::Vector3d& v)
{
  return "[" + jsonNumber(v.x()) + ", " + jsonNumber(v.y()) + ", " + jsonNumber(v.z()) + "]";
}

std::string jsonSpec(const mb::GridSpec& spec, int indent)
{
  return JsonObject()
      .add("origin_x", spec.origin_x)
      .add("origin_y", spec.origin_y)
      .add("origin_z", spec.origin_z)
      .add("grid_size", spec.grid_size)
      .add("grid_number_x", int(spec.grid_number_x))
      .add("grid_number_y", int(spec.grid_number_y))
      .add("grid_number_z_hi", int(spec.grid_number_z_hi))
      .add("grid_number_z_lo", int(spec.grid_number_z_lo))
      .str(indent);
}

std::string jsonTiming(const Timing& timing, int indent)
{
  std::vector<std::string> runs;
  for (double s : timing.seconds)
  {
    runs.push_back(jsonNumber(s));
  }
  std::string list = "[";
  for (std::size_t n = 0; n < runs.size(); ++n)
  {
    list += (n ? ", " : "") + runs[n];
  }
  list += "]";
  return JsonObject()
      .add("median_s", timing.median())
      .add("runs", int(timing.seconds.size()))
      .add("single_long_run", timing.single_long_run)
      .raw("seconds", list)
      .str(indent);
}

/// Empty when the case has not been measured (or the stage was not run).
void addTiming(JsonObject& object, const std::string& key, const Timing& timing, int indent)
{
  object.raw(key, timing.measured() ? jsonTiming(timing, indent) : "null");
}

std::string jsonCase(const CaseResult& r, int indent)
{
  const int in = indent + 2;
  JsonObject object;
  object.add("id", r.c.id)
      .add("model", r.c.model)
      .add("source", r.c.source)
      .add("default_case", r.c.default_case)
      .add("cell_size", r.c.cell_m)
      .raw("spec", jsonSpec(r.c.spec, in))
      .raw("min_bound", jsonVector(mb::gridMin(r.c.spec)))
      .raw("max_bound", jsonVector(mb::gridMax(r.c.spec)))
      .add("cells", r.cells)
      .add("triangles", std::uint64_t(r.c.mesh ? r.c.mesh->size() : 0));
  if (!r.skipped.empty())
  {
    return object.add("skipped", r.skipped).str(indent);
  }
  std::vector<std::string> notes;
  for (const std::string& note : r.notes)
  {
    notes.push_back(jsonString(note));
  }
  object.raw("notes", jsonArray(notes, in))
      .add("occupied_3d", r.occupied_3d)
      .add("occupied_2d", r.occupied_2d);
  addTiming(object, "fast", r.fast, in);
  addTiming(object, "fast_1thread", r.fast_1thread, in);
  object.add("thread_count_differences", r.thread_differences);
  if (r.reference.measured())
  {
    object
        .raw("reference", JsonObject()
                              .add("mode", r.reference_sampled ? "sampled" : "full")
                              .add("seconds", r.reference_s)
                              .add("probe_build_s", r.reference_build_s)
                              .raw("timing", jsonTiming(r.reference, in + 2))
                              .add("compared_cells", r.compared)
                              .add("mismatches", r.mismatches())
                              .add("fast_only", r.fast_only)
                              .add("reference_only", r.reference_only)
                              .add("classified", std::uint64_t(r.mismatch_cells.size()))
                              .add("near_touching", r.near_touching)
                              .str(in))
        .add("speedup_reference_over_fast", r.speedup());
  }
  addTiming(object, "project_2d", r.project, in);
  addTiming(object, "octomap", r.octomap, in);
  addTiming(object, "octomap_update_node", r.octomap_update_node, in);
  if (r.octomap.measured())
  {
    object.add("octomap_equal_to_update_node", r.octomap_equal)
        .add("octree_nodes", std::uint64_t(r.octree_nodes))
        .add("speedup_update_node_over_octomap", r.octomapSpeedup());
  }
  if (r.msg_occupancy.measured())
  {
    JsonObject messages;
    addTiming(messages, "occupancy_grid", r.msg_occupancy, in + 2);
    addTiming(messages, "octomap_binary", r.msg_octomap_binary, in + 2);
    addTiming(messages, "octomap_full", r.msg_octomap_full, in + 2);
    addTiming(messages, "grid_3d", r.msg_grid_3d, in + 2);
    addTiming(messages, "markers", r.msg_markers, in + 2);
    messages.add("bytes_occupancy_grid", std::uint64_t(r.bytes_occupancy))
        .add("bytes_octomap_binary", std::uint64_t(r.bytes_octomap_binary))
        .add("bytes_octomap_full", std::uint64_t(r.bytes_octomap_full))
        .add("bytes_grid_3d", std::uint64_t(r.bytes_grid_3d))
        .add("bytes_markers", std::uint64_t(r.bytes_markers));
    object.raw("messages", messages.str(in));
  }
  if (r.setgrid.measured())
  {
    object.raw("setgrid", jsonTiming(r.setgrid, in))
        .raw("setgrid_stages_median_s", JsonObject()
                                            .add("voxelize", r.stage_voxelize)
                                            .add("project_2d", r.stage_project)
                                            .add("octomap", r.stage_octomap)
                                            .add("messages", r.stage_messages)
                                            .str(in))
        .add("setgrid_over_fast_voxelize", r.setgridOverVoxelize());
  }
  if (r.memory.measured || !r.memory.error.empty())
  {
    const MemoryResult& m = r.memory;
    std::vector<std::string> stages;
    for (const StagePeak& stage : m.stages)
    {
      stages.push_back(JsonObject()
                           .add("stage", stage.name)
                           .add("peak_bytes", stage.peak_bytes)
                           .add("live_bytes", stage.live_bytes)
                           .str(in + 4));
    }
    object.raw("memory", JsonObject()
                             .add("measured", m.measured)
                             .add("error", m.error)
                             .add("peak_reset", m.peak_reset)
                             .add("model_bytes", m.model_bytes)
                             .add("baseline_rss_bytes", m.baseline_bytes)
                             .add("peak_rss_bytes", m.peak_bytes)
                             .add("setgrid_peak_bytes", m.deltaBytes())
                             .add("budget_bytes", m.budget_bytes)
                             .add("within_budget", m.measured && m.withinBudget())
                             .raw("stages", jsonArray(stages, in + 2))
                             .add("grid_bytes", m.grid_bytes)
                             .add("octomap_binary_bytes", m.octomap_binary_bytes)
                             .add("octomap_full_bytes", m.octomap_full_bytes)
                             .add("marker_bytes", m.marker_bytes)
                             .str(in));
  }
  return object.str(indent);
}

// ------------------------------------------------------------------------------------------ printing

std::string formatSeconds(double s)
{
  std::ostringstream out;
  out << std::fixed;
  if (s <= 0.0)
  {
    out << "-";
  }
  else if (s < 1e-3)
  {
    out << std::setprecision(1) << s * 1e6 << " us";
  }
  else if (s < 1.0)
  {
    out << std::setprecision(s < 0.1 ? 2 : 1) << s * 1e3 << " ms";
  }
  else
  {
    out << std::setprecision(s < 100.0 ? 2 : 0) << s << " s";
  }
  return out.str();
}

std::string formatTiming(const Timing& timing)
{
  if (!timing.measured())
  {
    return "-";
  }
  return formatSeconds(timing.median()) + (timing.single_long_run ? " (1 run)" : "");
}

std::string formatCount(double n)
{
  std::ostringstream out;
  out << std::fixed;
  if (n >= 1e9)
  {
    out << std::setprecision(2) << n / 1e9 << "G";
  }
  else if (n >= 1e6)
  {
    out << std::setprecision(n >= 1e8 ? 0 : 1) << n / 1e6 << "M";
  }
  else if (n >= 1e4)
  {
    out << std::setprecision(0) << n / 1e3 << "k";
  }
  else
  {
    out << std::setprecision(0) << n;
  }
  return out.str();
}

std::string formatRatio(double ratio)
{
  if (!(ratio > 0.0) || !std::isfinite(ratio))
  {
    return "-";
  }
  std::ostringstream out;
  out << std::fixed << std::setprecision(ratio >= 100.0 ? 0 : ratio >= 10.0 ? 1 : 2) << ratio << "x";
  return out.str();
}

std::string formatMiB(double bytes)
{
  std::ostringstream out;
  out << std::fixed << std::setprecision(bytes < 10.0 * MIB ? 2 : 1) << bytes / MIB;
  return out.str();
}

std::string percent(double part, double whole)
{
  if (!(whole > 0.0))
  {
    return "-";
  }
  std::ostringstream out;
  out << std::fixed << std::setprecision(0) << 100.0 * part / whole << "%";
  return out.str();
}

class Table
{
public:
  explicit Table(std::vector<std::string> header) : header_(std::move(header)) {}
  void add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  void print(std::ostream& out, const std::string& title) const
  {
    std::vector<std::size_t> width(header_.size(), 0);
    for (std::size_t c = 0; c < header_.size(); ++c)
    {
      width[c] = header_[c].size();
      for (const std::vector<std::string>& row : rows_)
      {
        width[c] = std::max(width[c], c < row.size() ? row[c].size() : 0);
      }
    }
    out << "\n" << title << "\n";
    auto line = [&](const std::vector<std::string>& row) {
      for (std::size_t c = 0; c < header_.size(); ++c)
      {
        const std::string cell = c < row.size() ? row[c] : "";
        out << (c ? "  " : "") << (c ? std::right : std::left) << std::setw(int(width[c])) << cell;
      }
      out << "\n";
    };
    line(header_);
    std::size_t total = 0;
    for (std::size_t w : width)
    {
      total += w + 2;
    }
    out << std::string(total - 2, '-') << "\n";
    for (const std::vector<std::string>& row : rows_)
    {
      line(row);
    }
  }

private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

std::string cellsPerSecond(std::uint64_t cells, const Timing& timing)
{
  return timing.measured() && timing.median() > 0.0 ? formatCount(double(cells) / timing.median()) : "-";
}

void printTables(const Settings& settings, const std::vector<CaseResult>& results)
{
  std::ostream& out = std::cout;
  Table voxels({ "case", "cells", "tris", "occupied", "reference", "ref mode", "fast", "fast 1T", "fast cells/s",
                 "fast/ref", "mismatch", "1T vs NT" });
  for (const CaseResult& r : results)
  {
    if (!r.skipped.empty())
    {
      continue;
    }
    const std::string mode =
        !r.reference.measured()
            ? "-"
            : r.reference_sampled ? "sampled " + formatCount(double(r.compared))
                                  : std::string("full") + (r.reference.single_long_run ? " (1 run)" : "");
    voxels.add({ r.c.id, formatCount(double(r.cells)), formatCount(double(r.c.mesh->size())),
                 formatCount(double(r.occupied_3d)), r.reference.measured() ? formatSeconds(r.reference_s) : "-", mode,
                 formatTiming(r.fast), formatTiming(r.fast_1thread), cellsPerSecond(r.cells, r.fast),
                 formatRatio(r.speedup()),
                 !r.reference.measured() ? "-"
                 : std::to_string(r.mismatches()) + "/" + formatCount(double(r.compared)) +
                       (r.mismatches() ? " (" + std::to_string(r.near_touching) + " near)" : ""),
                 std::to_string(r.thread_differences) });
  }
  voxels.print(out, "Voxelisation (medians; " + std::to_string(settings.resolved_threads) +
                        " threads; fast/ref = reference time / fast time; mismatch = cells where fast and "
                        "reference differ / cells compared (near: within 1e-6 m of touching); 1T vs NT = cells "
                        "differing between 1 and N threads)");
  if (settings.fast_only)
  {
    return;
  }

  Table stages({ "case", "2D", "octomap", "updateNode", "octo speedup", "octo equal", "msg occ", "msg octo bin",
                 "msg octo full", "msg grid3d", "msg markers", "msg MiB" });
  for (const CaseResult& r : results)
  {
    if (!r.skipped.empty())
    {
      continue;
    }
    const double message_bytes = double(r.bytes_occupancy + r.bytes_octomap_binary + r.bytes_octomap_full +
                                        r.bytes_grid_3d + r.bytes_markers);
    stages.add({ r.c.id, formatTiming(r.project), formatTiming(r.octomap), formatTiming(r.octomap_update_node),
                 formatRatio(r.octomapSpeedup()), r.octomap_equal ? "yes" : "NO", formatTiming(r.msg_occupancy),
                 formatTiming(r.msg_octomap_binary), formatTiming(r.msg_octomap_full), formatTiming(r.msg_grid_3d),
                 formatTiming(r.msg_markers), formatMiB(message_bytes) });
  }
  stages.print(out, "Stages (medians; octomap = serializeOctomap, both payloads; octo speedup = updateNode-per-cell "
                    "time / octomap time; octo equal = the payloads are byte for byte the updateNode tree's "
                    "writeBinaryData / writeData, and the node counts equal; msg = each message serialised "
                    "as the node hands it to publish(), occ = map + map_metadata + map_offset)");

  Table path({ "case", "set_grid", "setgrid/vox", "cells/s", "voxelise", "2D", "octomap", "messages", "peak MiB",
               "budget MiB", "model MiB", "memory" });
  for (const CaseResult& r : results)
  {
    if (!r.skipped.empty())
    {
      continue;
    }
    const double total = r.stage_voxelize + r.stage_project + r.stage_octomap + r.stage_messages;
    const MemoryResult& m = r.memory;
    path.add({ r.c.id, formatTiming(r.setgrid), formatRatio(r.setgridOverVoxelize()),
               cellsPerSecond(r.cells, r.setgrid),
               percent(r.stage_voxelize, total), percent(r.stage_project, total), percent(r.stage_octomap, total),
               percent(r.stage_messages, total), m.measured ? formatMiB(m.deltaBytes()) : "-",
               formatMiB(m.budget_bytes), formatMiB(m.model_bytes),
               m.measured ? (m.withinBudget() ? "ok" : "OVER") + std::string(m.peak_reset ? "" : " (no reset)")
                          : "error" });
  }
  path.print(out, "set_grid path (the node's buildSetGridMessages() + the bytes publish() sends for every topic; setgrid/vox = set_grid time / fast voxelisation time; "
                  "stage shares of the stages' summed times (OctoMap, 2D and the grid messages run side by side); "
                  "peak = peak RSS above the loaded model, in a child process; budget = model + 2 B/cell + 64 MiB)");

  Table memory({ "case", "budget", "set_grid", "voxelise", "2D", "octomap", "+octo bin", "+octo full", "+grid3d",
                 "+markers", "grid", "octo bin", "octo full", "markers" });
  for (const CaseResult& r : results)
  {
    const MemoryResult& m = r.memory;
    if (!r.skipped.empty() || m.stages.empty())
    {
      continue;
    }
    std::vector<std::string> row = { r.c.id, formatMiB(m.budget_bytes), formatMiB(m.deltaBytes()) };
    for (const StagePeak& stage : m.stages)
    {
      row.push_back(formatMiB(stage.peak_bytes));
    }
    row.resize(10);
    for (double bytes : { m.grid_bytes, m.octomap_binary_bytes, m.octomap_full_bytes, m.marker_bytes })
    {
      row.push_back(formatMiB(bytes));
    }
    memory.add(row);
  }
  memory.print(out, "Memory, MiB (peak RSS above the loaded model after each stage, the stages run one by one with "
                    "everything kept alive; then the sizes of the grid and the messages)");
}

struct TargetLine
{
  std::string name;
  std::string status;  // PASS, FAIL, n/a
  std::string detail;
};

const CaseResult* findCase(const std::vector<CaseResult>& results, bool sample_world, double cell)
{
  for (const CaseResult& r : results)
  {
    if (r.skipped.empty() && r.c.sample_world == sample_world && std::abs(r.c.cell_m - cell) < 1e-9 &&
        r.setgrid.measured())
    {
      return &r;
    }
  }
  return nullptr;
}

std::vector<TargetLine> evaluateTargets(const std::vector<CaseResult>& results)
{
  std::vector<TargetLine> lines;
  auto fixed = [](double value, int digits) {
    std::ostringstream out;
    out << std::fixed << std::setprecision(digits) << value;
    return out.str();
  };

  {
    TargetLine speed{ "fast >= 1000x the FCL reference on every case with >= 1M cells", "n/a",
                      "no case with >= 1M cells" };
    TargetLine agree{ "fast == reference on every cell compared (SPEC 2, generic grids)", "n/a", "no cell compared" };
    double worst = 0.0;
    std::string worst_case, offenders;
    std::uint64_t mismatches = 0, near = 0, compared = 0;
    bool any = false;
    for (const CaseResult& r : results)
    {
      if (!r.skipped.empty() || !r.reference.measured())
      {
        continue;
      }
      mismatches += r.mismatches();
      near += r.near_touching;
      compared += r.compared;
      if (r.mismatches())
      {
        offenders += (offenders.empty() ? "" : ", ") + r.c.id + " " + std::to_string(r.mismatches());
      }
      if (r.cells >= REFERENCE_TARGET_MIN_CELLS && (!any || r.speedup() < worst))
      {
        worst = r.speedup();
        worst_case = r.c.id;
        any = true;
      }
    }
    if (any)
    {
      speed.status = worst >= TARGET_REFERENCE_SPEEDUP ? "PASS" : "FAIL";
      speed.detail = "slowest " + formatRatio(worst) + " (" + worst_case + ")";
    }
    if (compared)
    {
      agree.status = mismatches == 0 ? "PASS" : "FAIL";
      agree.detail = std::to_string(mismatches) + " mismatches in " + std::to_string(compared) + " cells compared";
      if (mismatches)
      {
        agree.detail += " (" + offenders + "); of the classified ones " + std::to_string(near) +
                        " lie within 1e-6 m of touching (FCL's tolerance)";
      }
    }
    lines.push_back(speed);
    lines.push_back(agree);
  }
  lines.push_back({ "fast >= 3x Open3D VoxelGrid.create_from_triangle_mesh_within_bounds", "n/a",
                    "run scripts/bench_peers" });
  {
    TargetLine line{ "set_grid path <= 3x fast voxelisation on grids >= 10M cells", "n/a",
                     "no case with >= 10M cells (add --house)" };
    std::string detail;
    bool ok = true, any = false;
    for (const CaseResult& r : results)
    {
      if (r.skipped.empty() && r.setgrid.measured() && r.cells >= SETGRID_TARGET_MIN_CELLS)
      {
        any = true;
        ok = ok && r.setgridOverVoxelize() <= TARGET_SETGRID_OVER_VOXELIZE;
        detail += (detail.empty() ? "" : ", ") + r.c.id + " " + formatRatio(r.setgridOverVoxelize());
      }
    }
    if (any)
    {
      line.status = ok ? "PASS" : "FAIL";
      line.detail = detail;
    }
    lines.push_back(line);
  }
  {
    TargetLine line{ "OctoMap build >= 20x faster than updateNode per cell (bytes equal)", "n/a",
                     "no case with >= 1M cells" };
    double worst = 0.0;
    std::string worst_case;
    bool any = false, equal = true;
    for (const CaseResult& r : results)
    {
      // Small grids measure fixed costs; the target is about real maps.
      if (r.skipped.empty() && r.octomap.measured() && r.cells >= REFERENCE_TARGET_MIN_CELLS)
      {
        equal = equal && r.octomap_equal;
        if (!any || r.octomapSpeedup() < worst)
        {
          worst = r.octomapSpeedup();
          worst_case = r.c.id;
        }
        any = true;
      }
    }
    if (any)
    {
      line.status = worst >= TARGET_OCTOMAP_SPEEDUP && equal ? "PASS" : "FAIL";
      line.detail = "slowest " + formatRatio(worst) + " (" + worst_case + "), cases >= 1M cells" +
                    (equal ? "" : "; a payload differs from the updateNode tree's");
    }
    lines.push_back(line);
  }
  {
    TargetLine line{ "set_grid peak memory <= model + 2 B/cell + 64 MiB", "n/a", "" };
    bool any = false, ok = true;
    double worst_fraction = 0.0;
    std::string worst_case;
    for (const CaseResult& r : results)
    {
      if (r.skipped.empty() && r.memory.measured)
      {
        any = true;
        ok = ok && r.memory.withinBudget();
        const double fraction = r.memory.deltaBytes() / r.memory.budget_bytes;
        if (fraction >= worst_fraction)
        {
          worst_fraction = fraction;
          worst_case = r.c.id + " " + formatMiB(r.memory.deltaBytes()) + " of " + formatMiB(r.memory.budget_bytes) +
                       " MiB";
        }
      }
    }
    if (any)
    {
      line.status = ok ? "PASS" : "FAIL";
      line.detail = "closest " + worst_case + " (" + fixed(100.0 * worst_fraction, 0) + "% of budget)";
    }
    lines.push_back(line);
  }
  {
    TargetLine line{ "cost per cell at 0.02 m <= at 0.05 m (sample world)", "n/a",
                     "needs the sample world at 0.05 and 0.02 m" };
    const CaseResult* coarse = findCase(results, true, LINEARITY_COARSE_M);
    const CaseResult* fine = findCase(results, true, LINEARITY_FINE_M);
    if (coarse && fine)
    {
      auto perCell = [](const CaseResult& r, const Timing& t) { return t.median() / double(r.cells); };
      const double fast_growth = perCell(*fine, fine->fast) / perCell(*coarse, coarse->fast);
      const double setgrid_growth = perCell(*fine, fine->setgrid) / perCell(*coarse, coarse->setgrid);
      line.status = fast_growth <= TARGET_PER_CELL_GROWTH && setgrid_growth <= TARGET_PER_CELL_GROWTH ? "PASS" : "FAIL";
      line.detail = "per-cell cost ratio 0.02/0.05: fast voxelise " + fixed(fast_growth, 2) + ", set_grid " +
                    fixed(setgrid_growth, 2) + " (cells x" + fixed(double(fine->cells) / double(coarse->cells), 1) +
                    ", time x" + fixed(fine->setgrid.median() / coarse->setgrid.median(), 1) + ")";
    }
    lines.push_back(line);
  }
  return lines;
}

// ------------------------------------------------------------------------------------------ setup

bool isRepo(const fs::path& dir)
{
  std::error_code error;
  return fs::is_regular_file(dir / SAMPLE_WORLD, error);
}

/// --repo, then $MAP_BUILDER_REPO, the compile-time source dir, the current directory, and for each
/// of the executable's parents the source folder its CMakeCache.txt names, itself and its
/// src/map_builder (a catkin workspace).
std::string findRepo(const std::string& given)
{
  if (!given.empty())
  {
    return given;
  }
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("MAP_BUILDER_REPO"))
  {
    if (*env)
    {
      return env;
    }
  }
#ifdef MAP_BUILDER_SOURCE_DIR
  candidates.push_back(MAP_BUILDER_SOURCE_DIR);
#endif
  std::error_code error;
  candidates.push_back(fs::current_path(error));
  for (fs::path dir = fs::read_symlink("/proc/self/exe", error).parent_path(); !dir.empty(); dir = dir.parent_path())
  {
    // A CMake build folder anywhere names its source folder in its cache.
    std::ifstream cache(dir / "CMakeCache.txt");
    const std::string key = "CMAKE_HOME_DIRECTORY:INTERNAL=";
    for (std::string line; std::getline(cache, line);)
    {
      if (line.compare(0, key.size(), key) == 0)
      {
        candidates.push_back(line.substr(key.size()));
      }
    }
    candidates.push_back(dir);
    candidates.push_back(dir / "src" / "map_builder");
    if (dir == dir.root_path())
    {
      break;
    }
  }
  for (const fs::path& dir : candidates)
  {
    if (isRepo(dir))
    {
      return dir.string();
    }
  }
  return ".";
}

std::shared_ptr<const mb::TriangleMesh> loadMesh(const std::string& source, std::string& error)
{
  try
  {
    return std::make_shared<const mb::TriangleMesh>(loadSource(source));
  }
  catch (const std::exception& e)
  {
    error = e.what();
    return nullptr;
  }
}

void addCases(std::vector<CaseResult>& results, const std::string& source, const std::string& model,
              bool sample_world, bool default_case, const std::vector<double>& cells, const Settings& settings)
{
  std::string error;
  const std::shared_ptr<const mb::TriangleMesh> mesh = loadMesh(source, error);
  if (!mesh)
  {
    progress("skipping " + source + ": " + error);
    CaseResult skipped;
    skipped.c.id = model;
    skipped.c.model = model;
    skipped.c.source = source;
    skipped.skipped = "does not load: " + error;
    results.push_back(skipped);
    return;
  }
  for (double g : cells)
  {
    CaseResult r;
    r.c.id = model + "@" + formatCell(g);
    r.c.model = model;
    r.c.source = source;
    r.c.sample_world = sample_world;
    r.c.default_case = default_case;
    r.c.mesh = mesh;
    r.c.cell_m = g;
    try
    {
      r.c.spec = genericGrid(mesh->bounds(), g);
      r.c.spec.validate(settings.max_cells);
      r.cells = r.c.spec.cellCount();
    }
    catch (const mb::MapBuilderError& e)
    {
      r.skipped = std::string("grid not usable: ") + e.what();
    }
    results.push_back(r);
  }
}

std::vector<CaseResult> selectCases(const Settings& settings)
{
  std::vector<CaseResult> cases;
  const std::vector<double> cells =
      !settings.cell_sizes.empty() ? settings.cell_sizes
                                   : settings.quick ? std::vector<double>{ 0.10, 0.05 } : DEFAULT_CELL_SIZES;
  if (!settings.models.empty())
  {
    for (const std::string& model : settings.models)
    {
      const bool sample = fs::path(model).filename() == fs::path(SAMPLE_WORLD).filename();
      addCases(cases, model, mb::modelNameFromPath(model), sample, false, cells, settings);
    }
  }
  else
  {
    const fs::path repo(settings.repo);
    addCases(cases, (repo / SAMPLE_WORLD).string(), mb::modelNameFromPath(SAMPLE_WORLD), true, true, cells, settings);
    std::vector<fs::path> fixtures;
    std::error_code error;
    for (const fs::directory_entry& entry : fs::directory_iterator(repo / FIXTURE_DIR, error))
    {
      if (entry.is_regular_file())
      {
        fixtures.push_back(entry.path());
      }
    }
    std::sort(fixtures.begin(), fixtures.end());
    int loaded = 0;
    for (const fs::path& fixture : fixtures)
    {
      if (settings.quick && loaded >= 2)
      {
        break;
      }
      std::string load_error;
      if (!loadMesh(fixture.string(), load_error))
      {
        progress("skipping fixture " + fixture.filename().string() + " (it does not load: " + load_error + ")");
        continue;
      }
      ++loaded;
      addCases(cases, fixture.string(), fixture.filename().string(), false, true,
               settings.quick ? std::vector<double>{ 0.10 } : cells, settings);
    }
  }
  if (settings.house)
  {
    addCases(cases, HOUSE_SOURCE, HOUSE_SOURCE, false, true, { HOUSE_CELL_M }, settings);
  }
  return cases;
}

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

void exportCase(const std::string& dir, const CaseResult& r, std::vector<std::string>& manifest,
                const mb::DenseGrid* grid)
{
  std::string file = r.c.id;
  auto unsafe = [](char ch) { return !(std::isalnum((unsigned char)ch) || ch == '-' || ch == '_' || ch == '.'); };
  std::replace_if(file.begin(), file.end(), unsafe, '_');
  const fs::path base = fs::path(dir) / file;
  writePly(base.string() + ".ply", r.c);
  if (grid)
  {
    std::ofstream occ(base.string() + ".occ", std::ios::binary);
    writeBinary(occ, grid->cells().data(), grid->cells().size());
  }
  JsonObject object;
  object.add("id", r.c.id)
      .add("model", r.c.model)
      .add("ply", file + ".ply")
      .add("occupancy", grid ? file + ".occ" : "")
      .add("triangles", std::uint64_t(r.c.mesh->size()))
      .add("cell_size", r.c.cell_m)
      .raw("spec", jsonSpec(r.c.spec, 2))
      .raw("min_bound", jsonVector(mb::gridMin(r.c.spec)))
      .raw("max_bound", jsonVector(mb::gridMax(r.c.spec)))
      .add("cells", r.cells)
      .add("occupied_3d", r.occupied_3d)
      .add("fast_seconds", r.fast.median())
      .add("fast_1thread_seconds", r.fast_1thread.median());
  std::ofstream json(base.string() + ".json");
  json << object.str() << "\n";
  manifest.push_back(jsonString(file + ".json"));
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
    auto value = [&](std::string& out) {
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
      settings.models.push_back(text);
    }
    else if (arg == "--cell")
    {
      if (!value(text) || !parseNumber(text, number) || !(number > 0.0))
      {
        return usageError("--cell needs a cell size in metres > 0, got '" + text + "'");
      }
      settings.cell_sizes.push_back(number);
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
      settings.runs = int(number);
      settings.runs_given = true;
    }
    else if (arg == "--threads")
    {
      if (!value(text) || !parseNumber(text, number) || number < 0 || number != std::floor(number))
      {
        return usageError("--threads needs a whole number >= 0, got '" + text + "'");
      }
      settings.threads = int(number);
    }
    else if (arg == "--max-cells")
    {
      if (!value(text) || !parseNumber(text, number) || number < 1)
      {
        return usageError("--max-cells needs a number >= 1, got '" + text + "'");
      }
      settings.max_cells = std::uint64_t(number);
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
      settings.quick = true;
    }
    else if (arg == "--house")
    {
      settings.house = true;
    }
    else if (arg == "--fast-only")
    {
      settings.fast_only = true;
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
  if (settings.quick)
  {
    settings.reference_sample = QUICK_REFERENCE_SAMPLE_CELLS;
    if (!settings.runs_given)
    {
      settings.runs = 3;
    }
  }
  settings.resolved_threads =
      settings.threads > 0 ? settings.threads : std::max(1, int(std::thread::hardware_concurrency()));
  settings.repo = findRepo(repo_given);
  if (!isRepo(settings.repo) && settings.models.empty())
  {
    return usageError("no map_builder checkout at '" + settings.repo + "' (" + SAMPLE_WORLD +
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

  std::vector<CaseResult> results = selectCases(settings);
  std::vector<std::string> manifest;
  bool failed = false;
  for (CaseResult& r : results)
  {
    if (!r.skipped.empty())
    {
      progress("skipped " + r.c.id + ": " + r.skipped);
      continue;
    }
    try
    {
      const Case c = r.c;
      const std::uint64_t cells = r.cells;
      r = measureCase(settings, c);
      r.cells = cells;
      if (r.thread_differences)
      {
        r.notes.push_back("the fast voxeliser's grid depends on the thread count");
      }
      if (!settings.export_dir.empty())
      {
        const mb::DenseGrid grid = mb::FastVoxelizer().voxelize(*c.mesh, c.spec, voxelizeOptions(settings.threads));
        exportCase(settings.export_dir, r, manifest, &grid);
      }
    }
    catch (const std::exception& e)
    {
      r.skipped = std::string("failed: ") + e.what();
      progress(r.c.id + " " + r.skipped);
      failed = true;
    }
  }

  std::cout << "map_builder_bench: " << settings.resolved_threads << " threads, median of " << settings.runs
            << " runs per stage (a stage whose first run exceeds " << LONG_RUN_S << " s is run once; one of "
            << SHORT_STAGE_S * 1e3 << " ms or less in all is repeated for " << SHORT_STAGE_S * 1e3 << " ms, up to "
            << MAX_SHORT_RUNS << " runs)\n";
  std::cout << "grids: model bounds + margin, origin (0.37, 0.61, 0.23) cell off the lattice (generic position)\n";
  std::cout << "allocator: freed buffers up to " << mb::REUSED_BUFFER_MAX_BYTES / (1024 * 1024)
            << " MiB stay in the heap for reuse (keepFreedMemoryForReuse(), as the node)\n";
  for (const CaseResult& r : results)
  {
    if (!r.skipped.empty())
    {
      std::cout << "  skipped " << r.c.id << ": " << r.skipped << "\n";
    }
    for (const std::string& note : r.notes)
    {
      std::cout << "  note " << r.c.id << ": " << note << "\n";
    }
  }
  printTables(settings, results);

  std::vector<TargetLine> targets;
  if (!settings.fast_only)
  {
    targets = evaluateTargets(results);
    std::cout << "\nTargets\n";
    for (const TargetLine& t : targets)
    {
      std::cout << "  [" << std::setw(4) << t.status << "] " << t.name << (t.detail.empty() ? "" : ": ") << t.detail
                << "\n";
      failed = failed || t.status == "FAIL";
    }
  }
  for (const CaseResult& r : results)
  {
    failed = failed || r.mismatches() > 0 || r.thread_differences > 0;
  }

  if (!settings.json_path.empty() || !settings.export_dir.empty())
  {
    std::vector<std::string> cases, target_objects;
    for (const CaseResult& r : results)
    {
      cases.push_back(jsonCase(r, 4));
    }
    for (const TargetLine& t : targets)
    {
      target_objects.push_back(
          JsonObject().add("target", t.name).add("status", t.status).add("detail", t.detail).str(4));
    }
    const std::string json = JsonObject()
                                 .add("tool", "map_builder_bench")
                                 .add("threads", settings.resolved_threads)
                                 .add("runs", settings.runs)
                                 .add("hardware_threads", int(std::thread::hardware_concurrency()))
                                 .add("fast_only", settings.fast_only)
                                 .raw("cases", jsonArray(cases, 2))
                                 .raw("targets", jsonArray(target_objects, 2))
                                 .str() +
                             "\n";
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
      out << JsonObject().add("threads", settings.resolved_threads).raw("cases", jsonArray(manifest, 2)).str() << "\n";
      std::ofstream bench(fs::path(settings.export_dir) / "bench.json");
      bench << json;
    }
  }
  std::cout.flush();
  return settings.check && failed ? 1 : 0;
}
