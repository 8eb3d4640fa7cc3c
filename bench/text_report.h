#pragma once
// map_builder_bench's text report on stdout: the run's settings, the cases' notes, the tables and the
// target lines. A user compares runs by this text: its layout is kept from run to run.

#include <ostream>
#include <vector>

#include "load_timing.h"
#include "measurement.h"
#include "targets.h"

namespace map_builder::bench
{
/// How the run measured (threads, runs, the allocator), then every skipped case and every note.
void printPreamble(std::ostream& out, const std::vector<CaseResult>& results, int threads, int runs);

/// The voxelisation, stage, set_grid path and memory tables of the measured cases.
void printTables(std::ostream& out, const std::vector<CaseResult>& results, int threads, bool fast_only);

/// The loads of the --load-world worlds: without the load cache, into an empty one, and from it.
void printWorldLoads(std::ostream& out, const std::vector<WorldLoad>& loads);

/// Every target with its status and the figures that decide it.
void printTargets(std::ostream& out, const std::vector<TargetLine>& targets);

}  // namespace map_builder::bench
