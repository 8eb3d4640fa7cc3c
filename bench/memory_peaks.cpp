#include "memory_peaks.h"

#include <malloc.h>
#include <stdlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "build_paths.h"
#include "map_builder/build/projection_2d.h"
#include "map_builder/geometry/dense_grid.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/triangle_mesh.h"
#include "map_builder/octomap/occupied_cubes.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/ros/msg_conversions.h"
#include "map_builder/ros/serialized_messages.h"
#include "map_builder/util/number_format.h"
#include "map_builder/util/subprocess.h"
#include "map_builder/voxel/voxelizer.h"
#include "peak_rss.h"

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
// ------------------------------------------------------------------------------------------ the child's arguments

std::string specArgument(const mb::GridSpec& spec)
{
  std::ostringstream out;
  out << core::formatFullPrecision(spec.origin_x) << ',' << core::formatFullPrecision(spec.origin_y) << ','
      << core::formatFullPrecision(spec.origin_z) << ',' << core::formatFullPrecision(spec.grid_size) << ','
      << spec.grid_number_x << ',' << spec.grid_number_y << ',' << spec.grid_number_z_hi << ','
      << spec.grid_number_z_lo;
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

// ------------------------------------------------------------------------------------------ the child's report

/// The peak RSS above `baseline` so far, and the RSS above it now.
std::string stageLine(const char* stage, double baseline)
{
  return std::string("STAGE ") + stage + ' ' + core::formatFullPrecision(procStatusBytes("VmHWM") - baseline) + ' ' +
         core::formatFullPrecision(procStatusBytes("VmRSS") - baseline) + '\n';
}

/// The peak of a child's run: "TAG baseline peak reset value..." on one line.
std::string peakLine(const char* tag, double baseline, bool reset, std::initializer_list<double> values)
{
  std::string line = std::string(tag) + ' ' + core::formatFullPrecision(baseline) + ' ' +
                     core::formatFullPrecision(std::max(procStatusBytes("VmHWM"), procStatusBytes("VmRSS"))) + ' ' +
                     (reset ? "1" : "0");
  for (const double value : values)
    line += ' ' + core::formatFullPrecision(value);
  return line + '\n';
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
      mr::serializeOccupiedCellsMarkers(mb::OccupiedCubes(payload, NODE_CONFIG.max_marker_cubes, mb::gridZKeys(spec)),
                                        spec, header)
          .bytes;
  report += stageLine("msg_markers", baseline);
  std::ostringstream line;
  line << "SIZES " << grid.cells().size() << ' ' << binary.num_bytes << ' ' << full.num_bytes << ' '
       << markers.num_bytes << '\n';
  return report + line.str();
}

// ------------------------------------------------------------------------------------------ the parent

/// Runs this executable as `--memory-child SOURCE SPEC THREADS MODE` and returns its stdout, or
/// throws with the reason.
std::string runChild(const Case& c, int threads, const std::string& mode)
{
  // This executable again, its stdout (the report lines) captured, its stderr the bench's own.
  core::SubprocessOptions options;
  options.stdin_mode = core::ChildStream::INHERIT;
  options.stderr_mode = core::ChildStream::INHERIT;
  const core::SubprocessResult child = core::runSubprocess(
      "/proc/self/exe",
      { "map_builder_bench", "--memory-child", c.source, specArgument(c.spec), std::to_string(threads), mode },
      options);
  if (!child.succeeded())
  {
    throw std::runtime_error("the memory child process failed (wait status " + std::to_string(child.wait_status) + ")");
  }
  return child.out;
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
}  // namespace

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
        fields >> result.grid_bytes >> result.octomap_binary_bytes >> result.octomap_full_bytes >> result.marker_bytes;
      }
    }
  }
  catch (const std::exception& e)
  {
    result.node.error += std::string(result.node.error.empty() ? "" : "; ") + "stages: " + e.what();
  }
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
