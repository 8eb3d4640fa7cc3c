#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "geometry/internal/exact_predicates.h"
#include "map_builder/util/parallel_for.h"
#include "map_builder/voxel/voxelizer.h"
#include "voxel/internal/voxelizer_internal.h"

namespace map_builder::core
{
namespace detail
{
CellBounds gridCellBounds(const GridSpec& spec)
{
  CellBounds bounds;
  for (int i = 0; i <= spec.nx(); ++i)
    bounds.axis[0].push_back(cellLowerX(spec, i));
  for (int j = 0; j <= spec.ny(); ++j)
    bounds.axis[1].push_back(cellLowerY(spec, j));
  for (int k = 0; k <= spec.nz(); ++k)
    bounds.axis[2].push_back(cellLowerZ(spec, k));
  return bounds;
}

namespace
{
/// Cell index arithmetic on one axis of a CellBounds.
class AxisCells
{
public:
  explicit AxisCells(const std::vector<double>& bounds)
    : b_(bounds.data()), n_(int(bounds.size()) - 1), lower_(bounds.front())
  {
    const double size = (bounds.back() - bounds.front()) / double(n_);
    inverse_size_ = size > 0.0 && std::isfinite(size) ? 1.0 / size : 0.0;
  }

  int count() const { return n_; }
  double bound(int c) const { return b_[c]; }

  /// A cell near coordinate x (only a starting guess), clamped to [0, n-1].
  int guess(double x) const
  {
    const double e = (x - lower_) * inverse_size_;
    if (!(e > 0.0))
      return 0;
    if (e >= double(n_ - 1))
      return n_ - 1;
    return int(e);
  }

  /// Smallest c with bound(c + 1) >= x (the first cell whose closed interval reaches x from below), n if none.
  int firstReaching(double x) const
  {
    int c = guess(x);
    if (b_[c + 1] < x)
    {
      while (c < n_ && b_[c + 1] < x)
        ++c;
      return c;
    }
    while (c > 0 && b_[c] >= x)
      --c;
    return c;
  }

  /// Largest c with bound(c) <= x, -1 if none.
  int lastReaching(double x) const
  {
    int c = guess(x);
    if (b_[c] > x)
    {
      while (c >= 0 && b_[c] > x)
        --c;
      return c;
    }
    while (c + 1 < n_ && b_[c + 1] <= x)
      ++c;
    return c;
  }

private:
  const double* b_;
  int n_;
  double lower_;
  double inverse_size_;
};

/**
 * One separating-axis half-plane of a triangle's projection along axis k onto the plane of axes (u, w): the
 * projected triangle lies in { x : sigma * orient2d(p, q, x) >= 0 }. A cell misses the triangle through this test
 * when even its corner maximising sigma * orient2d lies strictly outside; the cells meeting the triangle then lie
 * on the side `row_dir` along the current row axis.
 */
struct EdgeTest
{
  int u, w;
  int sel_u, sel_w;  // 0: lower, 1: upper cell bound on that axis gives the maximising corner
  int dir[3];        // the direction of the triangle from a cell failing this test, per axis (0 along k)
  int row_dir;
  int sigma;
  double pu, pw, qu, qw;
  double mu, mw;  // sigma * fl(pw - qw), sigma * fl(qu - pu): sigma * orient2d(p, q, x) ~ mw (xw - pw) + mu (xu - pu)
};

/**
 * Rasterises triangles into one block of cells, exactly (see rasterizeTriangles()).
 *
 * The separating-axis test of a closed box against a triangle reduces to signs of exact predicates:
 *  - the three box normals: the cell range of the triangle's bounding box (comparisons of coordinates);
 *  - the nine edge x axis crosses: per axis k, the 2D test of the triangle's projection along k against the cell's
 *    projected rectangle, i.e. the rectangle lies strictly outside one of the projected edge lines (orient2d of the
 *    rectangle's extreme corner). A collinear projection is a segment bounded by its line on both sides; a point
 *    projection adds nothing; an axis-parallel line is implied by the bounding box;
 *  - the triangle normal: orient3d of the two extreme corners. Needed only when no normal component is zero: a zero
 *    component makes a projection collinear, whose line test is the plane test.
 * Zero-area triangles fall out of the same rules (every projection collinear, no plane).
 *
 * Cells are visited in rows: for each cell row b, stage 2 finds the run of d cells whose rows along a meet the
 * projection along a; stage 3 then finds, in each such row along a, the run of cells meeting the triangle. Runs are
 * contiguous (a row of boxes meets a convex set in consecutive boxes) and every failed test tells on which side of
 * the cell the run lies, so each run costs O(log length) exact tests however large the triangle.
 */
class TriangleRasterizer
{
public:
  TriangleRasterizer(const CellBounds& bounds, bool grid_safe, std::uint8_t* cells)
    : axes_{ AxisCells(bounds.axis[0]), AxisCells(bounds.axis[1]), AxisCells(bounds.axis[2]) }
    , grid_safe_(grid_safe)
    , cells_(cells)
  {
    stride_[0] = 1;
    stride_[1] = std::size_t(axes_[0].count());
    stride_[2] = stride_[1] * std::size_t(axes_[1].count());
    for (int a = 0; a < 3; ++a)
      bound_[a] = bounds.axis[a].data();
  }

