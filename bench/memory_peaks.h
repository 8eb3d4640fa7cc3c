#pragma once
// map_builder_bench's memory measurement: the node's and the command-line tool's paths each run in a
// child process (this executable with --memory-child), which reports its peak RSS above the loaded
// model; their budgets (doc/costs.md).

#include <cstdint>
#include <string>
#include <vector>

#include "cases.h"

namespace map_builder::bench
{
/// The slack of both memory budgets (doc/costs.md).
constexpr double MEMORY_SLACK_BYTES = 64.0 * 1024.0 * 1024.0;

/// Peak and live RSS above the baseline after one stage of the set_grid path.
struct StagePeak
{
  std::string name;
  double peak_bytes = 0.0;
  double live_bytes = 0.0;
};

/// One run of the node's or the command-line tool's path in a child process, from its loaded model.
struct ChildPeak
{
  bool measured = false;
  std::string error;
  bool peak_reset = false;      // false: the peak may include the model loader's own peak
  double baseline_bytes = 0.0;  // RSS with the model loaded, before the build
  double peak_bytes = 0.0;      // peak RSS (VmHWM) during the build

  double deltaBytes() const { return peak_bytes - baseline_bytes; }
};

struct MemoryResult
{
  double model_bytes = 0.0;
  /// The node: buildSetGridMessages() and every message publish() sends, all alive at the end as the
  /// latched topics keep them. Budget: those messages' bytes + 1 B/cell + 64 MiB.
  ChildPeak node;
  double message_bytes = 0.0;
  double node_budget_bytes = 0.0;
  /// map_builder_cli: buildMaps() without the full payload, then writeAllMapFiles() freeing each map.
  /// Budget: 1 B/cell + its largest file + 64 MiB.
  ChildPeak cli;
  double largest_file_bytes = 0.0;
  double files_bytes = 0.0;
  double cli_budget_bytes = 0.0;
  /// The node's stages one call at a time, everything kept alive, and the sizes of the large maps.
  std::vector<StagePeak> stages;
  double grid_bytes = 0.0, octomap_binary_bytes = 0.0, octomap_full_bytes = 0.0, marker_bytes = 0.0;

  bool nodeWithinBudget() const { return node.measured && node.deltaBytes() <= node_budget_bytes; }
  bool cliWithinBudget() const { return cli.measured && cli.deltaBytes() <= cli_budget_bytes; }
};

/// The node's budget above its loaded model: its latched messages + 1 B/cell + MEMORY_SLACK_BYTES.
double nodeBudgetBytes(double message_bytes, std::uint64_t cells);
/// The command-line tool's budget above its loaded model: 1 B/cell + its largest file + MEMORY_SLACK_BYTES.
double cliBudgetBytes(double largest_file_bytes, std::uint64_t cells);

/**
 * The node's path and the command-line tool's, each in a child process, from the loaded model of
 * case `c`; with `stages`, also the node's stages one call at a time. A child that fails leaves its
 * error in the result (ChildPeak::error) instead of throwing.
 */
MemoryResult measureMemoryInChild(const Case& c, int threads, bool stages);

/// The memory child's main(): `--memory-child SOURCE SPEC THREADS MODE` (see measureMemoryInChild()).
int memoryChild(const std::string& source, const std::string& spec_text, int threads, const std::string& mode);

}  // namespace map_builder::bench
