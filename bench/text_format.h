#pragma once
// map_builder_bench's numbers as its text report writes them, in the tables and the target lines.

#include <cstdint>
#include <string>

#include "timing.h"

namespace map_builder::bench
{
constexpr double MIB = 1024.0 * 1024.0;

/// "12.3 us", "1.28 ms", "118.0 ms", "2.69 s", "557 s"; "-" when not positive.
std::string formatSeconds(double s);

/// The median by formatSeconds(), "(1 run)" after a single long run; "-" when not measured.
std::string formatTiming(const Timing& timing);

/// "9500", "601k", "8.4M", "154M", "2.71G".
std::string formatCount(double n);

/// "1.90x", "22.9x", "1570x"; "-" when not positive or not finite.
std::string formatRatio(double ratio);

/// Bytes in MiB, 2 decimals under 10 MiB, else 1 (no unit).
std::string formatMiB(double bytes);

/// `part` of `whole` in whole percents, "-" when `whole` is not positive.
std::string percent(double part, double whole);

/// `value` with `digits` decimals.
std::string fixedText(double value, int digits);

/// `seconds` per cell in nanoseconds.
std::string nanoseconds(double seconds, std::uint64_t cells);

/// Cells per second at the timing's median by formatCount(), "-" when not measured.
std::string cellsPerSecond(std::uint64_t cells, const Timing& timing);

}  // namespace map_builder::bench