  /// The cell range [lo, hi] of the triangle's bounding box on every axis; false when it misses the grid.
  bool boxRange(const Triangle& triangle, int lo[3], int hi[3]) const
  {
    for (int a = 0; a < 3; ++a)
    {
      const double x0 = triangle[0][a], x1 = triangle[1][a], x2 = triangle[2][a];
      if (!std::isfinite(x0) || !std::isfinite(x1) || !std::isfinite(x2))
        return false;
      lo[a] = axes_[a].firstReaching(std::min(x0, std::min(x1, x2)));
      hi[a] = axes_[a].lastReaching(std::max(x0, std::max(x1, x2)));
      if (lo[a] > hi[a])
        return false;
    }
    return true;
  }

  /// Sets every cell within [lim_lo, lim_hi] (per axis, inclusive) that the closed triangle meets.
  void rasterize(const Triangle& triangle, const int lim_lo[3], const int lim_hi[3])
  {
    if (!boxRange(triangle, lo_, hi_))
      return;
    for (int a = 0; a < 3; ++a)
    {
      lo_[a] = std::max(lo_[a], lim_lo[a]);
      hi_[a] = std::min(hi_[a], lim_hi[a]);
      if (lo_[a] > hi_[a])
        return;
    }
    setup(triangle);
    sweep();
  }

private:
  void setup(const Triangle& triangle)
  {
    filtered_ = grid_safe_;
    for (int e = 0; e < 3; ++e)
      for (int a = 0; a < 3; ++a)
      {
        v_[e][a] = triangle[e][a];
        filtered_ = filtered_ && exact::inSafeRange(v_[e][a]);
      }
    // Exact orientation of the projection along each axis = exact sign of that normal component.
    for (int k = 0; k < 3; ++k)
    {
      const int u = (k + 1) % 3, w = (k + 2) % 3;
      s_[k] = exact::orient2d(v_[0][u], v_[0][w], v_[1][u], v_[1][w], v_[2][u], v_[2][w]);
    }
    const bool degenerate = s_[0] == 0 && s_[1] == 0 && s_[2] == 0;
    plane_ = s_[0] != 0 && s_[1] != 0 && s_[2] != 0;
    double eu[3], ew[3];
    for (int a = 0; a < 3; ++a)
    {
      eu[a] = v_[1][a] - v_[0][a];
      ew[a] = v_[2][a] - v_[0][a];
    }
    for (int i = 0; i < 3; ++i)
    {
      const int j = (i + 1) % 3, k = (i + 2) % 3;
      const double p = eu[j] * ew[k], q = eu[k] * ew[j];
      normal_[i] = p - q;
      permanent_[i] = std::fabs(p) + std::fabs(q);
    }

    // Row axis a: the one most parallel to the triangle (longest runs); stage-2 row axis d likewise among the rest.
    // Rows along x write contiguous memory, so x wins near-ties.
    double key[3];
    for (int i = 0; i < 3; ++i)
    {
      if (degenerate)
        key[i] = -(std::max(v_[0][i], std::max(v_[1][i], v_[2][i])) - std::min(v_[0][i], std::min(v_[1][i], v_[2][i])));
      else
        key[i] = std::fabs(normal_[i]);
    }
    key[0] *= degenerate ? 2.0 : 0.5;
    a_ = 0;
    for (int i = 1; i < 3; ++i)
      if (key[i] < key[a_])
        a_ = i;
    d_ = (a_ + 1) % 3;
    b_ = (a_ + 2) % 3;
    if (key[b_] < key[d_])
      std::swap(b_, d_);

    n2_ = n3_ = 0;
    for (int k = 0; k < 3; ++k)
    {
      const int u = (k + 1) % 3, w = (k + 2) % 3;
      double pu[3], pw[3];
      for (int e = 0; e < 3; ++e)
      {
        pu[e] = v_[e][u];
        pw[e] = v_[e][w];
      }
      if (s_[k] != 0)
      {
        for (int e = 0; e < 3; ++e)
          addEdge(k, pu[e], pw[e], pu[(e + 1) % 3], pw[(e + 1) % 3], s_[k]);
        continue;
      }
      // Collinear projection: a segment (both sides of its line bound it) or a point (no line).
      int p = -1, q = -1;
      if (pu[0] != pu[1] || pw[0] != pw[1])
        p = 0, q = 1;
      else if (pu[0] != pu[2] || pw[0] != pw[2])
        p = 0, q = 2;
      else if (pu[1] != pu[2] || pw[1] != pw[2])
        p = 1, q = 2;
      if (p >= 0)
      {
        addEdge(k, pu[p], pw[p], pu[q], pw[q], 1);
        addEdge(k, pu[p], pw[p], pu[q], pw[q], -1);
      }
    }
    for (int t = 0; t < n2_; ++t)
      stage2_[t].row_dir = stage2_[t].dir[d_];
    for (int t = 0; t < n3_; ++t)
      stage3_[t].row_dir = stage3_[t].dir[a_];
    for (int i = 0; i < 3; ++i)
    {
      plane_sel_[0][i] = s_[i] > 0;
      plane_sel_[1][i] = s_[i] < 0;
    }
  }

