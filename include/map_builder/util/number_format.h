#pragma once

// Numbers as text, written once for every message and file of the core. Each function gives exactly
// what printf gives in the "C" locale, whatever the process locale is (std::to_chars, no stream).

#include <string>

namespace map_builder::core
{
/**
 * printf("%.*g", digits, value): `digits` significant digits, trailing zeros dropped, scientific
 * notation when the decimal exponent is below -4 or not below `digits` (formatSignificant(1e-5, 9) is
 * "1e-05", formatSignificant(123456789.123, 9) is "123456789"). `digits` below 1 counts as 1.
 * Infinities print as "inf" and "-inf", NaNs as "nan" or "-nan".
 */
std::string formatSignificant(double value, int digits);

/**
 * printf("%.17g", value): enough digits that distinct doubles never print alike, so a message
 * shows the exact value at fault (0.1 prints as "0.10000000000000001").
 */
std::string formatFullPrecision(double value);

/**
 * The text a file stores so that reading it gives back exactly `value`: formatSignificant() with
 * the fewest of 15, 16 or 17 digits that reads back as `value` ("0.05" rather than
 * "0.050000000000000003", "-10", "1e-05", "0.3333333333333333"). Starting at 15 digits keeps
 * numbers below 1e15 in fixed notation ("1000000", not "1e+06"). Infinities and NaNs print as
 * formatSignificant() prints them.
 */
std::string formatRoundTrip(double value);

/// printf("%.*f", decimals, value): `decimals` digits after the point (none when below 1), e.g. for seconds.
std::string formatFixed(double value, int decimals);

}  // namespace map_builder::core
