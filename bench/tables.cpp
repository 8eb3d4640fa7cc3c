#include "tables.h"

#include "map_builder/util/errors.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/map_builder_config.h"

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
constexpr double MIB = 1024.0 * 1024.0;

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

std::string fixedText(double value, int digits)
{
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << value;
  return out.str();
}

/// `seconds` per cell in nanoseconds.
std::string nanoseconds(double seconds, std::uint64_t cells)
{
  if (!(seconds > 0.0) || cells == 0)
  {
    return "-";
  }
  const double ns = seconds / double(cells) * 1e9;
  return fixedText(ns, ns < 10.0 ? 2 : 1);
}

const CaseResult* findHouse(const std::vector<CaseResult>& results, double cell)
{
  for (const CaseResult& r : results)
  {
    if (r.skipped.empty() && r.c.source == HOUSE_SOURCE && std::abs(r.c.cell_m - cell) < 1e-9 && r.setgrid.measured())
    {
      return &r;
    }
  }
  return nullptr;
}

}  // namespace

void printTables(std::ostream& out, const std::vector<CaseResult>& results, int threads, bool fast_only)
{
  Table voxels({ "case", "cells", "tris", "occupied", "reference", "ref mode", "fast", "fast 1T", "fast cells/s",
                 "fast/ref", "mismatch", "octomap/ref", "1T vs NT" });
  for (const CaseResult& r : results)
  {
    if (!r.skipped.empty())
    {
      continue;
    }
    const std::string mode =
        !r.reference.measured()
            ? "-"
            : r.reference_sampled ? "sampled " + formatCount(double(r.octomap_compared ? r.octomap_compared : r.compared))
                                  : std::string("full") + (r.reference.single_long_run ? " (1 run)" : "");
    voxels.add({ r.c.id, formatCount(double(r.cells)), formatCount(double(r.c.mesh->size())),
                 formatCount(double(r.occupied_3d)), r.reference.measured() ? formatSeconds(r.reference_s) : "-", mode,
                 formatTiming(r.fast), formatTiming(r.fast_1thread), cellsPerSecond(r.cells, r.fast),
                 formatRatio(r.speedup()),
                 !r.compared ? "-"
                             : std::to_string(r.mismatches()) + "/" + formatCount(double(r.compared)) +
                                   (r.mismatches() ? " (" + std::to_string(r.near_touching) + " near)" : ""),
                 !r.octomap_compared ? "-"
                                     : std::to_string(r.octomap_mismatches) + "/" + formatCount(double(r.octomap_compared)),
                 r.fast_1thread.measured() ? std::to_string(r.thread_differences) : "-" });
  }
  voxels.print(out, "Voxelisation (medians; " + std::to_string(threads) +
                        " threads; fast/ref = reference time / fast time; mismatch = cells where fast and "
                        "reference differ / cells compared (near: within 1e-6 m of touching); octomap/ref = the "
                        "same for the set_grid path's OctoMap at the compared cells' centres (unknown counts as "
                        "wrong); 1T vs NT = cells differing between 1 and N threads; grids over " +
                        formatCount(double(DENSE_MAX_CELLS)) + " cells get no dense grid here: '-')");
  if (fast_only)
  {
    return;
  }

  Table stages({ "case", "2D", "octomap", "updateNode", "octo speedup", "octo equal", "nodes", "markers", "cubes",
                 "leaves", "msg MiB" });
  for (const CaseResult& r : results)
  {
    if (!r.skipped.empty() || !r.setgrid.measured())
    {
      continue;
    }
    const double message_bytes = double(r.bytes_occupancy + r.bytes_octomap_binary + r.bytes_octomap_full +
                                        r.bytes_grid_3d + r.bytes_markers);
    stages.add({ r.c.id, formatTiming(r.project), formatTiming(r.octomap), formatTiming(r.octomap_update_node),
                 formatRatio(r.octomapSpeedup()),
                 r.octomap_update_node.measured() ? (r.octomap_equal ? "yes" : "NO") : "-",
                 formatCount(double(r.octree_nodes)), formatTiming(r.msg_markers), formatCount(double(r.marker_cubes)),
                 formatCount(double(r.marker_leaves)) + (r.marker_min_level ? " (merged)" : ""),
                 formatMiB(message_bytes) });
  }
  stages.print(out, "Stages (medians; octomap = serializeOctomap, both payloads; octo speedup = updateNode-per-cell "
                    "time / octomap time, octo equal = the payloads are byte for byte the updateNode tree's "
                    "writeBinaryData / writeData and the node counts equal (up to " +
                        formatCount(double(UPDATE_NODE_MAX_CELLS)) +
                        " cells); markers = OccupiedCubes and the marker array from the binary payload; cubes of "
                        "the occupied leaves; msg = every message publish() sends)");

  Table path({ "case", "cells", "set_grid", "setgrid/vox", "octo/vox", "ns/cell", "voxelise", "2D", "octomap",
               "messages" });
  for (const CaseResult& r : results)
  {
    if (!r.skipped.empty() || !r.setgrid.measured())
    {
      continue;
    }
    const double total = r.stage_voxelize + r.stage_project + r.stage_octomap + r.stage_messages;
    const double vox = r.voxelizeSeconds();
    path.add({ r.c.id, formatCount(double(r.cells)), formatTiming(r.setgrid),
               formatRatio(vox > 0.0 ? r.setgrid.median() / vox : 0.0),
               formatRatio(vox > 0.0 ? r.stage_octomap / vox : 0.0), nanoseconds(r.setgrid.median(), r.cells),
               percent(r.stage_voxelize, total), percent(r.stage_project, total), percent(r.stage_octomap, total),
               percent(r.stage_messages, total) });
  }
  path.print(out, "set_grid path (the node's buildSetGridMessages() + the bytes publish() sends for every topic; "
                  "setgrid/vox and octo/vox = set_grid and its OctoMap stage against the fast voxelisation (a "
                  "large case: its own voxelise stage); ns/cell = set_grid time per cell; stage shares of the "
                  "stages' summed times (OctoMap, 2D and the messages run side by side))");

  const CaseResult* house = findHouse(results, 0.05);
  if (house)
  {
    Table cost({ "case", "voxelise", "2D", "octomap", "markers", "set_grid", "vs house@0.05" });
    const std::vector<double> base = house->stageCosts();
    for (const CaseResult& r : results)
    {
      if (!r.skipped.empty() || !r.setgrid.measured())
      {
        continue;
      }
      std::vector<std::string> row = { r.c.id };
      const std::vector<double> costs = r.stageCosts();
      for (const double c : costs)
      {
        row.push_back(nanoseconds(c, r.cells));
      }
      std::string ratios;
      for (std::size_t n = 0; n < costs.size(); ++n)
      {
        const double ratio = (costs[n] / double(r.cells)) / (base[n] / double(house->cells));
        ratios += (n ? " " : "") + (std::isfinite(ratio) ? fixedText(ratio, 2) : std::string("-"));
      }
      row.push_back(ratios);
      cost.add(row);
    }
    cost.print(out, "Cost per cell, ns (median time / cells of each stage run on its own: the fast voxeliser, the "
                    "2D projection, serializeOctomap, the markers; then the whole set_grid; a large case has only "
                    "its set_grid stages, which overlap; vs house@0.05 = each column's per-cell cost over the "
                    "house's at 0.05 m)");
  }

  Table memory({ "case", "node peak", "messages", "node budget", "node", "CLI peak", "largest file", "CLI budget",
                 "CLI", "node RSS", "CLI RSS" });
  for (const CaseResult& r : results)
  {
    const MemoryResult& m = r.memory;
    if (!r.skipped.empty() || !(m.node.measured || m.cli.measured))
    {
      continue;
    }
    const auto verdict = [](const ChildPeak& p, bool ok) {
      return p.measured ? std::string(ok ? "ok" : "OVER") + (p.peak_reset ? "" : " (no reset)") : "error";
    };
    memory.add({ r.c.id, m.node.measured ? formatMiB(m.node.deltaBytes()) : "-", formatMiB(m.message_bytes),
                 formatMiB(m.node_budget_bytes), verdict(m.node, m.nodeWithinBudget()),
                 m.cli.measured ? formatMiB(m.cli.deltaBytes()) : "-", formatMiB(m.largest_file_bytes),
                 formatMiB(m.cli_budget_bytes), verdict(m.cli, m.cliWithinBudget()),
                 m.node.measured ? formatMiB(m.node.peak_bytes) : "-",
                 m.cli.measured ? formatMiB(m.cli.peak_bytes) : "-" });
  }
  memory.print(out, "Peak memory, MiB, each path in a child process (peak = peak RSS above the loaded model; node = "
                    "buildSetGridMessages() with every latched message alive, budget = those messages + 1 B/cell + "
                    "64 MiB; CLI = map_builder_cli's build and files, budget = 1 B/cell + its largest file + 64 "
                    "MiB; RSS = the whole process's peak, model and libraries included)");

  Table stage_memory({ "case", "voxelise", "2D", "octomap", "+grid3d", "+octo msgs", "+markers", "grid", "octo bin",
                       "octo full", "markers" });
  for (const CaseResult& r : results)
  {
    const MemoryResult& m = r.memory;
    if (!r.skipped.empty() || m.stages.empty())
    {
      continue;
    }
    std::vector<std::string> row = { r.c.id };
    for (const StagePeak& stage : m.stages)
    {
      row.push_back(formatMiB(stage.peak_bytes));
    }
    row.resize(7);
    for (double bytes : { m.grid_bytes, m.octomap_binary_bytes, m.octomap_full_bytes, m.marker_bytes })
    {
      row.push_back(formatMiB(bytes));
    }
    stage_memory.add(row);
  }
  stage_memory.print(out, "Memory by stage, MiB (peak RSS above the loaded model after each of the node's stages, run "
                          "one by one with everything kept alive; the messages are written around the grid and the "
                          "payloads; then the sizes of the grid and the messages)");
}