  void addEdge(int k, double pu, double pw, double qu, double qw, int sigma)
  {
    const int dir_u = sigma * ((pw > qw) - (pw < qw));
    const int dir_w = sigma * ((qu > pu) - (qu < pu));
    if (dir_u == 0 || dir_w == 0)
      return;  // an axis-parallel line: the bounding-box range already decides it
    EdgeTest& t = k == a_ ? stage2_[n2_++] : stage3_[n3_++];
    t.u = (k + 1) % 3;
    t.w = (k + 2) % 3;
    t.sel_u = dir_u > 0;
    t.sel_w = dir_w > 0;
    t.dir[k] = 0;
    t.dir[t.u] = dir_u;
    t.dir[t.w] = dir_w;
    t.sigma = sigma;
    t.pu = pu;
    t.pw = pw;
    t.qu = qu;
    t.qw = qw;
    t.mu = sigma > 0 ? pw - qw : qw - pw;
    t.mw = sigma > 0 ? qu - pu : pu - qu;
  }

  /// True when the cell at idx lies strictly outside the half-plane of `t`.
  bool fails(const EdgeTest& t, const int* idx) const
  {
    const double xu = bound_[t.u][idx[t.u] + t.sel_u];
    const double xw = bound_[t.w][idx[t.w] + t.sel_w];
    if (filtered_)
    {
      const double p = t.mw * (xw - t.pw);
      const double q = t.mu * (xu - t.pu);
      const double det = p + q;
      const double bound = exact::ORIENT2D_BOUND * (std::fabs(p) + std::fabs(q));
      if (det > bound || bound == 0.0)
        return false;
      if (-det > bound)
        return true;
    }
    return t.sigma * exact::orient2dExact(t.pu, t.pw, t.qu, t.qw, xu, xw) < 0;
  }

