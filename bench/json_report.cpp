#include "json_report.h"

#include "map_builder/util/errors.h"
#include "map_builder/geometry/grid_spec.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <thread>

namespace map_builder::bench
{
namespace fs = std::filesystem;
namespace mb = map_builder::core;

namespace
{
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
  if (r.octomap_compared)
  {
    object.add("octomap_compared_cells", r.octomap_compared).add("octomap_mismatches", r.octomap_mismatches);
  }
  if (r.setgrid.measured())
  {
    JsonObject messages;
    addTiming(messages, "occupancy_grid", r.msg_occupancy, in + 2);
    addTiming(messages, "markers", r.msg_markers, in + 2);
    messages.add("bytes_occupancy_grid", std::uint64_t(r.bytes_occupancy))
        .add("bytes_octomap_binary", std::uint64_t(r.bytes_octomap_binary))
        .add("bytes_octomap_full", std::uint64_t(r.bytes_octomap_full))
        .add("bytes_grid_3d", std::uint64_t(r.bytes_grid_3d))
        .add("bytes_markers", std::uint64_t(r.bytes_markers))
        .add("marker_cubes", r.marker_cubes)
        .add("marker_leaves", r.marker_leaves)
        .add("marker_min_level", int(r.marker_min_level));
    object.raw("messages", messages.str(in))
        .add("octree_nodes", std::uint64_t(r.octree_nodes))
        .add("large", r.large)
        .raw("setgrid", jsonTiming(r.setgrid, in))
        .raw("setgrid_stages_median_s", JsonObject()
                                            .add("voxelize", r.stage_voxelize)
                                            .add("project_2d", r.stage_project)
                                            .add("octomap", r.stage_octomap)
                                            .add("messages", r.stage_messages)
                                            .str(in))
        .add("setgrid_over_fast_voxelize", r.setgridOverVoxelize());
  }
  const MemoryResult& m = r.memory;
  if (m.node.measured || !m.node.error.empty() || m.cli.measured || !m.cli.error.empty())
  {
    auto peak = [&](const ChildPeak& p, int pad) {
      return JsonObject()
          .add("measured", p.measured)
          .add("error", p.error)
          .add("peak_reset", p.peak_reset)
          .add("baseline_rss_bytes", p.baseline_bytes)
          .add("peak_rss_bytes", p.peak_bytes)
          .add("peak_above_model_bytes", p.deltaBytes())
          .str(pad);
    };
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
                             .add("model_bytes", m.model_bytes)
                             .raw("node", peak(m.node, in + 2))
                             .add("node_message_bytes", m.message_bytes)
                             .add("node_budget_bytes", m.node_budget_bytes)
                             .add("node_within_budget", m.nodeWithinBudget())
                             .raw("cli", peak(m.cli, in + 2))
                             .add("cli_largest_file_bytes", m.largest_file_bytes)
                             .add("cli_files_bytes", m.files_bytes)
                             .add("cli_budget_bytes", m.cli_budget_bytes)
                             .add("cli_within_budget", m.cliWithinBudget())
                             .raw("stages", jsonArray(stages, in + 2))
                             .add("grid_bytes", m.grid_bytes)
                             .add("octomap_binary_bytes", m.octomap_binary_bytes)
                             .add("octomap_full_bytes", m.octomap_full_bytes)
                             .add("marker_bytes", m.marker_bytes)
                             .str(in));
  }
  return object.str(indent);
}
}  // namespace

std::string jsonReport(const std::vector<CaseResult>& results, const std::vector<TargetLine>& targets, int threads,
                       int runs, bool fast_only)
{
  std::vector<std::string> cases, target_objects;
  for (const CaseResult& r : results)
  {
    cases.push_back(jsonCase(r, 4));
  }
  for (const TargetLine& t : targets)
  {
    target_objects.push_back(JsonObject().add("target", t.name).add("status", t.status).add("detail", t.detail).str(4));
  }
  return JsonObject()
             .add("tool", "map_builder_bench")
             .add("threads", threads)
             .add("runs", runs)
             .add("hardware_threads", int(std::thread::hardware_concurrency()))
             .add("fast_only", fast_only)
             .raw("cases", jsonArray(cases, 2))
             .raw("targets", jsonArray(target_objects, 2))
             .str() +
         "\n";
}

std::string exportCase(const std::string& dir, const CaseResult& r, const mb::DenseGrid* grid)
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
  return jsonString(file + ".json");
}

std::string exportManifest(const std::vector<std::string>& manifest, int threads)
{
  return JsonObject().add("threads", threads).raw("cases", jsonArray(manifest, 2)).str() + "\n";
}

}  // namespace map_builder::bench