namespace
{
const CaseResult* findCase(const std::vector<CaseResult>& results, bool sample_world, double cell)
{
  for (const CaseResult& r : results)
  {
    if (r.skipped.empty() && r.c.sample_world == sample_world && std::abs(r.c.cell_m - cell) < 1e-9 &&
        r.setgrid.measured() && r.c.source != HOUSE_SOURCE)
    {
      return &r;
    }
  }
  return nullptr;
}

const CaseResult* findSource(const std::vector<CaseResult>& results, const char* source, double cell)
{
  for (const CaseResult& r : results)
  {
    if (r.skipped.empty() && r.c.source == source && std::abs(r.c.cell_m - cell) < 1e-9 && r.setgrid.measured())
    {
      return &r;
    }
  }
  return nullptr;
}

const CaseResult* findAny(const std::vector<CaseResult>& results, const char* source)
{
  for (const CaseResult& r : results)
  {
    if (r.c.source == source)
    {
      return &r;
    }
  }
  return nullptr;
}
}  // namespace

std::vector<TargetLine> evaluateTargets(const std::vector<CaseResult>& results)
{
  std::vector<TargetLine> lines;
  {
    TargetLine speed{ "fast >= 1000x the FCL reference on every case with >= 1M cells", "n/a",
                      "no case with >= 1M cells" };
    TargetLine agree{ "fast == reference on every cell compared (doc/contract.md section 2, generic grids)", "n/a", "no cell compared" };
    TargetLine octomap{ "the set_grid path's OctoMap == reference at every compared cell's centre", "n/a",
                        "no cell compared" };
    double worst = 0.0;
    std::string worst_case, offenders, octomap_offenders;
    std::uint64_t mismatches = 0, near = 0, compared = 0, octomap_wrong = 0, octomap_compared = 0;
    bool any = false;
    for (const CaseResult& r : results)
    {
      if (!r.skipped.empty())
      {
        continue;
      }
      octomap_wrong += r.octomap_mismatches;
      octomap_compared += r.octomap_compared;
      if (r.octomap_mismatches)
      {
        octomap_offenders += (octomap_offenders.empty() ? "" : ", ") + r.c.id + " " + std::to_string(r.octomap_mismatches);
      }
      if (!r.compared)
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
    if (octomap_compared)
    {
      octomap.status = octomap_wrong == 0 ? "PASS" : "FAIL";
      octomap.detail = std::to_string(octomap_wrong) + " wrong or unknown in " + std::to_string(octomap_compared) +
                       " cells" + (octomap_wrong ? " (" + octomap_offenders + ")" : "");
    }
    lines.push_back(speed);
    lines.push_back(agree);
    lines.push_back(octomap);
  }
  lines.push_back({ "fast >= 3x Open3D VoxelGrid.create_from_triangle_mesh_within_bounds", "n/a",
                    "run scripts/bench_peers" });
  {
    TargetLine line{ "set_grid path <= 3x fast voxelisation on grids >= 10M cells of 0.05 m and coarser", "n/a",
                     "no such case (add --house)" };
    std::string detail;
    bool ok = true, any = false;
    for (const CaseResult& r : results)
    {
      if (r.skipped.empty() && r.setgrid.measured() && r.fast.measured() && r.cells >= SETGRID_TARGET_MIN_CELLS &&
          r.c.cell_m >= LINEARITY_COARSE_M - 1e-9)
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
    TargetLine line{ "house at 0.02 m: OctoMap stage <= 2x fast voxelisation, set_grid <= 4x", "n/a",
                     "needs --house" };
    if (const CaseResult* fine = findSource(results, HOUSE_SOURCE, LINEARITY_FINE_M))
    {
      const double vox = fine->voxelizeSeconds();
      const double octo = fine->stage_octomap / vox, total = fine->setgrid.median() / vox;
      line.status = octo <= TARGET_FINE_OCTOMAP_OVER_VOXELIZE && total <= TARGET_FINE_SETGRID_OVER_VOXELIZE ? "PASS"
                                                                                                           : "FAIL";
      line.detail = "OctoMap " + formatRatio(octo) + ", set_grid " + formatRatio(total) + " (voxelise " +
                    formatSeconds(vox) + ")";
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
      if (r.skipped.empty() && r.octomap_update_node.measured() && r.cells >= REFERENCE_TARGET_MIN_CELLS)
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
  const auto budgetLine = [&](const char* name, bool node) {
    TargetLine line{ name, "n/a", "no case measured" };
    bool any = false, ok = true;
    double worst_fraction = 0.0;
    std::string worst_case, errors;
    for (const CaseResult& r : results)
    {
      const MemoryResult& m = r.memory;
      const ChildPeak& peak = node ? m.node : m.cli;
      if (!r.skipped.empty())
      {
        continue;
      }
      if (!peak.error.empty())
      {
        ok = false;
        errors += (errors.empty() ? "" : ", ") + r.c.id + ": " + peak.error;
      }
      if (!peak.measured)
      {
        continue;
      }
      any = true;
      const double budget = node ? m.node_budget_bytes : m.cli_budget_bytes;
      ok = ok && (node ? m.nodeWithinBudget() : m.cliWithinBudget());
      const double fraction = peak.deltaBytes() / budget;
      if (fraction >= worst_fraction)
      {
        worst_fraction = fraction;
        worst_case = r.c.id + " " + formatMiB(peak.deltaBytes()) + " of " + formatMiB(budget) + " MiB";
      }
    }
    if (any || !errors.empty())
    {
      line.status = ok ? "PASS" : "FAIL";
      line.detail = any ? "closest " + worst_case + " (" + fixedText(100.0 * worst_fraction, 0) + "% of budget)" : "";
      if (!errors.empty())
      {
        line.detail += (line.detail.empty() ? "" : "; ") + errors;
      }
    }
    return line;
  };
  lines.push_back(budgetLine("node peak memory <= its latched messages + 1 B/cell + 64 MiB", true));
  lines.push_back(budgetLine("CLI peak memory <= 1 B/cell + its largest file + 64 MiB", false));
  {
    TargetLine line{ "cost per cell at 0.02 m <= at 0.05 m (sample world: fast, set_grid; house: every stage on its own "
                     "and set_grid)",
                     "n/a",
                     "needs the sample world or the house at 0.05 and 0.02 m" };
    std::string detail;
    bool ok = true, any = false;
    const CaseResult* coarse = findCase(results, true, LINEARITY_COARSE_M);
    const CaseResult* fine = findCase(results, true, LINEARITY_FINE_M);
    auto growth = [](const CaseResult& fine_case, double fine_s, const CaseResult& coarse_case, double coarse_s) {
      return (fine_s / double(fine_case.cells)) / (coarse_s / double(coarse_case.cells));
    };
    if (coarse && fine)
    {
      const double fast_growth = growth(*fine, fine->fast.median(), *coarse, coarse->fast.median());
      const double setgrid_growth = growth(*fine, fine->setgrid.median(), *coarse, coarse->setgrid.median());
      any = true;
      ok = fast_growth <= TARGET_PER_CELL_GROWTH && setgrid_growth <= TARGET_PER_CELL_GROWTH;
      detail = "sample world 0.02/0.05: fast " + fixedText(fast_growth, 2) + ", set_grid " +
               fixedText(setgrid_growth, 2);
    }
    const CaseResult* house_coarse = findSource(results, HOUSE_SOURCE, LINEARITY_COARSE_M);
    const CaseResult* house_fine = findSource(results, HOUSE_SOURCE, LINEARITY_FINE_M);
    if (house_coarse && house_fine)
    {
      const char* names[5] = { "voxelise", "2D", "octomap", "markers", "set_grid" };
      const std::vector<double> fine_s = house_fine->stageCosts(), coarse_s = house_coarse->stageCosts();
      detail += std::string(detail.empty() ? "" : "; ") + "house 0.02/0.05:";
      for (int n = 0; n < 5; ++n)
      {
        const double g = growth(*house_fine, fine_s[n], *house_coarse, coarse_s[n]);
        ok = ok && g <= TARGET_PER_CELL_GROWTH;
        detail += std::string(" ") + names[n] + " " + fixedText(g, 2);
      }
      any = true;
    }
    if (any)
    {
      line.status = ok ? "PASS" : "FAIL";
      line.detail = detail;
    }
    lines.push_back(line);
  }
  {
    TargetLine line{ "terrain at 0.1 m: node and CLI complete, peak RSS <= 2 GB, set_grid per cell <= house@0.05's",
                     "n/a", "needs --terrain" };
    if (const CaseResult* terrain = findAny(results, TERRAIN_SOURCE))
    {
      const CaseResult* house = findSource(results, HOUSE_SOURCE, LINEARITY_COARSE_M);
      const MemoryResult& m = terrain->memory;
      if (!terrain->skipped.empty())
      {
        line.status = "FAIL";
        line.detail = terrain->skipped;
      }
      else
      {
        const bool completed = m.node.measured && m.cli.measured;
        const bool small = completed && m.node.peak_bytes <= TARGET_TERRAIN_PEAK_BYTES &&
                           m.cli.peak_bytes <= TARGET_TERRAIN_PEAK_BYTES;
        const double per_cell = terrain->setgrid.median() / double(terrain->cells);
        const double house_per_cell = house ? house->setgrid.median() / double(house->cells) : 0.0;
        line.status = small && house && per_cell <= house_per_cell ? "PASS" : "FAIL";
        line.detail = "peak RSS node " + (m.node.measured ? formatMiB(m.node.peak_bytes) : "error " + m.node.error) +
                      ", CLI " + (m.cli.measured ? formatMiB(m.cli.peak_bytes) : "error " + m.cli.error) +
                      " MiB; set_grid " + nanoseconds(terrain->setgrid.median(), terrain->cells) + " ns/cell" +
                      (house ? " against the house's " + nanoseconds(house->setgrid.median(), house->cells)
                             : std::string(" (no house@0.05 to compare: add --house)"));
      }
    }
    lines.push_back(line);
  }
  {
    TargetLine line{ "markers <= max_marker_cubes cubes", "n/a", "" };
    std::uint64_t most = 0;
    std::string most_case;
    bool any = false;
    for (const CaseResult& r : results)
    {
      if (r.skipped.empty() && r.setgrid.measured())
      {
        any = true;
        if (r.marker_cubes >= most)
        {
          most = r.marker_cubes;
          most_case = r.c.id;
        }
      }
    }
    if (any)
    {
      const std::uint64_t limit = mb::MapBuilderConfig().max_marker_cubes;
      line.status = most <= limit ? "PASS" : "FAIL";
      line.detail = "most " + std::to_string(most) + " (" + most_case + ") of " + std::to_string(limit);
    }
    lines.push_back(line);
  }
  return lines;
}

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