  /// Sign of orient3d(v0, v1, v2, corner) for the corner given by `sel` (0/1 per axis).
  int planeSign(const int* sel, const int* idx) const
  {
    double x[3];
    for (int i = 0; i < 3; ++i)
      x[i] = bound_[i][idx[i] + sel[i]];
    if (filtered_)
    {
      const double dx = x[0] - v_[0][0], dy = x[1] - v_[0][1], dz = x[2] - v_[0][2];
      const double det = normal_[0] * dx + normal_[1] * dy + normal_[2] * dz;
      const double bound = exact::ORIENT3D_BOUND * (permanent_[0] * std::fabs(dx) + permanent_[1] * std::fabs(dy) +
                                                    permanent_[2] * std::fabs(dz));
      if (det > bound)
        return 1;
      if (-det > bound)
        return -1;
      if (bound == 0.0)
        return 0;
    }
    return exact::orient3dExact(v_[0], v_[1], v_[2], x);
  }

  /// Stage 2: 0 when the row of cells along a through idx meets the triangle, else the direction along d.
  int classify2(const int* idx) const
  {
    for (int t = 0; t < n2_; ++t)
      if (fails(stage2_[t], idx))
        return stage2_[t].row_dir;
    return 0;
  }

  /// Stage 3: 0 when the cell meets the triangle, else the direction along a where the meeting cells lie.
  int classify3(const int* idx) const
  {
    if (plane_)
    {
      if (planeSign(plane_sel_[0], idx) < 0)  // the whole cell on the plane's negative side
        return s_[a_];
      if (planeSign(plane_sel_[1], idx) > 0)  // the whole cell on its positive side
        return -s_[a_];
    }
    for (int t = 0; t < n3_; ++t)
      if (fails(stage3_[t], idx))
        return stage3_[t].row_dir;
    return 0;
  }

  /**
   * The run [first, last] of cells c in [lo, hi] with classify(c) == 0, searched from `start`. The cells meeting
   * a convex set along a row are contiguous, and each miss says on which side the run lies, so galloping and
   * bisection find both ends in O(log length) probes. False when the run is empty.
   */
  template <class Classify>
  static bool findRun(int lo, int hi, int start, Classify classify, int& first, int& last)
  {
    int hit = start;
    int below = lo - 1, above = hi + 1;  // known misses (or the row's ends) bracketing the run
    const int r = classify(start);
    if (r != 0)
    {
      int from = start, step = 1;
      for (;;)
      {
        const int to = r > 0 ? std::min(from + step, hi) : std::max(from - step, lo);
        if (to == from)
          return false;
        const int rt = classify(to);
        if (rt == 0)
        {
          hit = to;
          (r > 0 ? below : above) = from;
          break;
        }
        if (rt == r)
        {
          from = to;
          step *= 2;
          continue;
        }
        // The run lies strictly between `from` (answering r) and `to` (answering -r), if anywhere.
        int near = from, far = to;
        for (;;)
        {
          if (std::abs(far - near) <= 1)
            return false;
          const int mid = near + (far - near) / 2;
          const int rm = classify(mid);
          if (rm == 0)
          {
            hit = mid;
            break;
          }
          (rm == r ? near : far) = mid;
        }
        (r > 0 ? below : above) = near;
        (r > 0 ? above : below) = far;
        break;
      }
    }
    first = runEnd(hit, below, classify);
    last = runEnd(hit, above, classify);
    return true;
  }

  /// The last cell of the run containing `good` towards `bad`, a known miss on that side (or just out of range).
  template <class Classify>
  static int runEnd(int good, int bad, Classify classify)
  {
    const int dir = bad > good ? 1 : -1;
    int step = 1;
    bool bisect = false;
    // Gallop until a miss is seen, then bisect between the last hit and the nearest miss.
    while (std::abs(bad - good) > 1)
    {
      int probe = good + dir * step;
      if (bisect || (dir > 0 ? probe >= bad : probe <= bad))
        probe = good + (bad - good) / 2;
      if (classify(probe) == 0)
      {
        good = probe;
        step *= 2;
      }
      else
      {
        bad = probe;
        bisect = true;
      }
    }
    return good;
  }

  void setRun(int axis, int first, int last, int* idx)
  {
    idx[axis] = first;
    std::uint8_t* cell =
        cells_ + std::size_t(idx[0]) + stride_[1] * std::size_t(idx[1]) + stride_[2] * std::size_t(idx[2]);
    if (axis == 0)
    {
      std::memset(cell, 1, std::size_t(last - first + 1));
      return;
    }
    const std::size_t stride = stride_[axis];  // a local: byte stores may alias members, forcing reloads
    for (int c = first; c <= last; ++c, cell += stride)
      *cell = 1;
  }

