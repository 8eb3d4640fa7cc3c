#include "measurement.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <memory>
#include <optional>
#include <sstream>

#include "build_paths.h"
#include "map_builder/build/map_building.h"
#include "map_builder/build/projection_2d.h"
#include "map_builder/geometry/dense_grid.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/triangle_mesh.h"
#include "map_builder/octomap/occupied_cubes.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/reference/fcl_voxelizer.h"
#include "map_builder/ros/msg_conversions.h"
#include "map_builder/ros/serialized_messages.h"
#include "map_builder/util/errors.h"
#include "map_builder/voxel/voxelizer.h"
#include "memory_floor.h"
#include "reference_check.h"

namespace map_builder::bench
{
namespace mb = map_builder::core;
namespace mr = map_builder;

namespace
{
// ------------------------------------------------------------------------------------------ octomap baseline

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
    result.octomap_update_node = timeRuns(
        runs, [&]() { baseline = octreeByUpdateNode(grid); }, [&]() { baseline.reset(); });
    result.octomap_equal = baseline->size() == payload.node_count && payload.binary == treeBytes(*baseline, true) &&
                           payload.full == treeBytes(*baseline, false);
  }

  // The small messages as roscpp serialises them, and the markers (OccupiedCubes from the payload):
  // the grid_3d and OctoMap messages are written in place around the maps, a header each.
  const std_msgs::Header header = benchHeader();
  ros::SerializedMessage message;
  const auto timeMessage = [&](auto make)
  {
    return timeRuns(
        runs, [&]() { message = make(); }, [&]() { message = ros::SerializedMessage(); });
  };
  result.msg_occupancy = timeMessage(
      [&]()
      {
        const nav_msgs::OccupancyGrid map = mr::toOccupancyGrid(spec, map2d, header);
        ros::serialization::serializeMessage(map.info);
        ros::serialization::serializeMessage(mr::toMapOffset(spec, header));
        return ros::serialization::serializeMessage(map);
      });
  result.msg_markers = timeMessage(
      [&]()
      {
        return mr::serializeOccupiedCellsMarkers(
                   mb::OccupiedCubes(payload, NODE_CONFIG.max_marker_cubes, mb::gridZKeys(spec)), spec, header)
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
    // Each set_grid run is followed by one copy of each of its buffers into fresh pages (the memory
    // floor), so that both see the same load on this shared machine. timeRuns()' rules, run by run.
    double total = 0.0;
    for (int r = 0; r < settings.runs || (settings.runs > 1 && total < SHORT_STAGE_S && r < MAX_SHORT_RUNS); ++r)
    {
      const Timing run = timeRuns(
          1,
          [&]()
          {
            last = runSetGrid(mesh, spec, settings.threads);
            voxelize_s.push_back(last->messages.maps->voxelize_seconds);
            project_s.push_back(last->messages.maps->project_seconds);
            octomap_s.push_back(last->messages.maps->octomap_seconds);
            messages_s.push_back(last->messages.messages_seconds);
          },
          [&]() { last.reset(); });
      result.setgrid.seconds.push_back(run.seconds.front());
      total += run.seconds.front();
      if (r == 0)
      {
        result.floor = floorBuffers(*last);
      }
      timeFloorCopies(result.floor, settings.threads);
      if (r == 0 && settings.runs > 1 && run.seconds.front() > LONG_RUN_S)
      {
        result.setgrid.single_long_run = true;
        break;
      }
    }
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

}  // namespace map_builder::bench
