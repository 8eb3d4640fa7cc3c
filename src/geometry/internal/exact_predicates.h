#pragma once

// Exact orientation predicates (private to the core). Every sign is decided exactly: a
// floating-point filter with a proven error bound answers most calls, the rest fall back to exact
// expansion arithmetic (two-sum / fma two-product), or to big integers for coordinates outside the
// range where expansions cannot underflow or overflow.

#include <cmath>

namespace map_builder::core
{
namespace exact
{
/// Unit roundoff of double (2^-53).
constexpr double EPSILON = 0x1p-53;

/**
 * Error factor of the orient2d filter. For D = fl(fl(fl(qu - pu) * fl(xw - pw)) + fl(-fl(qw - pw) *
 * fl(xu - pu))) with computed products P, Q: |D - exact| <= gamma_4 (|P| + |Q|)(1 + O(eps)) <= 6 eps (|P| + |Q|)
 * (four roundings on each path: difference, difference, product, sum; gamma_n = n eps / (1 - n eps)), so
 * |D| > ORIENT2D_BOUND * (|P| + |Q|) proves sign(D) is the exact sign.
 */
constexpr double ORIENT2D_BOUND = 6.0 * EPSILON;

/**
 * Error factor of the orient3d filter for D = sum_i fl(n_i * fl(x_i - a_i)) with n = fl(u x w), u = fl(b - a),
 * w = fl(c - a), and T_i = |fl(u_j w_k)| + |fl(u_k w_j)|: each term passes at most eight roundings, so
 * |D - exact| <= gamma_8 (1 + O(eps)) sum_i T_i |fl(x_i - a_i)| <= 10 eps sum_i T_i |fl(x_i - a_i)|.
 */
constexpr double ORIENT3D_BOUND = 10.0 * EPSILON;

/// Smallest and largest magnitude of a non-zero coordinate for which the filters and the expansion arithmetic are
/// valid: inside [2^-200, 2^200] every non-zero difference, product and triple product is a normal double.
constexpr double SAFE_MIN = 0x1p-200;
constexpr double SAFE_MAX = 0x1p+200;

/// True when `x` is 0 or SAFE_MIN <= |x| <= SAFE_MAX (false for NaN and infinities).
inline bool inSafeRange(double x)
{
  const double a = std::fabs(x);
  return a == 0.0 || (a >= SAFE_MIN && a <= SAFE_MAX);
}

/**
 * Exact sign of the 2D orientation of (p, q, x): sign of (qu - pu)(xw - pw) - (qw - pw)(xu - pu).
 * +1 when x lies left of the directed line p -> q (counter-clockwise), 0 when collinear. Inputs must be finite.
 */
int orient2d(double pu, double pw, double qu, double qw, double xu, double xw);

/// As orient2d() but without the floating-point filter (always the exact arithmetic; for tests).
int orient2dExact(double pu, double pw, double qu, double qw, double xu, double xw);

/**
 * Exact sign of ((b - a) x (c - a)) . (x - a): +1 when x lies on the side the normal of the counter-clockwise
 * triangle (a, b, c) points to, 0 when the four points are coplanar. Inputs are 3 doubles each, finite.
 */
int orient3d(const double* a, const double* b, const double* c, const double* x);

/// As orient3d() but without the floating-point filter (always the exact arithmetic; for tests).
int orient3dExact(const double* a, const double* b, const double* c, const double* x);

}  // namespace exact
}  // namespace map_builder::core