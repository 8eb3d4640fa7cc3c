// Exact orientation predicates. Every expected sign is derived by hand in the comment next to it, or computed
// with 128-bit integer arithmetic on inputs that are exact multiples of a power of two.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "geometry/internal/exact_predicates.h"

namespace map_builder::core
{
namespace
{
using exact::orient2d;
using exact::orient2dExact;
using exact::orient3d;
using exact::orient3dExact;

const double ULP_HALF = std::ldexp(1.0, -53);  // the spacing of doubles in [0.5, 1)

// Plain double evaluation, kept out of registers' extra precision and of fused multiply-adds.
double naiveOrient2d(double pu, double pw, double qu, double qw, double xu, double xw)
{
  volatile double left = (qu - pu) * (xw - pw);
  volatile double right = (qw - pw) * (xu - pu);
  return left - right;
}

double naiveOrient3d(const double* a, const double* b, const double* c, const double* d)
{
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double wx = c[0] - a[0], wy = c[1] - a[1], wz = c[2] - a[2];
  const double dx = d[0] - a[0], dy = d[1] - a[1], dz = d[2] - a[2];
  volatile double p1 = uy * wz, p2 = uz * wy, p3 = uz * wx, p4 = ux * wz, p5 = ux * wy, p6 = uy * wx;
  volatile double n1 = p1 - p2, n2 = p3 - p4, n3 = p5 - p6;
  volatile double t1 = n1 * dx, t2 = n2 * dy, t3 = n3 * dz;
  volatile double s = t1 + t2;
  return s + t3;
}

int signOf(double x)
{
  return (x > 0) - (x < 0);
}

// p = (0.5 + i u, 0.5 + j u) with u = 2^-53, q = (12, 12), r = (24, 24). q and r lie on y = x, so
// orient2d(p, q, r) = orient2d(q, r, p) = 12 (p_w - 12) - 12 (p_u - 12) = 12 (j - i) u: the sign of j - i.
TEST(ExactPredicates, Orient2dWhereNaiveDoubleGetsTheSignWrong)
{
  // i = 41, j = 48: exactly +1, but plain doubles give a negative value (Kettner et al.'s classroom example).
  const double pu = 0.5 + 41 * ULP_HALF, pw = 0.5 + 48 * ULP_HALF;
  ASSERT_LT(naiveOrient2d(pu, pw, 12, 12, 24, 24), 0.0) << "the input no longer fools double arithmetic";
  EXPECT_EQ(orient2d(pu, pw, 12, 12, 24, 24), 1);
  EXPECT_EQ(orient2dExact(pu, pw, 12, 12, 24, 24), 1);

  int naive_wrong = 0;
  for (int i = 0; i < 64; ++i)
  {
    for (int j = 0; j < 64; ++j)
    {
      const double u = 0.5 + i * ULP_HALF, w = 0.5 + j * ULP_HALF;
      const int expected = (j > i) - (j < i);
      ASSERT_EQ(orient2d(u, w, 12, 12, 24, 24), expected) << i << " " << j;
      ASSERT_EQ(orient2dExact(u, w, 12, 12, 24, 24), expected) << i << " " << j;
      // Cyclic and reversed orders: same and opposite signs.
      ASSERT_EQ(orient2d(12, 12, 24, 24, u, w), expected);
      ASSERT_EQ(orient2d(24, 24, 12, 12, u, w), -expected);
      naive_wrong += signOf(naiveOrient2d(u, w, 12, 12, 24, 24)) != expected;
    }
  }
  EXPECT_GT(naive_wrong, 100) << "the family should defeat naive evaluation often";
}

// The same points lifted: a = (p, 0), b = (12, 12, 0), c = (24, 24, 0), d = (0.3, 0.7, 1). b - a and c - a have
// zero z, so the normal is (0, 0, orient2d(p, q, r)) and orient3d = orient2d(p, q, r) * (d_z - a_z): sign(j - i).
TEST(ExactPredicates, Orient3dWhereNaiveDoubleGetsTheSignWrong)
{
  const double b[3] = { 12, 12, 0 }, c[3] = { 24, 24, 0 }, d[3] = { 0.3, 0.7, 1 };
  const double a_wrong[3] = { 0.5 + 41 * ULP_HALF, 0.5 + 48 * ULP_HALF, 0 };
  ASSERT_LT(naiveOrient3d(a_wrong, b, c, d), 0.0);
  EXPECT_EQ(orient3d(a_wrong, b, c, d), 1);
  for (int i = 0; i < 64; ++i)
  {
    for (int j = 0; j < 64; ++j)
    {
      const double a[3] = { 0.5 + i * ULP_HALF, 0.5 + j * ULP_HALF, 0 };
      const int expected = (j > i) - (j < i);
      ASSERT_EQ(orient3d(a, b, c, d), expected) << i << " " << j;
      ASSERT_EQ(orient3dExact(a, b, c, d), expected) << i << " " << j;
      ASSERT_EQ(orient3d(b, c, a, d), expected);   // cyclic
      ASSERT_EQ(orient3d(b, a, c, d), -expected);  // odd permutation
    }
  }
}

// The doubles nearest 0.1, 0.3, 0.7 doubled are exactly the doubles nearest 0.2, 0.6, 1.4 (doubling only shifts the
// exponent), so these three points lie exactly on y = 2x.
TEST(ExactPredicates, Orient2dExactZeroWithDecimalCoordinates)
{
  ASSERT_EQ(0.2, 2 * 0.1);
  ASSERT_EQ(0.6, 2 * 0.3);
  ASSERT_EQ(1.4, 2 * 0.7);
  EXPECT_EQ(orient2d(0.1, 0.2, 0.3, 0.6, 0.7, 1.4), 0);
  EXPECT_EQ(orient2dExact(0.1, 0.2, 0.3, 0.6, 0.7, 1.4), 0);
  // x moved up by one ulp: orient = (q_u - p_u) * delta > 0; down: < 0.
  EXPECT_EQ(orient2d(0.1, 0.2, 0.3, 0.6, 0.7, std::nextafter(1.4, 2.0)), 1);
  EXPECT_EQ(orient2d(0.1, 0.2, 0.3, 0.6, 0.7, std::nextafter(1.4, 0.0)), -1);
}

// a, b, c, d with d - a = (b - a) + (c - a) exactly (a parallelogram: coplanar), checked below in integers. Plain
// doubles give a non-zero value.
TEST(ExactPredicates, Orient3dExactZeroForCoplanarDecimalPoints)
{
  const double a[3] = { 3.0, 3.4, 1.9 }, b[3] = { 3.5, 2.2, 1.5 }, c[3] = { 0.5, 3.8, 1.9 }, d[3] = { 1.0, 2.6, 1.5 };
  for (int i = 0; i < 3; ++i)
  {
    // All values lie in [0.5, 4): multiples of 2^-53, so scaling by 2^53 gives exact integers.
    auto fixed = [](double x) { return std::int64_t(std::ldexp(x, 53)); };
    ASSERT_EQ(fixed(d[i]) - fixed(a[i]), (fixed(b[i]) - fixed(a[i])) + (fixed(c[i]) - fixed(a[i]))) << i;
  }
  ASSERT_NE(naiveOrient3d(a, b, c, d), 0.0) << "the input no longer fools double arithmetic";
  EXPECT_EQ(orient3d(a, b, c, d), 0);
  EXPECT_EQ(orient3dExact(a, b, c, d), 0);
  EXPECT_EQ(orient3d(d, a, b, c), 0);
  // d_z moved by delta: orient = n_z * delta with n_z = (b-a)_x (c-a)_y - (b-a)_y (c-a)_x = 0.5*0.4 - 1.2*2.5 < 0.
  const double d_up[3] = { 1.0, 2.6, std::nextafter(1.5, 2.0) }, d_down[3] = { 1.0, 2.6, std::nextafter(1.5, 1.0) };
  EXPECT_EQ(orient3d(a, b, c, d_up), -1);
  EXPECT_EQ(orient3d(a, b, c, d_down), 1);
}

// Outside [2^-200, 2^200] the big-integer fallback decides. Scaling every coordinate by a power of two is exact
// and multiplies the determinant by a positive factor, so the signs above carry over.
TEST(ExactPredicates, TinyHugeAndDenormalCoordinates)
{
  for (int e : { -1000, -700, 600, 900 })
  {
    const double s = std::ldexp(1.0, e);
    const double pu = (0.5 + 41 * ULP_HALF) * s, pw = (0.5 + 48 * ULP_HALF) * s;
    EXPECT_EQ(orient2d(pu, pw, 12 * s, 12 * s, 24 * s, 24 * s), 1) << e;
    EXPECT_EQ(orient2d(pw, pu, 12 * s, 12 * s, 24 * s, 24 * s), -1) << e;
    EXPECT_EQ(orient2d(0.1 * s, 0.2 * s, 0.3 * s, 0.6 * s, 0.7 * s, 1.4 * s), 0) << e;
    const double a[3] = { 3.0 * s, 3.4 * s, 1.9 * s }, b[3] = { 3.5 * s, 2.2 * s, 1.5 * s };
    const double c[3] = { 0.5 * s, 3.8 * s, 1.9 * s }, d[3] = { 1.0 * s, 2.6 * s, 1.5 * s };
    EXPECT_EQ(orient3d(a, b, c, d), 0) << e;
    const double d_up[3] = { 1.0 * s, 2.6 * s, std::nextafter(1.5 * s, 2.0 * s) };
    EXPECT_EQ(orient3d(a, b, c, d_up), -1) << e;
  }
  // Mixed magnitudes: p = 0, q = (1, m), x = (2, 2m) is collinear (x = 2q); x = (2, 3m) gives 1*3m - m*2 = m > 0.
  const double m = std::ldexp(1.0, -1074);  // the smallest denormal
  EXPECT_EQ(orient2d(0, 0, 1, m, 2, 2 * m), 0);
  EXPECT_EQ(orient2d(0, 0, 1, m, 2, 3 * m), 1);
  EXPECT_EQ(orient2d(0, 0, 1, m, 2, m), -1);
  EXPECT_EQ(orient2d(0, 0, 1e250, 1e-250, 2e250, 2e-250), 0);
  // Triangle in z = 0 with normal +z: a point m above it is positive, m below negative.
  const double o[3] = { 0, 0, 0 }, ex[3] = { 1, 0, 0 }, ey[3] = { 0, 1, 0 };
  const double above[3] = { 0.3, 0.2, m }, below[3] = { 0.3, 0.2, -m }, on[3] = { 1e300, -1e300, 0 };
  EXPECT_EQ(orient3d(o, ex, ey, above), 1);
  EXPECT_EQ(orient3d(o, ex, ey, below), -1);
  EXPECT_EQ(orient3d(o, ex, ey, on), 0);
}

__int128 det3(const std::int64_t* a, const std::int64_t* b, const std::int64_t* c, const std::int64_t* d)
{
  __int128 u[3], w[3], x[3];
  for (int i = 0; i < 3; ++i)
  {
    u[i] = b[i] - a[i];
    w[i] = c[i] - a[i];
    x[i] = d[i] - a[i];
  }
  return (u[1] * w[2] - u[2] * w[1]) * x[0] + (u[2] * w[0] - u[0] * w[2]) * x[1] + (u[0] * w[1] - u[1] * w[0]) * x[2];
}

// Coordinates m * 2^-20 with |m| < 2^28 are exact doubles, and the determinants of their integer numerators fit in
// 128 bits. Near-degenerate cases (d = b + c - a plus a unit step) make double products round, so both the filter
// and the exact fallback are exercised.
TEST(ExactPredicates, AgreeWithIntegerArithmetic)
{
  std::mt19937_64 random(12345);
  std::uniform_int_distribution<std::int64_t> coordinate(-(std::int64_t(1) << 26), std::int64_t(1) << 26);
  std::uniform_int_distribution<std::int64_t> step(-1, 1);
  const double scale = std::ldexp(1.0, -20);
  int zeros = 0, exact_calls = 0;
  for (int trial = 0; trial < 20000; ++trial)
  {
    std::int64_t a[3], b[3], c[3], d[3], e[2];
    for (int i = 0; i < 3; ++i)
    {
      a[i] = coordinate(random);
      b[i] = coordinate(random);
      c[i] = coordinate(random);
      d[i] = trial % 2 == 0 ? coordinate(random) : b[i] + c[i] - a[i] + step(random);
    }
    for (int i = 0; i < 2; ++i)
      e[i] = trial % 2 == 0 ? coordinate(random) : 2 * b[i] - a[i] + step(random);  // near the line a b
    double fa[3], fb[3], fc[3], fd[3];
    for (int i = 0; i < 3; ++i)
    {
      fa[i] = double(a[i]) * scale;
      fb[i] = double(b[i]) * scale;
      fc[i] = double(c[i]) * scale;
      fd[i] = double(d[i]) * scale;
    }
    const __int128 v3 = det3(a, b, c, d);
    const int expected3 = (v3 > 0) - (v3 < 0);
    ASSERT_EQ(orient3d(fa, fb, fc, fd), expected3) << trial;
    ASSERT_EQ(orient3dExact(fa, fb, fc, fd), expected3) << trial;
    const __int128 v2 = __int128(b[0] - a[0]) * (e[1] - a[1]) - __int128(b[1] - a[1]) * (e[0] - a[0]);
    const int expected2 = (v2 > 0) - (v2 < 0);
    const double fe0 = double(e[0]) * scale, fe1 = double(e[1]) * scale;
    ASSERT_EQ(orient2d(fa[0], fa[1], fb[0], fb[1], fe0, fe1), expected2) << trial;
    ASSERT_EQ(orient2dExact(fa[0], fa[1], fb[0], fb[1], fe0, fe1), expected2) << trial;
    zeros += (expected3 == 0) + (expected2 == 0);
    exact_calls += signOf(naiveOrient3d(fa, fb, fc, fd)) != expected3;
  }
  EXPECT_GT(zeros, 100);
  EXPECT_GT(exact_calls, 100) << "naive evaluation should fail on many near-degenerate cases";
}

}  // namespace
}  // namespace map_builder::core