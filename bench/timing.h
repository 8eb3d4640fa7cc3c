#pragma once
// map_builder_bench's timed runs: a stage run several times from a trimmed heap, and its median.

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <vector>

#include "map_builder/build/map_building.h"
#include "map_builder/util/timing.h"

namespace map_builder::bench
{
using Clock = std::chrono::steady_clock;

/// A stage whose first run takes longer than this is run once (the median of one run).
constexpr double LONG_RUN_S = 10.0;
/// Stages faster than this in all their runs get more runs (bench_peers times Open3D the same way).
constexpr double SHORT_STAGE_S = 0.02;
constexpr int MAX_SHORT_RUNS = 200;

/// The bench's only reading of the clock (every timed figure goes through it): the core's.
using core::secondsSince;

struct Timing
{
  std::vector<double> seconds;
  bool single_long_run = false;  // stopped after one run longer than LONG_RUN_S

  bool measured() const { return !seconds.empty(); }
  double median() const
  {
    if (seconds.empty())
    {
      return 0.0;
    }
    std::vector<double> sorted = seconds;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t n = sorted.size();
    return n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  }
};

/**
 * Runs `body` up to `runs` times; a first run longer than LONG_RUN_S is enough on its own. Before
 * each run, untimed, `release` frees what the last run made (so the run does not time its
 * predecessor's munmap, nor reuse its pages), then the heap is trimmed.
 */
template <typename Body, typename Release>
Timing timeRuns(int runs, Body body, Release release)
{
  Timing timing;
  double total = 0.0;
  // A stage of microseconds is repeated until SHORT_STAGE_S have passed (up to MAX_SHORT_RUNS runs),
  // so that one scheduler hiccup on these VMs is not its median.
  for (int r = 0; r < runs || (runs > 1 && total < SHORT_STAGE_S && r < MAX_SHORT_RUNS); ++r)
  {
    // Every run starts from a trimmed heap, as a build in the node (which trims after loading, and
    // whose large buffers are fresh mappings) and in the CLI does: memory an earlier stage freed would
    // otherwise spare some runs their page faults and not others, and ratios of stages would compare
    // a grid written into resident pages with one written into fresh ones.
    release();
    core::releaseFreedMemory();
    const Clock::time_point start = Clock::now();
    body();
    timing.seconds.push_back(secondsSince(start));
    total += timing.seconds.back();
    if (r == 0 && runs > 1 && timing.seconds[0] > LONG_RUN_S)
    {
      timing.single_long_run = true;
      break;
    }
  }
  return timing;
}

/// timeRuns() of a body that frees nothing of its own.
template <typename Body>
Timing timeRuns(int runs, Body body)
{
  return timeRuns(runs, body, []() {});
}

/// The median of `values`, as Timing::median() takes it.
inline double median(const std::vector<double>& values)
{
  Timing t;
  t.seconds = values;
  return t.median();
}

}  // namespace map_builder::bench