  int clampTo(int axis, int c) const { return std::min(std::max(c, lo_[axis]), hi_[axis]); }

  void sweep()
  {
    // Start guesses: a vertex with the smallest b coordinate lies in the first stage-2 row.
    int first_vertex = 0;
    for (int e = 1; e < 3; ++e)
      if (v_[e][b_] < v_[first_vertex][b_])
        first_vertex = e;
    int start_d = clampTo(d_, axes_[d_].guess(v_[first_vertex][d_]));
    int start_a_layer = clampTo(a_, axes_[a_].guess(v_[first_vertex][a_]));
    int idx[3];
    const auto stage2 = [&](int c)
    {
      idx[d_] = c;
      return classify2(idx);
    };
    const auto stage3 = [&](int c)
    {
      idx[a_] = c;
      return classify3(idx);
    };
    for (int ib = lo_[b_]; ib <= hi_[b_]; ++ib)
    {
      idx[b_] = ib;
      int d0 = lo_[d_], d1 = hi_[d_];
      if (n2_ > 0 && !findRun(lo_[d_], hi_[d_], start_d, stage2, d0, d1))
        continue;
      start_d = d0 + (d1 - d0) / 2;
      int start_a = start_a_layer;
      bool first_row = true;
      for (int id = d0; id <= d1; ++id)
      {
        idx[d_] = id;
        int a0 = lo_[a_], a1 = hi_[a_];
        if ((n3_ > 0 || plane_) && !findRun(lo_[a_], hi_[a_], start_a, stage3, a0, a1))
          continue;
        start_a = a0 + (a1 - a0) / 2;
        if (first_row)
        {
          start_a_layer = start_a;
          first_row = false;
        }
        setRun(a_, a0, a1, idx);
      }
    }
  }

  AxisCells axes_[3];
  const double* bound_[3];
  bool grid_safe_;
  std::uint8_t* cells_;
  std::size_t stride_[3];

