#include "text_report.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <string>
#include <utility>

#include "map_builder/build/map_building.h"
#include "map_builder/util/number_format.h"
#include "text_format.h"

namespace map_builder::bench
{
namespace mb = map_builder::core;

namespace
{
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
    auto line = [&](const std::vector<std::string>& row)
    {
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
}  // namespace

void printPreamble(std::ostream& out, const std::vector<CaseResult>& results, int threads, int runs)
{
  out << "map_builder_bench: " << threads << " threads, median of " << runs
      << " runs per stage (a stage whose first run exceeds " << LONG_RUN_S << " s is run once; one of "
      << SHORT_STAGE_S * 1e3 << " ms or less in all is repeated for " << SHORT_STAGE_S * 1e3 << " ms, up to "
      << MAX_SHORT_RUNS << " runs)\n";
  out << "grids: model bounds + margin, origin (0.37, 0.61, 0.23) cell off the lattice (generic position)\n";
  out << "allocator: freed buffers up to " << mb::REUSED_BUFFER_MAX_BYTES / (1024 * 1024)
      << " MiB stay in the heap for reuse (keepFreedMemoryForReuse(), as the node); each timed run starts from "
         "a trimmed heap (releaseFreedMemory()), as the node's first build after loading and the CLI's: larger "
         "buffers are fresh pages\n";
  for (const CaseResult& r : results)
  {
    if (!r.skipped.empty())
    {
      out << "  skipped " << r.c.id << ": " << r.skipped << "\n";
    }
    for (const std::string& note : r.notes)
    {
      out << "  note " << r.c.id << ": " << note << "\n";
    }
  }
}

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
    const std::uint64_t sampled_cells = r.octomap_compared ? r.octomap_compared : r.compared;
    std::string mode = "-";
    if (r.reference.measured())
    {
      mode = r.reference_sampled ? "sampled " + formatCount(double(sampled_cells))
                                 : std::string("full") + (r.reference.single_long_run ? " (1 run)" : "");
    }
    voxels.add(
        { r.c.id, formatCount(double(r.cells)), formatCount(double(r.c.mesh->size())),
          formatCount(double(r.occupied_3d)), r.reference.measured() ? formatSeconds(r.reference_s) : "-", mode,
          formatTiming(r.fast), formatTiming(r.fast_1thread), cellsPerSecond(r.cells, r.fast), formatRatio(r.speedup()),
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
    const double message_bytes =
        double(r.bytes_occupancy + r.bytes_octomap_binary + r.bytes_octomap_full + r.bytes_grid_3d + r.bytes_markers);
    stages.add(
        { r.c.id, formatTiming(r.project), formatTiming(r.octomap), formatTiming(r.octomap_update_node),
          formatRatio(r.octomapSpeedup()), r.octomap_update_node.measured() ? (r.octomap_equal ? "yes" : "NO") : "-",
          formatCount(double(r.octree_nodes)), formatTiming(r.msg_markers), formatCount(double(r.marker_cubes)),
          formatCount(double(r.marker_leaves)) + (r.marker_min_level ? " (merged)" : ""), formatMiB(message_bytes) });
  }
  stages.print(out,
               "Stages (medians; octomap = serializeOctomap, both payloads; octo speedup = updateNode-per-cell "
               "time / octomap time, octo equal = the payloads are byte for byte the updateNode tree's "
               "writeBinaryData / writeData and the node counts equal (up to " +
                   formatCount(double(UPDATE_NODE_MAX_CELLS)) +
                   " cells); markers = OccupiedCubes and the marker array from the binary payload; cubes of "
                   "the occupied leaves; msg = every message publish() sends)");

  Table path({ "case", "cells", "set_grid", "setgrid/vox", "octo/vox", "floor MiB", "floor", "floor GB/s",
               "setgrid/floor", "resident", "ns/cell", "voxelise", "2D", "octomap", "messages" });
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
               formatRatio(vox > 0.0 ? r.stage_octomap / vox : 0.0), formatMiB(r.floor.bytes()),
               formatSeconds(r.floor.seconds()), fixedText(r.floor.bandwidth() * 1e-9, 2),
               formatRatio(r.setgridOverFloor()), formatSeconds(r.floor.hotSeconds()),
               nanoseconds(r.setgrid.median(), r.cells), percent(r.stage_voxelize, total),
               percent(r.stage_project, total), percent(r.stage_octomap, total), percent(r.stage_messages, total) });
  }
  path.print(out,
             "set_grid path (the node's buildSetGridMessages() + the bytes publish() sends for every topic; "
             "setgrid/vox and octo/vox = set_grid and its OctoMap stage against the fast voxelisation (a "
             "large case: its own voxelise stage); floor = the bytes the path writes and publishes or keeps (the "
             "grid, the OctoMap payloads, the markers, the serialised messages, the 2D maps) and the time memcpy "
             "takes to write them into fresh pages, buffer by buffer, after each set_grid run; setgrid/floor = "
             "set_grid / floor; resident = the same copies into pages already written, for comparison; ns/cell = "
             "set_grid time per cell; stage shares of the "
             "stages' summed times (OctoMap, 2D and the messages run side by side))");

  const CaseResult* house = findSource(results, HOUSE_SOURCE, 0.05);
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
    cost.print(out,
               "Cost per cell, ns (median time / cells of each stage run on its own: the fast voxeliser, the "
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
    const auto verdict = [](const ChildPeak& p, bool ok)
    { return p.measured ? std::string(ok ? "ok" : "OVER") + (p.peak_reset ? "" : " (no reset)") : "error"; };
    memory.add({ r.c.id, m.node.measured ? formatMiB(m.node.deltaBytes()) : "-", formatMiB(m.message_bytes),
                 formatMiB(m.node_budget_bytes), verdict(m.node, m.nodeWithinBudget()),
                 m.cli.measured ? formatMiB(m.cli.deltaBytes()) : "-", formatMiB(m.largest_file_bytes),
                 formatMiB(m.cli_budget_bytes), verdict(m.cli, m.cliWithinBudget()),
                 m.node.measured ? formatMiB(m.node.peak_bytes) : "-",
                 m.cli.measured ? formatMiB(m.cli.peak_bytes) : "-" });
  }
  memory.print(out,
               "Peak memory, MiB, each path in a child process (peak = peak RSS above the loaded model; node = "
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
  stage_memory.print(out,
                     "Memory by stage, MiB (peak RSS above the loaded model after each of the node's stages, run "
                     "one by one with everything kept alive; the messages are written around the grid and the "
                     "payloads; then the sizes of the grid and the messages)");
}

