#pragma once
// map_builder_bench's reading of this process's memory from /proc (Linux).

namespace map_builder::bench
{
/// A "VmXXX:" field of /proc/self/status ("VmRSS", "VmHWM") in bytes, or -1.
double procStatusBytes(const char* field);

/// Resets VmHWM to the current RSS (Linux >= 4.0), so the peak seen afterwards is this stage's.
/// @returns false when the kernel refused (the peak may then include what came before).
bool resetPeakRss();

}  // namespace map_builder::bench
