#include "measurement.h"

#include "map_builder/geometry/dense_grid.h"
#include "map_builder/util/errors.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/map_builder_config.h"
#include "map_builder/build/map_building.h"
#include "map_builder/io/map_files.h"
#include "map_builder/octomap/occupied_cubes.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/octomap/octree_stream.h"
#include "map_builder/build/projection_2d.h"
#include "map_builder/geometry/triangle_mesh.h"
#include "map_builder/reference/fcl_voxelizer.h"
#include "map_builder/voxel/voxelizer.h"
#include "map_builder/ros/msg_conversions.h"
#include "map_builder/ros/serialized_messages.h"
#include "map_builder/ros/set_grid_messages.h"

#include <octomap/OcTree.h>

#include <malloc.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

namespace map_builder::bench
{
namespace fs = std::filesystem;
namespace mb = map_builder::core;
namespace mr = map_builder;

double nodeBudgetBytes(double message_bytes, std::uint64_t cells)
{
  return message_bytes + double(cells) + MEMORY_SLACK_BYTES;
}

double cliBudgetBytes(double largest_file_bytes, std::uint64_t cells)
{
  return double(cells) + largest_file_bytes + MEMORY_SLACK_BYTES;
}

namespace
{
/// The node's defaults, as config/map_builder.yaml sets them, but for max_cells, raised as doc/contract.md section 7
/// tells a user of outdoor worlds to (`max_cells: 3.0e+9`): the default 500M (doc/contract.md section 7) would refuse the terrain.
const mb::MapBuilderConfig NODE_CONFIG = []() {
  mb::MapBuilderConfig config;
  config.max_cells = 3000000000ULL;
  return config;
}();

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

