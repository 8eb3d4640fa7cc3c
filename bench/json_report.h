#pragma once
// map_builder_bench's JSON: every figure of a run (--json FILE), and the pieces the cases exported for
// scripts/bench_peers share with it (case_export.h).

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "map_builder/geometry/grid_spec.h"
#include "measurement.h"
#include "targets.h"

namespace map_builder::bench
{
/// Objects keep their keys in the order written, as a reader of the report expects them.
using Json = nlohmann::ordered_json;

/// `value` as the report has always written reals: a whole number (a byte count, a zero time) without a
/// fraction, so that readers telling integers from reals (Python's json) keep the types they read;
/// non-finite values as null.
Json jsonNumber(double value);

/// The grid's eight values, under GridSpec's field names.
Json specJson(const core::GridSpec& spec);

/// [x, y, z].
Json vectorJson(const Eigen::Vector3d& v);

/// `json` as text, two spaces a level, ending with a newline. Bytes that are not UTF-8 (a loader's
/// message quoting a file) become U+FFFD rather than an invalid document.
std::string jsonText(const Json& json);

/// Every figure of the run as one JSON document.
std::string jsonReport(const std::vector<CaseResult>& results, const std::vector<TargetLine>& targets, int threads,
                       int runs, bool fast_only);

}  // namespace map_builder::bench
