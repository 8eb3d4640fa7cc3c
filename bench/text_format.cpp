#include "text_format.h"

#include <cmath>
#include <iomanip>
#include <sstream>

namespace map_builder::bench
{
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
