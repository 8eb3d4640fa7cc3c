// util/number_format.h: each function against printf's text in the "C" locale, worked out with an
// independent printf (Python's %-formatting, David Gay's dtoa), borders included: zeros of both signs,
// the switch to scientific notation, the 15/16/17-digit round trip, denormals, infinities and NaN.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <locale>
#include <string>

#include "map_builder/util/number_format.h"

namespace map_builder::core
{
namespace
{
const double INF = std::numeric_limits<double>::infinity();
const double NOT_A_NUMBER = std::numeric_limits<double>::quiet_NaN();

TEST(NumberFormat, RoundTripTakesTheFewestOf15To17Digits)
{
  EXPECT_EQ(formatRoundTrip(0.0), "0");
  EXPECT_EQ(formatRoundTrip(-0.0), "-0");
  EXPECT_EQ(formatRoundTrip(0.1), "0.1");
  EXPECT_EQ(formatRoundTrip(0.05), "0.05");  // not 0.050000000000000003
  EXPECT_EQ(formatRoundTrip(1638.4000000000001), "1638.4");
  EXPECT_EQ(formatRoundTrip(-10.025), "-10.025");
  EXPECT_EQ(formatRoundTrip(1.0 / 3.0), "0.3333333333333333");   // 16 digits
  EXPECT_EQ(formatRoundTrip(0.1 + 0.2), "0.30000000000000004");  // 17 digits
  EXPECT_EQ(formatRoundTrip(123456789.123), "123456789.123");
  EXPECT_EQ(formatRoundTrip(-2.5e-7), "-2.5e-07");
  EXPECT_EQ(formatRoundTrip(std::numeric_limits<double>::max()), "1.7976931348623157e+308");
  EXPECT_EQ(formatRoundTrip(std::numeric_limits<double>::min()), "2.2250738585072014e-308");
}

TEST(NumberFormat, RoundTripSwitchesToScientificAsPrintfAt15Digits)
{
  // %.15g: fixed while the decimal exponent is in [-4, 15).
  EXPECT_EQ(formatRoundTrip(1e-4), "0.0001");
  EXPECT_EQ(formatRoundTrip(1e-5), "1e-05");
  EXPECT_EQ(formatRoundTrip(-10.0), "-10");  // not -1e+01
  EXPECT_EQ(formatRoundTrip(1e6), "1000000");
  EXPECT_EQ(formatRoundTrip(1e14), "100000000000000");
  EXPECT_EQ(formatRoundTrip(1e15), "1e+15");
  EXPECT_EQ(formatRoundTrip(1e16), "1e+16");
}

TEST(NumberFormat, RoundTripOfDenormalsKeeps15Digits)
{
  // 15 digits already read back in the denormal range, so the text is not the shortest one.
  EXPECT_EQ(formatRoundTrip(4e-320), "3.99995546873073e-320");
  EXPECT_EQ(formatRoundTrip(std::numeric_limits<double>::denorm_min()), "4.94065645841247e-324");
}

TEST(NumberFormat, RoundTripReadsBackExactly)
{
  for (double value : { 0.05, 0.1 + 0.2, 1.0 / 3.0, 4e-320, 123456789.123, -1e300, 6.02214076e23 })
    EXPECT_EQ(std::strtod(formatRoundTrip(value).c_str(), nullptr), value) << formatRoundTrip(value);
}

TEST(NumberFormat, NonFiniteValuesPrintAsPrintfPrintsThem)
{
  for (const std::string& text :
       { formatRoundTrip(INF), formatSignificant(INF, 9), formatFullPrecision(INF), formatFixed(INF, 3) })
    EXPECT_EQ(text, "inf");
  EXPECT_EQ(formatRoundTrip(-INF), "-inf");
  EXPECT_EQ(formatFixed(-INF, 0), "-inf");
  EXPECT_EQ(formatRoundTrip(NOT_A_NUMBER), "nan");
  EXPECT_EQ(formatSignificant(NOT_A_NUMBER, 9), "nan");
  EXPECT_EQ(formatFullPrecision(-NOT_A_NUMBER), "-nan");
}

TEST(NumberFormat, SignificantIsPercentG)
{
  EXPECT_EQ(formatSignificant(1e-5, 9), "1e-05");
  EXPECT_EQ(formatSignificant(123456789.123, 9), "123456789");
  EXPECT_EQ(formatSignificant(1234567.0, 6), "1.23457e+06");
  EXPECT_EQ(formatSignificant(0.00001234, 3), "1.23e-05");
  EXPECT_EQ(formatSignificant(0.0001, 3), "0.0001");
  EXPECT_EQ(formatSignificant(100.0, 1), "1e+02");
  EXPECT_EQ(formatSignificant(-0.0, 9), "-0");
  EXPECT_EQ(formatSignificant(0.1, 9), "0.1");
  EXPECT_EQ(formatSignificant(1.0 / 3.0, 9), "0.333333333");
  // 2.5 is exactly halfway: printf rounds it to even. Precision 0 counts as 1, as in printf.
  EXPECT_EQ(formatSignificant(2.5, 0), "2");
  EXPECT_EQ(formatSignificant(3.5, 1), "4");
}

TEST(NumberFormat, FullPrecisionIsPercent17G)
{
  EXPECT_EQ(formatFullPrecision(0.1), "0.10000000000000001");
  EXPECT_EQ(formatFullPrecision(0.05), "0.050000000000000003");
  EXPECT_EQ(formatFullPrecision(1e16), "10000000000000000");
  EXPECT_EQ(formatFullPrecision(1e17), "1e+17");
  EXPECT_EQ(formatFullPrecision(-0.0), "-0");
  EXPECT_EQ(formatFullPrecision(4e-320), "3.999955468730732e-320");
}

TEST(NumberFormat, FixedIsPercentF)
{
  EXPECT_EQ(formatFixed(1.23456, 3), "1.235");
  EXPECT_EQ(formatFixed(0.0005, 3), "0.001");  // the double is a little above 0.0005
  EXPECT_EQ(formatFixed(123.456, 2), "123.46");
  EXPECT_EQ(formatFixed(-0.0004, 3), "-0.000");
  EXPECT_EQ(formatFixed(0.5, 0), "0");  // halfway: to even
  EXPECT_EQ(formatFixed(1.5, 0), "2");
  EXPECT_EQ(formatFixed(2.5, 0), "2");
  EXPECT_EQ(formatFixed(1e16, 0), "10000000000000000");
  // Longer than any fixed buffer: 1e300 has 301 digits before the point.
  EXPECT_EQ(formatFixed(1e300, 0).size(), 301u);
  EXPECT_EQ(formatFixed(-std::numeric_limits<double>::max(), 1).size(), 1u + 309u + 2u);
}

/// A locale that writes numbers as 1.234.567,5.
struct CommaDecimals : std::numpunct<char>
{
  char do_decimal_point() const override { return ','; }
  char do_thousands_sep() const override { return '.'; }
  std::string do_grouping() const override { return "\3"; }
};

TEST(NumberFormat, TextDoesNotDependOnTheGlobalLocale)
{
  const std::locale previous = std::locale::global(std::locale(std::locale::classic(), new CommaDecimals));
  const std::string round_trip = formatRoundTrip(1234567.5);
  const std::string significant = formatSignificant(0.05, 9);
  const std::string fixed = formatFixed(1234.5, 1);
  std::locale::global(previous);
  EXPECT_EQ(round_trip, "1234567.5");
  EXPECT_EQ(significant, "0.05");
  EXPECT_EQ(fixed, "1234.5");
}

}  // namespace
}  // namespace map_builder::core
