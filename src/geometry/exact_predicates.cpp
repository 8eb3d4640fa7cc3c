#include "geometry/internal/exact_predicates.h"

#include <cfloat>
#include <cstdint>
#include <cstdlib>
#include <vector>

// Two-sum and the filters' error bounds assume every operation rounds once to double.
#if defined(__FAST_MATH__)
#error "exact_predicates.cpp must not be compiled with -ffast-math"
#endif
#if FLT_EVAL_METHOD != 0
#error "exact_predicates.cpp needs double arithmetic without extended precision (FLT_EVAL_METHOD == 0)"
#endif

namespace map_builder::core
{
namespace exact
{
namespace
{
// ---------------------------------------------------------------- expansion arithmetic
// An expansion is a sum of doubles that do not overlap bitwise, stored in increasing magnitude with zeros dropped
// (length 0 is the value 0). The largest component carries the sign. Exact while no product underflows or
// overflows, which inSafeRange() inputs guarantee (see SAFE_MIN).

// s + e == a + b exactly, s = fl(a + b) (Knuth: no ordering precondition).
inline void twoSum(double a, double b, double& s, double& e)
{
  s = a + b;
  const double b_virtual = s - a;
  e = (a - (s - b_virtual)) + (b - b_virtual);
}

// p + e == a * b exactly, p = fl(a * b): the fma computes the rounding error of the product exactly.
inline void twoProduct(double a, double b, double& p, double& e)
{
  p = a * b;
  e = std::fma(a, b, -p);
}

// h = e + b. h may be e (component i is read before position <= i is written).
int grow(const double* e, int n, double b, double* h)
{
  double q = b;
  int m = 0;
  for (int i = 0; i < n; ++i)
  {
    double s, err;
    twoSum(q, e[i], s, err);
    if (err != 0.0)
      h[m++] = err;
    q = s;
  }
  if (q != 0.0)
    h[m++] = q;
  return m;
}

// h += f, in place; returns the new length of h.
int addInto(double* h, int n, const double* f, int m)
{
  for (int j = 0; j < m; ++j)
    n = grow(h, n, f[j], h);
  return n;
}

// h = e * b (h must not be e); at most 2n components.
int scale(const double* e, int n, double b, double* h)
{
  int m = 0;
  for (int i = 0; i < n; ++i)
  {
    double p, err;
    twoProduct(e[i], b, p, err);
    m = grow(h, m, err, h);
    m = grow(h, m, p, h);
  }
  return m;
}

constexpr int MAX_FACTOR = 16;

// h = e * f (h must not be e or f); at most 2nm components, n <= MAX_FACTOR.
int multiply(const double* e, int n, const double* f, int m, double* h)
{
  double partial[2 * MAX_FACTOR];
  int size = 0;
  for (int j = 0; j < m; ++j)
    size = addInto(h, size, partial, scale(e, n, f[j], partial));
  return size;
}

// h = a - b exactly, at most 2 components.
int difference(double a, double b, double* h)
{
  double s, e;
  twoSum(a, -b, s, e);
  int m = 0;
  if (e != 0.0)
    h[m++] = e;
  if (s != 0.0)
    h[m++] = s;
  return m;
}

void negate(double* h, int n)
{
  for (int i = 0; i < n; ++i)
    h[i] = -h[i];
}

int sign(const double* h, int n)
{
  return n == 0 ? 0 : (h[n - 1] > 0.0 ? 1 : -1);
}

// ---------------------------------------------------------------- big integers
// The fallback for coordinates outside the safe range: every double is an integer multiple of 2^-1074, so the
// predicates are evaluated exactly on the integers x * 2^1074 (about 2100 bits each). Slow, and only reached for
// coordinates no real model has (below 1e-60 or above 1e60 in magnitude).
class BigInt
{
public:
  explicit BigInt(double x)
  {
    if (x == 0.0)
      return;
    negative_ = x < 0.0;
    int exponent = 0;
    const double fraction = std::frexp(std::fabs(x), &exponent);  // |x| = fraction * 2^exponent
    std::uint64_t mantissa = std::uint64_t(std::ldexp(fraction, 53));
    int shift = exponent - 53 + 1074;
    for (; shift < 0; ++shift)
      mantissa >>= 1;  // exact: |x| is a multiple of 2^-1074
    limbs_.assign(std::size_t(shift / 32) + 3, 0);
    const int bit = shift % 32;
    const std::size_t limb = std::size_t(shift / 32);
    limbs_[limb] = std::uint32_t(mantissa << bit);
    limbs_[limb + 1] = std::uint32_t((mantissa << bit) >> 32);
    limbs_[limb + 2] = bit == 0 ? 0 : std::uint32_t(mantissa >> (64 - bit));
    trim();
  }

