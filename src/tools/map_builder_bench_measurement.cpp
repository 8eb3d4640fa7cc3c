#include "map_builder_bench_measurement.h"

#include "map_builder/core/dense_grid.h"
#include "map_builder/core/errors.h"
#include "map_builder/core/grid_spec.h"
#include "map_builder/core/map_builder_config.h"
#include "map_builder/core/map_building.h"
#include "map_builder/core/occupied_cubes.h"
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

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <thread>

namespace map_builder::bench
{
namespace mb = map_builder::core;
namespace mr = map_builder;

/// The node's default (max_marker_cubes).
const std::uint64_t MAX_MARKER_CUBES = mb::MapBuilderConfig().max_marker_cubes;

double memoryBudgetBytes(double model_bytes, std::uint64_t cells)
{
  return model_bytes + MEMORY_BYTES_PER_CELL * double(cells) + MEMORY_SLACK_BYTES;
}

namespace
{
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
  PublishedBytes out{ mr::buildSetGridMessages(mesh, spec, options, benchHeader(), true, MAX_MARKER_CUBES), {} };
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
void measureSampledReference(const MeasureSettings& settings, const mb::TriangleMesh& mesh, const mb::DenseGrid& fast,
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

/// The peak RSS above `baseline` so far, and the RSS above it now.
std::string stageLine(const char* stage, double baseline)
{
  std::ostringstream line;
  line << std::setprecision(17) << "STAGE " << stage << ' ' << procStatusBytes("VmHWM") - baseline << ' '
       << procStatusBytes("VmRSS") - baseline << '\n';
  return line.str();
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

}  // namespace

CaseResult measureCase(const MeasureSettings& settings, const Case& c)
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
  result.msg_markers = timeMessage([&]() {
    return mr::serializeOccupiedCellsMarkers(mb::OccupiedCubes(payload, MAX_MARKER_CUBES), spec, header).bytes;
  });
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
      const ros::SerializedMessage markers =
          mr::serializeOccupiedCellsMarkers(mb::OccupiedCubes(payload, MAX_MARKER_CUBES), spec, header).bytes;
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


}  // namespace map_builder::bench