  double sentBytes() const
  {
    double total = 0.0;
    for (const ros::SerializedMessage& message : sent)
    {
      total += double(message.num_bytes);
    }
    return total;
  }
};

/// The node's build options (surface mode, the original 2D rule) with `threads`.
mb::BuildOptions nodeOptions(int threads)
{
  mb::BuildOptions options;
  options.max_cells = NODE_CONFIG.max_cells;
  options.voxelize.threads = threads;
  return options;
}

/**
 * What a set_grid does up to the network (MapBuilderServer::buildAndPublish()): validate, build
 * every map and message (buildSetGridMessages()), then what publish() does with each: roscpp
 * serialises the small structs, and takes the large messages' buffers as they are.
 * @throws what the node answers a refused request with.
 */
PublishedBytes runSetGrid(const mb::TriangleMesh& mesh, const mb::GridSpec& spec, int threads)
{
  spec.validate(NODE_CONFIG.max_cells);
  (void)mb::isLatticeAligned(spec);  // the node warns on it
  PublishedBytes out{ mr::buildSetGridMessages(mesh, spec, nodeOptions(threads), benchHeader(), true,
                                               NODE_CONFIG.max_marker_cubes),
                      {} };
  const mr::SetGridMessages& m = out.messages;
  namespace ser = ros::serialization;
  out.sent = { ser::serializeMessage(m.map),           ser::serializeMessage(m.map.info),
               ser::serializeMessage(m.octomap_binary), ser::serializeMessage(m.octomap_full),
               ser::serializeMessage(m.grid_3d),        ser::serializeMessage(m.map_offset),
               ser::serializeMessage(m.markers) };
  return out;
}

/// Files written by the command-line tool's path, in `dir`: the largest one's size and the total.
struct WrittenFiles
{
  double largest_bytes = 0.0;
  double total_bytes = 0.0;
};

/**
 * What map_builder_cli does after loading: buildMaps() without the full payload, then
 * writeAllMapFiles() consuming the maps (each freed once its files are written), into `dir`.
 */
WrittenFiles runCli(const mb::TriangleMesh& mesh, const mb::GridSpec& spec, int threads, const std::string& dir)
{
  mb::BuildOptions options = nodeOptions(threads);
  options.octomap_full = false;
  WrittenFiles files;
  for (const std::string& path : mb::writeAllMapFiles(dir, "bench", mb::buildMaps(mesh, spec, options)))
  {
    const double size = double(fs::file_size(path));
    files.largest_bytes = std::max(files.largest_bytes, size);
    files.total_bytes += size;
  }
  return files;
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

// ------------------------------------------------------------------------------------------ reference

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
  const mb::CellArray& a = fast.cells();
  const mb::CellArray& b = reference.cells();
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

/// doc/contract.md section 2 allows differences only where FCL's tolerance decides: a cell the fast voxeliser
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

/// `count` distinct uniformly random cells of `spec` (a fixed seed), in index order.
std::vector<std::uint64_t> sampleCells(const mb::GridSpec& spec, std::size_t count)
{
  const std::uint64_t cells = spec.cellCount();
  std::vector<std::uint64_t> sample;
  if (cells <= count)
  {
    for (std::uint64_t n = 0; n < cells; ++n)
    {
      sample.push_back(n);
    }
    return sample;
  }
  std::mt19937_64 random(20240501u);
  std::uniform_int_distribution<std::uint64_t> pick(0, cells - 1);
  sample.reserve(count + count / 8);
  while (sample.size() < count)
  {
    for (std::size_t n = sample.size(); n < count; ++n)
    {
      sample.push_back(pick(random));
    }
    std::sort(sample.begin(), sample.end());
    sample.erase(std::unique(sample.begin(), sample.end()), sample.end());
  }
  return sample;
}

/// The reference's decision for each sampled cell, probed by one CellProbe per thread (timed); the
/// time per cell is extrapolated to the whole grid.
std::vector<std::uint8_t> probeReference(const MeasureSettings& settings, const mb::TriangleMesh& mesh,
                                         const mb::GridSpec& spec, const std::vector<std::uint64_t>& sample,
                                         CaseResult& result)
{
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
      result.reference_build_s + result.reference.median() * double(spec.cellCount()) / double(sample.size());
  return decided;
}

/// Interleaves the bits of a key as the tree's depth-first walk orders its leaves: per level, x in
/// the lowest bit, then y, then z (OctoMap's child index), the root's level highest.
std::uint64_t treeOrder(unsigned x, unsigned y, unsigned z)
{
  std::uint64_t code = 0;
  for (unsigned bit = 0; bit < 16; ++bit)
  {
    code |= std::uint64_t((x >> bit) & 1) << (3 * bit) | std::uint64_t((y >> bit) & 1) << (3 * bit + 1) |
            std::uint64_t((z >> bit) & 1) << (3 * bit + 2);
  }
  return code;
}

/// Reads the OctoMap's leaves for the cells of `order` (sorted by treeOrder()), in one pass.
struct SampleWalker
{
  const std::vector<std::pair<std::uint64_t, std::size_t>>& order;
  std::vector<std::int8_t> values;
  std::size_t next = 0;
  void inner(unsigned, int, int, int, std::uint16_t) {}
  static constexpr bool VISITS_LEAVES = true;
  bool descend(unsigned) const { return true; }
  void innerDone(unsigned, int, int, int, bool) {}
  void leaf(unsigned level, int x, int y, int z, bool occupied)
  {
    const std::uint64_t first = treeOrder(unsigned(x) << level, unsigned(y) << level, unsigned(z) << level);
    const std::uint64_t end = first + (std::uint64_t(1) << (3 * level));
    while (next < order.size() && order[next].first < first)
    {
      ++next;  // in unknown space: stays -1
    }
    for (; next < order.size() && order[next].first < end; ++next)
    {
      values[order[next].second] = occupied ? 1 : 0;
    }
  }
};

/**
 * The OctoMap's value at each sampled cell's centre, read from the binary payload: 1 occupied,
 * 0 free, -1 unknown. One walk of the tree with the cells sorted in its order, so it costs the
 * tree's size and no tree is built (the terrain's has tens of millions of nodes).
 */
std::vector<std::int8_t> octomapAtCells(const mb::OctomapPayload& payload, const mb::GridSpec& spec,
                                        const std::vector<std::uint64_t>& sample)
{
  const octomap::OcTree lattice(spec.grid_size);
  std::vector<std::pair<std::uint64_t, std::size_t>> order(sample.size());
  for (std::size_t n = 0; n < sample.size(); ++n)
  {
    const CellIndex c = splitIndex(spec, sample[n]);
    const Eigen::Vector3d centre = mb::cellCenter(spec, c.i, c.j, c.k);
    const octomap::OcTreeKey key = lattice.coordToKey(centre.x(), centre.y(), centre.z());
    order[n] = { treeOrder(key[0], key[1], key[2]), n };
  }
  std::sort(order.begin(), order.end());
  SampleWalker walker{ order, std::vector<std::int8_t>(sample.size(), -1) };
  mb::walkBinaryStream(payload.binary, walker);
  return std::move(walker.values);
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

/// The peak of a child's run: "TAG baseline peak reset value..." on one line.
std::string peakLine(const char* tag, double baseline, bool reset, std::initializer_list<double> values)
{
  std::ostringstream line;
  line << std::setprecision(17) << tag << ' ' << baseline << ' '
       << std::max(procStatusBytes("VmHWM"), procStatusBytes("VmRSS")) << ' ' << (reset ? 1 : 0);
  for (const double value : values)
  {
    line << ' ' << value;
  }
  line << '\n';
  return line.str();
}

/// The stages of the node's path one call at a time, everything kept alive ("stages" mode).
std::string stagesReport(const mb::TriangleMesh& mesh, const mb::GridSpec& spec, int threads, double baseline)
{
  std::string report;
  spec.validate(NODE_CONFIG.max_cells);
  const std_msgs::Header header = benchHeader();
  mb::VoxelizeOptions voxelize = voxelizeOptions(threads);
  voxelize.headroom_bytes = mr::grid3DHeadroom(header);
  const mb::DenseGrid grid = mb::FastVoxelizer().voxelize(mesh, spec, voxelize);
  report += stageLine("voxelize", baseline);
  const std::vector<std::uint8_t> map2d = mb::project2d(mesh, grid, mb::ProjectionOptions(), false, threads);
  report += stageLine("project_2d", baseline);
  mb::OctomapHeadroom headroom;
  headroom.binary = headroom.full = mr::octomapHeadroom(header);
  const mb::OctomapPayload payload = mb::serializeOctomap(grid, true, true, threads, headroom);
  report += stageLine("octomap", baseline);
  const ros::SerializedMessage occupancy =
      ros::serialization::serializeMessage(mr::toOccupancyGrid(spec, map2d, header));
  const ros::SerializedMessage grid_3d = mr::serializeGrid3D(grid, header).bytes;
  report += stageLine("msg_grid_3d", baseline);
  const ros::SerializedMessage binary = mr::serializeOctomap(payload, true, header).bytes;
  const ros::SerializedMessage full = mr::serializeOctomap(payload, false, header).bytes;
  report += stageLine("msg_octomap", baseline);
  const ros::SerializedMessage markers =
      mr::serializeOccupiedCellsMarkers(mb::OccupiedCubes(payload, NODE_CONFIG.max_marker_cubes, mr::gridZKeys(spec)), spec, header)
          .bytes;
  report += stageLine("msg_markers", baseline);
  std::ostringstream line;
  line << "SIZES " << grid.cells().size() << ' ' << binary.num_bytes << ' ' << full.num_bytes << ' '
       << markers.num_bytes << '\n';
  return report + line.str();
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

/// Parses "TAG baseline peak reset values..." from a child's output into `peak` and `values`.
void parsePeak(const std::string& output, const char* tag, ChildPeak& peak, std::vector<double*> values)
{
  const std::size_t at = output.find(std::string(tag) + ' ');
  std::istringstream in(output.substr(std::min(at, output.size())));
  std::string read_tag;
  int reset = 0;
  in >> read_tag >> peak.baseline_bytes >> peak.peak_bytes >> reset;
  for (double* value : values)
  {
    in >> *value;
  }
  if (!in || read_tag != tag)
  {
    throw std::runtime_error(std::string("the memory child printed no ") + tag + " line");
  }
  peak.peak_reset = reset != 0;
  peak.measured = true;
}

MemoryResult measureMemoryInChild(const Case& c, int threads, bool stages)
{
  MemoryResult result;
  result.model_bytes = double(c.mesh->size() * sizeof(mb::Triangle));
  const std::uint64_t cells = c.spec.cellCount();
  try
  {
    parsePeak(runChild(c, threads, "setgrid"), "NODE", result.node, { &result.message_bytes });
    result.node_budget_bytes = nodeBudgetBytes(result.message_bytes, cells);
  }
  catch (const std::exception& e)
  {
    result.node.error = e.what();
  }
  try
  {
    parsePeak(runChild(c, threads, "cli"), "CLI", result.cli, { &result.largest_file_bytes, &result.files_bytes });
    result.cli_budget_bytes = cliBudgetBytes(result.largest_file_bytes, cells);
  }
  catch (const std::exception& e)
  {
    result.cli.error = e.what();
  }
  if (!stages)
  {
    return result;
  }
  try
  {
    std::istringstream lines(runChild(c, threads, "stages"));
    std::string line, tag;
    while (std::getline(lines, line))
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
    result.node.error += std::string(result.node.error.empty() ? "" : "; ") + "stages: " + e.what();
  }
  return result;
}

double median(const std::vector<double>& values)
{
  Timing t;
  t.seconds = values;
  return t.median();
}

/// The fast voxeliser, the reference, the stages one by one and the updateNode baseline: the
/// dense grid's measurements. Leaves the sample and the reference's decisions for the OctoMap check.
void measureDenseStages(const MeasureSettings& settings, const Case& c, CaseResult& result,
                        std::vector<std::uint64_t>& sample, std::vector<std::uint8_t>& decided)
{
  const mb::TriangleMesh& mesh = *c.mesh;
  const mb::GridSpec& spec = c.spec;
  const int runs = settings.runs;
  // Fast voxeliser, all threads and one thread (the result must not depend on the count).
  mb::DenseGrid grid;
  const mb::FastVoxelizer fast;
  result.fast = timeRuns(
      runs, [&]() { grid = fast.voxelize(mesh, spec, voxelizeOptions(settings.threads)); },
      [&]() { grid = mb::DenseGrid(); });
  result.occupied_3d = grid.occupiedCount();
  {
    mb::DenseGrid grid_1thread;
    result.fast_1thread = timeRuns(
        runs, [&]() { grid_1thread = fast.voxelize(mesh, spec, voxelizeOptions(1)); },
        [&]() { grid_1thread = mb::DenseGrid(); });
    result.thread_differences = countDifferences(grid, grid_1thread);
  }
  if (settings.fast_only)
  {
    std::vector<std::uint8_t> map2d = mb::project2d(mesh, grid, mb::ProjectionOptions(), false, settings.threads);
    result.occupied_2d = std::uint64_t(std::count_if(map2d.begin(), map2d.end(), [](std::uint8_t v) { return v; }));
    return;
  }

  // Reference: whole grid when small, else a uniform sample extrapolated.
  progress(c.id + ": reference");
  if (result.cells <= FULL_REFERENCE_MAX_CELLS)
  {
    const mb::ReferenceVoxelizer reference;
    mb::DenseGrid reference_grid;
    result.reference = timeRuns(
        runs, [&]() { reference_grid = reference.voxelize(mesh, spec, voxelizeOptions(settings.threads)); },
        [&]() { reference_grid = mb::DenseGrid(); });
    result.reference_s = result.reference.median();
    compareFull(grid, reference_grid, result);
    sample = sampleCells(spec, spec.cellCount());
    decided.assign(reference_grid.cells().begin(), reference_grid.cells().end());
  }
  else
  {
    sample = sampleCells(spec, settings.reference_sample);
    decided = probeReference(settings, mesh, spec, sample, result);
    result.compared = sample.size();
    for (std::size_t n = 0; n < sample.size(); ++n)
    {
      countMismatch(grid.cells()[sample[n]] != 0, decided[n] != 0, sample[n], result);
    }
  }
  classifyMismatches(mesh, spec, result);

  progress(c.id + ": 2D projection, OctoMap, markers");
  std::vector<std::uint8_t> map2d;
  result.project = timeRuns(
      runs, [&]() { map2d = mb::project2d(mesh, grid, mb::ProjectionOptions(), false, settings.threads); },
      [&]() { std::vector<std::uint8_t>().swap(map2d); });
  result.occupied_2d = std::uint64_t(std::count_if(map2d.begin(), map2d.end(), [](std::uint8_t v) { return v; }));

  mb::OctomapPayload payload;
  result.octomap = timeRuns(
      runs, [&]() { payload = mb::serializeOctomap(grid, true, true, settings.threads); },
      [&]() { payload = mb::OctomapPayload(); });
  result.octree_nodes = payload.node_count;
  if (result.cells <= UPDATE_NODE_MAX_CELLS)
  {
    progress(c.id + ": OctoMap by updateNode per cell");
    std::unique_ptr<octomap::OcTree> baseline;
    result.octomap_update_node =
        timeRuns(runs, [&]() { baseline = octreeByUpdateNode(grid); }, [&]() { baseline.reset(); });
    result.octomap_equal = baseline->size() == payload.node_count && payload.binary == treeBytes(*baseline, true) &&
                           payload.full == treeBytes(*baseline, false);
  }

  // The small messages as roscpp serialises them, and the markers (OccupiedCubes from the payload):
  // the grid_3d and OctoMap messages are written in place around the maps, a header each.
  const std_msgs::Header header = benchHeader();
  ros::SerializedMessage message;
  const auto timeMessage = [&](auto make) {
    return timeRuns(
        runs, [&]() { message = make(); }, [&]() { message = ros::SerializedMessage(); });
  };
  result.msg_occupancy = timeMessage([&]() {
    const nav_msgs::OccupancyGrid map = mr::toOccupancyGrid(spec, map2d, header);
    ros::serialization::serializeMessage(map.info);
    ros::serialization::serializeMessage(mr::toMapOffset(spec, header));
    return ros::serialization::serializeMessage(map);
  });
  result.msg_markers = timeMessage([&]() {
    return mr::serializeOccupiedCellsMarkers(mb::OccupiedCubes(payload, NODE_CONFIG.max_marker_cubes, mr::gridZKeys(spec)), spec, header)
        .bytes;
  });
}
}  // namespace

CaseResult measureCase(const MeasureSettings& settings, const Case& c)
{
  CaseResult result;
  result.c = c;
  const mb::TriangleMesh& mesh = *c.mesh;
  const mb::GridSpec& spec = c.spec;
  result.cells = spec.cellCount();
  result.large = result.cells > DENSE_MAX_CELLS;
  progress(c.id + ": " + spec.toString() + ", " + std::to_string(result.cells) + " cells, " +
           std::to_string(mesh.size()) + " triangles" + (result.large ? " (no dense grid in the bench)" : ""));

  std::vector<std::uint64_t> sample;
  std::vector<std::uint8_t> decided;
  if (result.large && settings.fast_only)
  {
    result.skipped = "no dense grid this large here, and --fast-only times only the dense voxeliser";
    return result;
  }
  if (!result.large)
  {
    measureDenseStages(settings, c, result, sample, decided);
    if (settings.fast_only)
    {
      return result;
    }
  }

  progress(c.id + ": set_grid path");
  std::vector<double> voxelize_s, project_s, octomap_s, messages_s;
  std::optional<PublishedBytes> last;
  try
  {
    result.setgrid = timeRuns(
        settings.runs,
        [&]() {
          last = runSetGrid(mesh, spec, settings.threads);
          voxelize_s.push_back(last->messages.maps->voxelize_seconds);
          project_s.push_back(last->messages.maps->project_seconds);
          octomap_s.push_back(last->messages.maps->octomap_seconds);
          messages_s.push_back(last->messages.messages_seconds);
        },
        [&]() { last.reset(); });
  }
  catch (const mb::MapBuilderError& e)
  {
    result.skipped = std::string("the node refuses it: ") + e.what();
    return result;
  }
  result.stage_voxelize = median(voxelize_s);
  result.stage_project = median(project_s);
  result.stage_octomap = median(octomap_s);
  result.stage_messages = median(messages_s);
  const mr::SetGridMessages& messages = last->messages;
  result.occupied_3d = messages.maps->occupied_3d;
  result.occupied_2d = messages.maps->occupied_2d;
  result.octree_nodes = messages.maps->octomap.node_count;
  result.bytes_occupancy = last->sent[0].num_bytes + last->sent[1].num_bytes + last->sent[5].num_bytes;
  result.bytes_octomap_binary = messages.octomap_binary.bytes.num_bytes;
  result.bytes_octomap_full = messages.octomap_full.bytes.num_bytes;
  result.bytes_grid_3d = messages.grid_3d.bytes.num_bytes;
  result.bytes_markers = messages.markers.bytes.num_bytes;
  result.marker_cubes = messages.marker_cubes;
  result.marker_leaves = messages.marker_leaves;
  result.marker_min_level = messages.marker_min_level;

  // The published OctoMap against the reference at the sampled cells (for a large case the only
  // check of the build's cells).
  if (result.large)
  {
    progress(c.id + ": reference (sampled)");
    sample = sampleCells(spec, settings.reference_sample);
    decided = probeReference(settings, mesh, spec, sample, result);
  }
  const std::vector<std::int8_t> octomap = octomapAtCells(messages.maps->octomap, spec, sample);
  result.octomap_compared = sample.size();
  for (std::size_t n = 0; n < sample.size(); ++n)
  {
    result.octomap_mismatches += octomap[n] != std::int8_t(decided[n] != 0);
  }
  last.reset();

  progress(c.id + ": peak memory of the node's and the CLI's paths (child processes)");
  result.memory = measureMemoryInChild(c, settings.threads, !result.large);
  return result;
}

/**
 * The child process: loads the model, resets the peak, then runs the node's set_grid path with every
 * message alive at once, as the node holds them while publishing (mode "setgrid"), the command-line
 * tool's build and files into a temporary folder ("cli"), or the node's stages one call at a time,
 * reporting the peak after each ("stages"). Prints on stdout.
 */
int memoryChild(const std::string& source, const std::string& spec_text, int threads, const std::string& mode)
{
  mb::GridSpec spec;
  if (!parseSpecArgument(spec_text, spec) || (mode != "setgrid" && mode != "cli" && mode != "stages"))
  {
    std::cerr << "map_builder_bench: bad --memory-child arguments '" << spec_text << "' '" << mode << "'\n";
    return 2;
  }
  std::string dir;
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
      report = peakLine("NODE", baseline, reset, { run.sentBytes() });
    }
    else if (mode == "cli")
    {
      dir = (fs::temp_directory_path() / "map_builder_bench_cli_XXXXXX").string();
      if (!mkdtemp(&dir[0]))
      {
        throw std::runtime_error("cannot create a temporary folder: " + std::string(std::strerror(errno)));
      }
      spec.validate(NODE_CONFIG.max_cells);
      const WrittenFiles files = runCli(mesh, spec, threads, dir);
      report = peakLine("CLI", baseline, reset, { files.largest_bytes, files.total_bytes });
    }
    else
    {
      report = stagesReport(mesh, spec, threads, baseline);
    }
    std::cout << report << std::flush;
  }
  catch (const std::exception& e)
  {
    std::cerr << "map_builder_bench: memory child: " << e.what() << "\n";
    if (!dir.empty())
    {
      std::error_code ignored;
      fs::remove_all(dir, ignored);
    }
    return 1;
  }
  if (!dir.empty())
  {
    std::error_code ignored;
    fs::remove_all(dir, ignored);
  }
  return 0;
}

}  // namespace map_builder::bench