  int sign() const { return limbs_.empty() ? 0 : (negative_ ? -1 : 1); }

  friend BigInt operator+(const BigInt& a, const BigInt& b) { return add(a, b, false); }
  friend BigInt operator-(const BigInt& a, const BigInt& b) { return add(a, b, true); }
  friend BigInt operator*(const BigInt& a, const BigInt& b)
  {
    BigInt r;
    if (a.limbs_.empty() || b.limbs_.empty())
      return r;
    r.negative_ = a.negative_ != b.negative_;
    r.limbs_.assign(a.limbs_.size() + b.limbs_.size(), 0);
    for (std::size_t i = 0; i < a.limbs_.size(); ++i)
    {
      std::uint64_t carry = 0;
      for (std::size_t j = 0; j < b.limbs_.size(); ++j)
      {
        const std::uint64_t t = std::uint64_t(a.limbs_[i]) * b.limbs_[j] + r.limbs_[i + j] + carry;
        r.limbs_[i + j] = std::uint32_t(t);
        carry = t >> 32;
      }
      r.limbs_[i + b.limbs_.size()] = std::uint32_t(carry);
    }
    r.trim();
    return r;
  }

private:
  BigInt() = default;

  void trim()
  {
    while (!limbs_.empty() && limbs_.back() == 0)
      limbs_.pop_back();
  }

  static int compareMagnitude(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b)
  {
    if (a.size() != b.size())
      return a.size() < b.size() ? -1 : 1;
    for (std::size_t i = a.size(); i-- > 0;)
      if (a[i] != b[i])
        return a[i] < b[i] ? -1 : 1;
    return 0;
  }

  static BigInt add(const BigInt& a, const BigInt& b, bool negate_b)
  {
    const bool b_negative = b.negative_ != negate_b;
    BigInt r;
    if (a.negative_ == b_negative)
    {
      r.negative_ = a.negative_;
      const std::vector<std::uint32_t>& longer = a.limbs_.size() >= b.limbs_.size() ? a.limbs_ : b.limbs_;
      const std::vector<std::uint32_t>& shorter = a.limbs_.size() >= b.limbs_.size() ? b.limbs_ : a.limbs_;
      r.limbs_.assign(longer.size() + 1, 0);
      std::uint64_t carry = 0;
      for (std::size_t i = 0; i < longer.size(); ++i)
      {
        const std::uint64_t t = std::uint64_t(longer[i]) + (i < shorter.size() ? shorter[i] : 0) + carry;
        r.limbs_[i] = std::uint32_t(t);
        carry = t >> 32;
      }
      r.limbs_[longer.size()] = std::uint32_t(carry);
    }
    else
    {
      const int order = compareMagnitude(a.limbs_, b.limbs_);
      if (order == 0)
        return r;
      const std::vector<std::uint32_t>& larger = order > 0 ? a.limbs_ : b.limbs_;
      const std::vector<std::uint32_t>& smaller = order > 0 ? b.limbs_ : a.limbs_;
      r.negative_ = order > 0 ? a.negative_ : b_negative;
      r.limbs_.assign(larger.size(), 0);
      std::int64_t borrow = 0;
      for (std::size_t i = 0; i < larger.size(); ++i)
      {
        std::int64_t t = std::int64_t(larger[i]) - (i < smaller.size() ? smaller[i] : 0) - borrow;
        borrow = t < 0 ? 1 : 0;
        r.limbs_[i] = std::uint32_t(t + (borrow << 32));
      }
    }
    r.trim();
    return r;
  }

