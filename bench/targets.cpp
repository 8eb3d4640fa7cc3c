#include "targets.h"

#include <cmath>

#include "map_builder/map_builder_config.h"
#include "text_format.h"

namespace map_builder::bench
{
namespace mb = map_builder::core;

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

std::vector<TargetLine> evaluateTargets(const std::vector<CaseResult>& results)
{
  std::vector<TargetLine> lines;
  {
    TargetLine speed{ "fast >= 1000x the FCL reference on every case with >= 1M cells", "n/a",
                      "no case with >= 1M cells" };
    TargetLine agree{ "fast == reference on every cell compared (doc/contract.md section 2, generic grids)", "n/a",
                      "no cell compared" };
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
        octomap_offenders +=
            (octomap_offenders.empty() ? "" : ", ") + r.c.id + " " + std::to_string(r.octomap_mismatches);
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
  lines.push_back(
      { "fast >= 3x Open3D VoxelGrid.create_from_triangle_mesh_within_bounds", "n/a", "run scripts/bench_peers" });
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
    TargetLine line{ "house at 0.02 m: OctoMap stage <= 2x fast voxelisation, set_grid <= 4x", "n/a", "needs --house" };
    if (const CaseResult* fine = findSource(results, HOUSE_SOURCE, LINEARITY_FINE_M))
    {
      const double vox = fine->voxelizeSeconds();
      const double octo = fine->stage_octomap / vox, total = fine->setgrid.median() / vox;
      line.status =
          octo <= TARGET_FINE_OCTOMAP_OVER_VOXELIZE && total <= TARGET_FINE_SETGRID_OVER_VOXELIZE ? "PASS" : "FAIL";
      line.detail = "OctoMap " + formatRatio(octo) + ", set_grid " + formatRatio(total) + " (voxelise " +
                    formatSeconds(vox) + ")";
    }
    lines.push_back(line);
  }
  {
    TargetLine line{ "house at 0.05 m: set_grid <= 3x its memory floor", "n/a", "needs --house" };
    if (const CaseResult* house = findSource(results, HOUSE_SOURCE, LINEARITY_COARSE_M))
    {
      if (house->floor.measured())
      {
        const double ratio = house->setgridOverFloor();
        line.status = ratio <= TARGET_SETGRID_OVER_FLOOR ? "PASS" : "FAIL";
        line.detail = formatRatio(ratio) + " (set_grid " + formatSeconds(house->setgrid.median()) + ", floor " +
                      formatSeconds(house->floor.seconds()) + ": " + formatMiB(house->floor.bytes()) + " MiB at " +
                      fixedText(house->floor.bandwidth() * 1e-9, 2) + " GB/s)";
      }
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
  const auto budgetLine = [&](const char* name, bool node)
  {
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
    TargetLine line{
      "cost per cell at 0.02 m <= at 0.05 m (sample world: fast, set_grid; house: every stage on its "
      "own and set_grid)",
      "n/a", "needs the sample world or the house at 0.05 and 0.02 m"
    };
    std::string detail;
    bool ok = true, any = false;
    const CaseResult* coarse = findCase(results, true, LINEARITY_COARSE_M);
    const CaseResult* fine = findCase(results, true, LINEARITY_FINE_M);
    auto growth = [](const CaseResult& fine_case, double fine_s, const CaseResult& coarse_case, double coarse_s)
    { return (fine_s / double(fine_case.cells)) / (coarse_s / double(coarse_case.cells)); };
    if (coarse && fine)
    {
      const double fast_growth = growth(*fine, fine->fast.median(), *coarse, coarse->fast.median());
      const double setgrid_growth = growth(*fine, fine->setgrid.median(), *coarse, coarse->setgrid.median());
      any = true;
      ok = fast_growth <= TARGET_PER_CELL_GROWTH && setgrid_growth <= TARGET_PER_CELL_GROWTH;
      detail =
          "sample world 0.02/0.05: fast " + fixedText(fast_growth, 2) + ", set_grid " + fixedText(setgrid_growth, 2);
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

std::vector<TargetLine> worldLoadTargets(const std::vector<WorldLoad>& loads)
{
  std::vector<TargetLine> lines;
  for (const WorldLoad& load : loads)
  {
    TargetLine line;
    line.name = "cached load of " + load.world.file + " within " + formatSeconds(CACHED_LOAD_TARGET_S);
    line.status = load.passes() ? "PASS" : "FAIL";
    line.detail = !load.error.empty()
                      ? load.error
                      : "cached " + formatTiming(load.cached) + " (" + load.cached_outcome + "), in a worker " +
                            formatTiming(load.worker_cached) + ", first " + formatTiming(load.first) +
                            (load.same_model ? ", the same model" : ", ANOTHER MODEL than uncached") +
                            (load.worker_same_model ? "" : ", ANOTHER MODEL from the worker");
    lines.push_back(line);
  }
  return lines;
}

}  // namespace map_builder::bench
