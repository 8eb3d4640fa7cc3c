#include "map_builder/util/number_format.h"

#include <charconv>
#include <cmath>
#include <system_error>
#include <vector>

namespace map_builder::core
{
namespace
{
/// std::to_chars with a precision, into a buffer that grows until the text fits (a fixed %f of
/// 1e308 has 309 digits before the point).
std::string toChars(double value, std::chars_format format, int precision)
{
  std::vector<char> buffer(64);
  for (;;)
  {
    const std::to_chars_result result =
        std::to_chars(buffer.data(), buffer.data() + buffer.size(), value, format, precision);
    if (result.ec == std::errc())
      return std::string(buffer.data(), result.ptr);
    buffer.resize(buffer.size() * 2);
  }
}
}  // namespace

std::string formatSignificant(double value, int digits)
{
  return toChars(value, std::chars_format::general, digits < 1 ? 1 : digits);
}

std::string formatFullPrecision(double value)
{
  return formatSignificant(value, 17);
}

std::string formatRoundTrip(double value)
{
  if (!std::isfinite(value))
    return formatSignificant(value, 17);
  for (int digits = 15; digits < 17; ++digits)
  {
    const std::string text = formatSignificant(value, digits);
    double back = 0.0;
    const std::from_chars_result parsed = std::from_chars(text.data(), text.data() + text.size(), back);
    if (parsed.ec == std::errc() && parsed.ptr == text.data() + text.size() && back == value)
      return text;
  }
  return formatSignificant(value, 17);
}

std::string formatFixed(double value, int decimals)
{
  return toChars(value, std::chars_format::fixed, decimals < 0 ? 0 : decimals);
}

}  // namespace map_builder::core
