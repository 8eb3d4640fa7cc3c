#include "text_format.h"

#include <cmath>

#include "map_builder/util/number_format.h"

namespace map_builder::bench
{
std::string formatSeconds(double s)
{
  if (s <= 0.0)
    return "-";
  if (s < 1e-3)
    return core::formatFixed(s * 1e6, 1) + " us";
  if (s < 1.0)
    return core::formatFixed(s * 1e3, s < 0.1 ? 2 : 1) + " ms";
  return core::formatFixed(s, s < 100.0 ? 2 : 0) + " s";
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
  if (n >= 1e9)
    return core::formatFixed(n / 1e9, 2) + "G";
  if (n >= 1e6)
    return core::formatFixed(n / 1e6, n >= 1e8 ? 0 : 1) + "M";
  if (n >= 1e4)
    return core::formatFixed(n / 1e3, 0) + "k";
  return core::formatFixed(n, 0);
}

std::string formatRatio(double ratio)
{
  if (!(ratio > 0.0) || !std::isfinite(ratio))
  {
    return "-";
  }
  return core::formatFixed(ratio, ratio >= 100.0 ? 0 : ratio >= 10.0 ? 1 : 2) + "x";
}

std::string formatMiB(double bytes)
{
  return core::formatFixed(bytes / MIB, bytes < 10.0 * MIB ? 2 : 1);
}

std::string percent(double part, double whole)
{
  if (!(whole > 0.0))
  {
    return "-";
  }
  return core::formatFixed(100.0 * part / whole, 0) + "%";
}

std::string cellsPerSecond(std::uint64_t cells, const Timing& timing)
{
  return timing.measured() && timing.median() > 0.0 ? formatCount(double(cells) / timing.median()) : "-";
}

std::string fixedText(double value, int digits)
{
  return core::formatFixed(value, digits);
}

std::string nanoseconds(double seconds, std::uint64_t cells)
{
  if (!(seconds > 0.0) || cells == 0)
  {
    return "-";
  }
  const double ns = seconds / double(cells) * 1e9;
  return fixedText(ns, ns < 10.0 ? 2 : 1);
}

}  // namespace map_builder::bench