void printWorldLoads(std::ostream& out, const std::vector<WorldLoad>& loads)
{
  if (loads.empty())
    return;
  Table table({ "world", "triangles", "warnings", "before (sdformat reads every include)", "first (no cache)",
                "before / first", "first into the cache", "cached", "first / cached", "files checked", "CLI end to end",
                "CLI end to end, cached" });
  for (const WorldLoad& load : loads)
  {
    if (!load.error.empty())
    {
      table.add({ load.world.file, "not measured: " + load.error });
      continue;
    }
    table.add({ load.world.file, formatCount(double(load.triangles)), std::to_string(load.warnings),
                formatTiming(load.before), formatTiming(load.first),
                formatRatio(load.before.median() / load.first.median()), formatTiming(load.stored),
                formatTiming(load.cached), formatRatio(load.first.median() / load.cached.median()),
                std::to_string(load.files),
                load.cli_error.empty() ? formatTiming(load.cli_first) : "not run: " + load.cli_error,
                load.cli_error.empty() ? formatTiming(load.cli_cached) : "" });
  }
  table.print(out, "Loading real worlds (loadModel() as the node loads them; cached: the load cache's hits, target " +
                       formatSeconds(CACHED_LOAD_TARGET_S) + "; CLI end to end: a map_builder_cli process from the " +
                       "world to every map file, --fit " + core::formatRoundTrip(CLI_GRID_SIZE_M) + " --z-range " +
                       core::formatRoundTrip(CLI_Z_MIN_M) + " " + core::formatRoundTrip(CLI_Z_MAX_M) +
                       ", without the load cache and through one it filled)");
  Table worker({ "world", "first, in this process", "first, in a worker", "worker / here", "cached, in this process",
                 "cached, in a worker", "worker / here", "worker's peak RSS, MiB", "the same model" });
  for (const WorldLoad& load : loads)
    if (load.error.empty())
      worker.add({ load.world.file, formatTiming(load.first), formatTiming(load.worker_first),
                   formatRatio(load.worker_first.median() / load.first.median()), formatTiming(load.cached),
                   formatTiming(load.worker_cached), formatRatio(load.worker_cached.median() / load.cached.median()),
                   core::formatFixed(load.worker_peak_mib, 0), load.worker_same_model ? "yes" : "NO" });
  worker.print(out,
               "Loads in the worker (loadSceneInWorker(), as the nodes and the CLI load: a process per load, "
               "the model handed back through a pipe)");
  for (const WorldLoad& load : loads)
  {
    if (!load.world.gazebo_model_path.empty())
      out << "  " << load.world.file << ": GAZEBO_MODEL_PATH=" << load.world.gazebo_model_path << "\n";
    if (!load.error.empty())
      continue;
    out << "    before: " << load.before_stages << "\n    first:  " << load.first_stages
        << "\n    cached: " << load.cached_stages << "\n";
  }
}

void printTargets(std::ostream& out, const std::vector<TargetLine>& targets)
{
  out << "\nTargets\n";
  for (const TargetLine& t : targets)
  {
    out << "  [" << std::setw(4) << t.status << "] " << t.name << (t.detail.empty() ? "" : ": ") << t.detail << "\n";
  }
}

}  // namespace map_builder::bench