  bool negative_ = false;
  std::vector<std::uint32_t> limbs_;  // little-endian magnitude, no leading zero limb
};

bool allSafe(const double* values, int n)
{
  for (int i = 0; i < n; ++i)
    if (!inSafeRange(values[i]))
      return false;
  return true;
}

/// allSafe() for the coordinates of four 3D points.
bool pointsSafe(const double* a, const double* b, const double* c, const double* x)
{
  for (const double* point : { a, b, c, x })
    if (!allSafe(point, 3))
      return false;
  return true;
}

int orient2dBig(double pu, double pw, double qu, double qw, double xu, double xw)
{
  const BigInt p_u(pu), p_w(pw);
  return ((BigInt(qu) - p_u) * (BigInt(xw) - p_w) - (BigInt(qw) - p_w) * (BigInt(xu) - p_u)).sign();
}

int orient3dBig(const double* a, const double* b, const double* c, const double* x)
{
  const BigInt ax(a[0]), ay(a[1]), az(a[2]);
  const BigInt ux = BigInt(b[0]) - ax, uy = BigInt(b[1]) - ay, uz = BigInt(b[2]) - az;
  const BigInt wx = BigInt(c[0]) - ax, wy = BigInt(c[1]) - ay, wz = BigInt(c[2]) - az;
  const BigInt dx = BigInt(x[0]) - ax, dy = BigInt(x[1]) - ay, dz = BigInt(x[2]) - az;
  return ((uy * wz - uz * wy) * dx + (uz * wx - ux * wz) * dy + (ux * wy - uy * wx) * dz).sign();
}
}  // namespace

int orient2dExact(double pu, double pw, double qu, double qw, double xu, double xw)
{
  const double values[6] = { pu, pw, qu, qw, xu, xw };
  if (!allSafe(values, 6))
    return orient2dBig(pu, pw, qu, qw, xu, xw);
  double a[2], b[2], c[2], d[2];
  const int na = difference(qu, pu, a), nb = difference(xw, pw, b);
  const int nc = difference(qw, pw, c), nd = difference(xu, pu, d);
  double left[8], right[8];
  const int nl = multiply(a, na, b, nb, left);
  const int nr = multiply(c, nc, d, nd, right);
  negate(right, nr);
  double det[16];
  for (int i = 0; i < nl; ++i)
    det[i] = left[i];
  return sign(det, addInto(det, nl, right, nr));
}

int orient2d(double pu, double pw, double qu, double qw, double xu, double xw)
{
  const double values[6] = { pu, pw, qu, qw, xu, xw };
  if (allSafe(values, 6))
  {
    const double p = (qu - pu) * (xw - pw);
    const double q = (qw - pw) * (xu - pu);
    const double det = p - q;
    const double bound = ORIENT2D_BOUND * (std::fabs(p) + std::fabs(q));
    if (det > bound)
      return 1;
    if (-det > bound)
      return -1;
    if (bound == 0.0)
      return 0;  // both products exactly zero (no underflow in the safe range)
  }
  return orient2dExact(pu, pw, qu, qw, xu, xw);
}

int orient3dExact(const double* a, const double* b, const double* c, const double* x)
{
  if (!pointsSafe(a, b, c, x))
    return orient3dBig(a, b, c, x);
  double u[3][2], w[3][2], d[3][2];
  int nu[3], nw[3], nd[3];
  for (int i = 0; i < 3; ++i)
  {
    nu[i] = difference(b[i], a[i], u[i]);
    nw[i] = difference(c[i], a[i], w[i]);
    nd[i] = difference(x[i], a[i], d[i]);
  }
  double det[192];
  int size = 0;
  for (int i = 0; i < 3; ++i)
  {
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    double p[8], q[8], normal[16], term[64];
    const int np = multiply(u[j], nu[j], w[k], nw[k], p);
    const int nq = multiply(u[k], nu[k], w[j], nw[j], q);
    negate(q, nq);
    for (int m = 0; m < np; ++m)
      normal[m] = p[m];
    const int nn = addInto(normal, np, q, nq);
    size = addInto(det, size, term, multiply(normal, nn, d[i], nd[i], term));
  }
  return sign(det, size);
}

int orient3d(const double* a, const double* b, const double* c, const double* x)
{
  if (pointsSafe(a, b, c, x))
  {
    const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    const double wx = c[0] - a[0], wy = c[1] - a[1], wz = c[2] - a[2];
    const double dx = x[0] - a[0], dy = x[1] - a[1], dz = x[2] - a[2];
    const double px = uy * wz, qx = uz * wy, py = uz * wx, qy = ux * wz, pz = ux * wy, qz = uy * wx;
    const double det = (px - qx) * dx + (py - qy) * dy + (pz - qz) * dz;
    const double bound = ORIENT3D_BOUND * ((std::fabs(px) + std::fabs(qx)) * std::fabs(dx) +
                                           (std::fabs(py) + std::fabs(qy)) * std::fabs(dy) +
                                           (std::fabs(pz) + std::fabs(qz)) * std::fabs(dz));
    if (det > bound)
      return 1;
    if (-det > bound)
      return -1;
    if (bound == 0.0)
      return 0;
  }
  return orient3dExact(a, b, c, x);
}

}  // namespace exact
}  // namespace map_builder::core