  // Per triangle.
  int lo_[3], hi_[3];
  double v_[3][3];
  bool filtered_ = false;
  int s_[3];
  bool plane_ = false;
  int plane_sel_[2][3];
  double normal_[3], permanent_[3];
  int a_ = 0, b_ = 1, d_ = 2;
  EdgeTest stage2_[6], stage3_[6];
  int n2_ = 0, n3_ = 0;
};
}  // namespace

void rasterizeTriangles(const TriangleMesh& mesh, const CellBounds& bounds, std::uint8_t* cells, int threads,
                        const std::function<void(double)>& progress)
{
  bool grid_safe = true;
  for (int a = 0; a < 3; ++a)
    for (double b : bounds.axis[a])
      grid_safe = grid_safe && exact::inSafeRange(b);
  const int ny = bounds.count(1);
  const std::size_t n = mesh.triangles.size();
  const int max_threads = std::min(resolveThreads(threads), ny);

  // The y-range of every triangle, to hand each slab only the triangles reaching it, and the cells
  // of the triangles' boxes, a measure of the work.
  std::vector<int> row_lo(n), row_hi(n);
  const int chunks = int(std::min<std::size_t>(std::size_t(max_threads) * 4, n / 4096 + 1));
  std::vector<double> box_cells(std::size_t(chunks), 0.0);
  parallelFor(chunks, max_threads,
              [&](int chunk)
              {
                TriangleRasterizer probe(bounds, grid_safe, cells);
                int lo[3], hi[3];
                for (std::size_t t = n * std::size_t(chunk) / std::size_t(chunks);
                     t < n * std::size_t(chunk + 1) / std::size_t(chunks); ++t)
                {
                  if (probe.boxRange(mesh.triangles[t], lo, hi))
                  {
                    row_lo[t] = lo[1];
                    row_hi[t] = hi[1];
                    box_cells[std::size_t(chunk)] +=
                        double(hi[0] - lo[0] + 1) * double(hi[1] - lo[1] + 1) * double(hi[2] - lo[2] + 1);
                  }
                  else
                  {
                    row_lo[t] = 1;
                    row_hi[t] = 0;
                  }
                }
              });
  // Little work finishes before a thread would start: a thread per 256 triangles or per 64k cells
  // of their boxes, whichever gives more. The result is the same for any count.
  double work_cells = 0.0;
  for (const double c : box_cells)
    work_cells += c;
  const double wanted = 1.0 + std::max(double(n) / 256.0, work_cells / 65536.0);
  threads = int(std::min(double(max_threads), wanted));
  const int slabs = threads == 1 ? 1 : std::min(ny, 4 * threads);
  auto slabBegin = [&](int s) { return int(std::int64_t(ny) * s / slabs); };
  std::vector<int> slab_of_row(std::size_t(ny) + 1);
  for (int s = 0; s < slabs; ++s)
    for (int j = slabBegin(s); j < slabBegin(s + 1); ++j)
      slab_of_row[std::size_t(j)] = s;
  std::vector<std::size_t> offset(std::size_t(slabs) + 1, 0);
  for (std::size_t t = 0; t < n; ++t)
    if (row_lo[t] <= row_hi[t])
      for (int s = slab_of_row[std::size_t(row_lo[t])]; s <= slab_of_row[std::size_t(row_hi[t])]; ++s)
        ++offset[std::size_t(s) + 1];
  for (int s = 0; s < slabs; ++s)
    offset[std::size_t(s) + 1] += offset[std::size_t(s)];
  std::vector<std::uint32_t> members(offset.back());
  {
    std::vector<std::size_t> fill(offset.begin(), offset.end() - 1);
    for (std::size_t t = 0; t < n; ++t)
      if (row_lo[t] <= row_hi[t])
        for (int s = slab_of_row[std::size_t(row_lo[t])]; s <= slab_of_row[std::size_t(row_hi[t])]; ++s)
          members[fill[std::size_t(s)]++] = std::uint32_t(t);
  }

  parallelFor(
      slabs, threads,
      [&](int s)
      {
        TriangleRasterizer rasterizer(bounds, grid_safe, cells);
        const int lim_lo[3] = { 0, slabBegin(s), 0 };
        const int lim_hi[3] = { bounds.count(0) - 1, slabBegin(s + 1) - 1, bounds.count(2) - 1 };
        for (std::size_t m = offset[std::size_t(s)]; m < offset[std::size_t(s) + 1]; ++m)
          rasterizer.rasterize(mesh.triangles[members[m]], lim_lo, lim_hi);
      },
      progress);
}
}  // namespace detail

bool triangleIntersectsBox(const Triangle& triangle, const Eigen::Vector3d& box_min, const Eigen::Vector3d& box_max)
{
  if (!(box_min.array() <= box_max.array()).all())
    return false;  // an empty (or NaN) box meets nothing
  detail::CellBounds bounds;
  bool safe = true;
  for (int a = 0; a < 3; ++a)
  {
    bounds.axis[a] = { box_min[a], box_max[a] };
    safe = safe && exact::inSafeRange(box_min[a]) && exact::inSafeRange(box_max[a]);
  }
  std::uint8_t cell = 0;
  const int lim[3] = { 0, 0, 0 };
  detail::TriangleRasterizer(bounds, safe, &cell).rasterize(triangle, lim, lim);
  return cell != 0;
}

DenseGrid FastVoxelizer::voxelize(const TriangleMesh& mesh, const GridSpec& spec, const VoxelizeOptions& options) const
{
  spec.validate(std::numeric_limits<std::uint64_t>::max());
  DenseGrid grid(spec, options.headroom_bytes);
  // On a small grid a second thread costs more to start than it saves (measured: about 500k cells
  // break even here); an explicit thread count is kept. The result is the same either way.
  constexpr std::uint64_t AUTO_THREADS_MIN_CELLS = 1 << 19;
  const int threads = options.threads == 0 && spec.cellCount() < AUTO_THREADS_MIN_CELLS ? 1 : options.threads;
  detail::rasterizeTriangles(mesh, detail::gridCellBounds(spec), grid.cells().data(), threads, options.progress);
  if (options.fill_interior)
    fillInterior(grid);
  if (options.progress)
    options.progress(1.0);
  return grid;
}

}  // namespace map_builder::core