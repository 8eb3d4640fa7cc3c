#include "json_report.h"

#include <cmath>
#include <cstdint>
#include <thread>

namespace map_builder::bench
{
namespace mb = map_builder::core;

Json jsonNumber(double value)
{
  // Below 2^53 every whole double is exactly an integer.
  constexpr double EXACT_INTEGERS = 9007199254740992.0;
  if (std::isfinite(value) && value == std::floor(value) && std::abs(value) < EXACT_INTEGERS)
  {
    return Json(std::int64_t(value));
  }
  return Json(value);
}

Json specJson(const mb::GridSpec& spec)
{
  Json json = Json::object();
  json["origin_x"] = jsonNumber(spec.origin_x);
  json["origin_y"] = jsonNumber(spec.origin_y);
  json["origin_z"] = jsonNumber(spec.origin_z);
  json["grid_size"] = jsonNumber(spec.grid_size);
  json["grid_number_x"] = int(spec.grid_number_x);
  json["grid_number_y"] = int(spec.grid_number_y);
  json["grid_number_z_hi"] = int(spec.grid_number_z_hi);
  json["grid_number_z_lo"] = int(spec.grid_number_z_lo);
  return json;
}

Json vectorJson(const Eigen::Vector3d& v)
{
  return Json::array({ jsonNumber(v.x()), jsonNumber(v.y()), jsonNumber(v.z()) });
}

std::string jsonText(const Json& json)
{
  // Non-finite numbers are written as null, as JSON has no other spelling for them.
  return json.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

namespace
{
Json timingJson(const Timing& timing)
{
  Json json = Json::object();
  json["median_s"] = jsonNumber(timing.median());
  json["runs"] = int(timing.seconds.size());
  json["single_long_run"] = timing.single_long_run;
  Json seconds = Json::array();
  for (const double s : timing.seconds)
  {
    seconds.push_back(jsonNumber(s));
  }
  json["seconds"] = seconds;
  return json;
}

/// Null when the case has not been measured (or the stage was not run).
Json optionalTiming(const Timing& timing)
{
  return timing.measured() ? timingJson(timing) : Json(nullptr);
}

Json peakJson(const ChildPeak& peak)
{
  Json json = Json::object();
  json["measured"] = peak.measured;
  json["error"] = peak.error;
  json["peak_reset"] = peak.peak_reset;
  json["baseline_rss_bytes"] = jsonNumber(peak.baseline_bytes);
  json["peak_rss_bytes"] = jsonNumber(peak.peak_bytes);
  json["peak_above_model_bytes"] = jsonNumber(peak.deltaBytes());
  return json;
}

Json memoryJson(const MemoryResult& m)
{
  Json stages = Json::array();
  for (const StagePeak& stage : m.stages)
  {
    Json json = Json::object();
    json["stage"] = stage.name;
    json["peak_bytes"] = jsonNumber(stage.peak_bytes);
    json["live_bytes"] = jsonNumber(stage.live_bytes);
    stages.push_back(json);
  }
  Json json = Json::object();
  json["model_bytes"] = jsonNumber(m.model_bytes);
  json["node"] = peakJson(m.node);
  json["node_message_bytes"] = jsonNumber(m.message_bytes);
  json["node_budget_bytes"] = jsonNumber(m.node_budget_bytes);
  json["node_within_budget"] = m.nodeWithinBudget();
  json["cli"] = peakJson(m.cli);
  json["cli_largest_file_bytes"] = jsonNumber(m.largest_file_bytes);
  json["cli_files_bytes"] = jsonNumber(m.files_bytes);
  json["cli_budget_bytes"] = jsonNumber(m.cli_budget_bytes);
  json["cli_within_budget"] = m.cliWithinBudget();
  json["stages"] = stages;
  json["grid_bytes"] = jsonNumber(m.grid_bytes);
  json["octomap_binary_bytes"] = jsonNumber(m.octomap_binary_bytes);
  json["octomap_full_bytes"] = jsonNumber(m.octomap_full_bytes);
  json["marker_bytes"] = jsonNumber(m.marker_bytes);
  return json;
}

Json caseJson(const CaseResult& r)
{
  Json json = Json::object();
  json["id"] = r.c.id;
  json["model"] = r.c.model;
  json["source"] = r.c.source;
  json["default_case"] = r.c.default_case;
  json["cell_size"] = jsonNumber(r.c.cell_m);
  json["spec"] = specJson(r.c.spec);
  json["min_bound"] = vectorJson(mb::gridMin(r.c.spec));
  json["max_bound"] = vectorJson(mb::gridMax(r.c.spec));
  json["cells"] = r.cells;
  json["triangles"] = std::uint64_t(r.c.mesh ? r.c.mesh->size() : 0);
  if (!r.skipped.empty())
  {
    json["skipped"] = r.skipped;
    return json;
  }
  json["notes"] = r.notes;
  json["occupied_3d"] = r.occupied_3d;
  json["occupied_2d"] = r.occupied_2d;
  json["fast"] = optionalTiming(r.fast);
  json["fast_1thread"] = optionalTiming(r.fast_1thread);
  json["thread_count_differences"] = r.thread_differences;
  if (r.reference.measured())
  {
    Json reference = Json::object();
    reference["mode"] = r.reference_sampled ? "sampled" : "full";
    reference["seconds"] = jsonNumber(r.reference_s);
    reference["probe_build_s"] = jsonNumber(r.reference_build_s);
    reference["timing"] = timingJson(r.reference);
    reference["compared_cells"] = r.compared;
    reference["mismatches"] = r.mismatches();
    reference["fast_only"] = r.fast_only;
    reference["reference_only"] = r.reference_only;
    reference["classified"] = std::uint64_t(r.mismatch_cells.size());
    reference["near_touching"] = r.near_touching;
    json["reference"] = reference;
    json["speedup_reference_over_fast"] = jsonNumber(r.speedup());
  }
  json["project_2d"] = optionalTiming(r.project);
  json["octomap"] = optionalTiming(r.octomap);
  json["octomap_update_node"] = optionalTiming(r.octomap_update_node);
  if (r.octomap.measured())
  {
    json["octomap_equal_to_update_node"] = r.octomap_equal;
    json["octree_nodes"] = std::uint64_t(r.octree_nodes);
    json["speedup_update_node_over_octomap"] = jsonNumber(r.octomapSpeedup());
  }
  if (r.octomap_compared)
  {
    json["octomap_compared_cells"] = r.octomap_compared;
    json["octomap_mismatches"] = r.octomap_mismatches;
  }
  if (r.setgrid.measured())
  {
    Json messages = Json::object();
    messages["occupancy_grid"] = optionalTiming(r.msg_occupancy);
    messages["markers"] = optionalTiming(r.msg_markers);
    messages["bytes_occupancy_grid"] = std::uint64_t(r.bytes_occupancy);
    messages["bytes_octomap_binary"] = std::uint64_t(r.bytes_octomap_binary);
    messages["bytes_octomap_full"] = std::uint64_t(r.bytes_octomap_full);
    messages["bytes_grid_3d"] = std::uint64_t(r.bytes_grid_3d);
    messages["bytes_markers"] = std::uint64_t(r.bytes_markers);
    messages["marker_cubes"] = r.marker_cubes;
    messages["marker_leaves"] = r.marker_leaves;
    messages["marker_min_level"] = int(r.marker_min_level);
    Json stages = Json::object();
    stages["voxelize"] = jsonNumber(r.stage_voxelize);
    stages["project_2d"] = jsonNumber(r.stage_project);
    stages["octomap"] = jsonNumber(r.stage_octomap);
    stages["messages"] = jsonNumber(r.stage_messages);
    json["messages"] = messages;
    // A large case has no OctoMap stage of its own, so its node count is written here; a dense case's
    // keeps its place above.
    json["octree_nodes"] = std::uint64_t(r.octree_nodes);
    json["large"] = r.large;
    json["setgrid"] = timingJson(r.setgrid);
    json["setgrid_stages_median_s"] = stages;
    json["setgrid_over_fast_voxelize"] = jsonNumber(r.setgridOverVoxelize());
    Json floor = Json::object();
    Json buffers = Json::array();
    for (const FloorBuffer& buffer : r.floor.buffers)
    {
      Json b = Json::object();
      b["buffer"] = buffer.name;
      b["bytes"] = std::uint64_t(buffer.bytes);
      b["memcpy_fresh_pages"] = timingJson(buffer.copy);
      b["memcpy_resident_pages"] = timingJson(buffer.copy_hot);
      buffers.push_back(b);
    }
    floor["buffers"] = buffers;
    floor["bytes"] = jsonNumber(r.floor.bytes());
    floor["seconds"] = jsonNumber(r.floor.seconds());
    floor["bandwidth_bytes_per_s"] = jsonNumber(r.floor.bandwidth());
    floor["resident_pages_seconds"] = jsonNumber(r.floor.hotSeconds());
    json["memory_floor"] = floor;
    json["setgrid_over_memory_floor"] = jsonNumber(r.setgridOverFloor());
  }
  const MemoryResult& m = r.memory;
  if (m.node.measured || !m.node.error.empty() || m.cli.measured || !m.cli.error.empty())
  {
    json["memory"] = memoryJson(m);
  }
  return json;
}
}  // namespace

std::string jsonReport(const std::vector<CaseResult>& results, const std::vector<TargetLine>& targets, int threads,
                       int runs, bool fast_only)
{
  Json cases = Json::array();
  for (const CaseResult& r : results)
  {
    cases.push_back(caseJson(r));
  }
  Json target_objects = Json::array();
  for (const TargetLine& t : targets)
  {
    Json json = Json::object();
    json["target"] = t.name;
    json["status"] = t.status;
    json["detail"] = t.detail;
    target_objects.push_back(json);
  }
  Json json = Json::object();
  json["tool"] = "map_builder_bench";
  json["threads"] = threads;
  json["runs"] = runs;
  json["hardware_threads"] = int(std::thread::hardware_concurrency());
  json["fast_only"] = fast_only;
  json["cases"] = cases;
  json["targets"] = target_objects;
  return jsonText(json);
}

}  // namespace map_builder::bench
