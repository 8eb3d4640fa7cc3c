// Voxelisers (doc/contract.md section 2). Expected cells of the hand-made meshes are derived in the comments from the
// closed box rule on grids whose bounds are exact binary fractions, so no rounding is involved; the fast voxeliser is
// then compared with the FCL reference on meshes and models.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <queue>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "map_builder/loaders/model_loader.h"
#include "map_builder/reference/fcl_voxelizer.h"
#include "map_builder/util/errors.h"
#include "map_builder/voxel/voxelizer.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
using Vec = Eigen::Vector3d;

using test::makeSpec;

/// The 12 triangles of the box [lo, hi] transformed by `pose`.
using test::boxMesh;

/// A UV sphere (closed), `rings` x `segments` quads split into triangles.
TriangleMesh sphereMesh(const Vec& centre, double radius, int rings, int segments)
{
  const double pi = 3.14159265358979323846;
  auto point = [&](int r, int s)
  {
    const double theta = pi * r / rings, phi = 2 * pi * s / segments;
    return Vec(centre +
               radius * Vec(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)));
  };
  TriangleMesh mesh;
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s)
    {
      mesh.triangles.push_back({ point(r, s), point(r + 1, s), point(r + 1, s + 1) });
      mesh.triangles.push_back({ point(r, s), point(r + 1, s + 1), point(r, s + 1) });
    }
  return mesh;
}

/// A closed vertical cylinder (n-gon prism with caps).
TriangleMesh cylinderMesh(const Vec& base, double radius, double height, int segments)
{
  const double pi = 3.14159265358979323846;
  TriangleMesh mesh;
  const Vec up(0, 0, height);
  for (int s = 0; s < segments; ++s)
  {
    const double a0 = 2 * pi * s / segments, a1 = 2 * pi * (s + 1) / segments;
    const Vec p0 = base + radius * Vec(std::cos(a0), std::sin(a0), 0),
              p1 = base + radius * Vec(std::cos(a1), std::sin(a1), 0);
    mesh.triangles.push_back({ p0, p1, Vec(p1 + up) });
    mesh.triangles.push_back({ p0, Vec(p1 + up), Vec(p0 + up) });
    mesh.triangles.push_back({ base, p1, p0 });
    mesh.triangles.push_back({ Vec(base + up), Vec(p0 + up), Vec(p1 + up) });
  }
  return mesh;
}

Eigen::Affine3d rotation(double angle, const Vec& axis, const Vec& translation = Vec::Zero())
{
  Eigen::Affine3d pose = Eigen::Affine3d::Identity();
  pose.translate(translation);
  pose.rotate(Eigen::AngleAxisd(angle, axis.normalized()));
  return pose;
}

/// A small room: floor slab, walls with a door gap, a ramp, a rotated crate, a sphere, a pillar and a table.
TriangleMesh roomMesh()
{
  TriangleMesh mesh;
  mesh.append(boxMesh(Vec(0, 0, -0.1), Vec(4, 3, 0)));
  mesh.append(boxMesh(Vec(0, 0, 0), Vec(4, 0.1, 1.5)));
  mesh.append(boxMesh(Vec(0, 2.9, 0), Vec(4, 3, 1.5)));
  mesh.append(boxMesh(Vec(0, 0, 0), Vec(0.1, 1.2, 1.5)));
  mesh.append(boxMesh(Vec(0, 2.0, 0), Vec(0.1, 3, 1.5)));
  mesh.append(boxMesh(Vec(-0.5, -0.05, 0), Vec(0.5, 0.05, 0.01), rotation(0.3, Vec(1, 0, 0), Vec(2.0, 1.0, 0.1))));
  mesh.append(boxMesh(Vec(-0.2, -0.3, 0), Vec(0.2, 0.3, 0.4), rotation(0.7, Vec(0.2, 0.3, 1), Vec(3.0, 2.0, 0.05))));
  mesh.append(sphereMesh(Vec(1.3, 2.2, 0.55), 0.33, 9, 14));
  mesh.append(cylinderMesh(Vec(2.7, 0.7, 0), 0.17, 1.1, 13));
  mesh.append(boxMesh(Vec(1.0, 0.5, 0.7), Vec(1.8, 1.1, 0.74)));
  for (double x : { 1.02, 1.75 })
    for (double y : { 0.52, 1.05 })
      mesh.append(boxMesh(Vec(x, y, 0), Vec(x + 0.03, y + 0.03, 0.7)));
  return mesh;
}

/// Zero-area and near-zero-area triangles inside the room: two segments, a point, and a sliver of area 1.4e-16 m^2
/// (its third vertex is the decimal midpoint of the other two, which doubles miss by an ulp).
TriangleMesh degenerateMesh()
{
  TriangleMesh mesh;
  mesh.triangles.push_back({ Vec(0.3, 0.4, 0.2), Vec(1.9, 1.3, 1.1), Vec(1.1, 0.85, 0.65) });  // the sliver
  mesh.triangles.push_back({ Vec(0.3, 0.4, 0.2), Vec(1.9, 1.3, 1.1), Vec(0.3, 0.4, 0.2) });    // its segment
  mesh.triangles.push_back({ Vec(3.1, 0.3, 0.9), Vec(3.1, 0.3, 0.9), Vec(3.6, 1.7, 0.3) });
  mesh.triangles.push_back({ Vec(2.2, 2.4, 0.8), Vec(2.2, 2.4, 0.8), Vec(2.2, 2.4, 0.8) });
  return mesh;
}

/// Every cell of `grid` equals expected(i, j, k).
void expectCells(const DenseGrid& grid, const std::function<bool(int, int, int)>& expected)
{
  const GridSpec& s = grid.spec();
  int wrong = 0;
  for (int k = 0; k < s.nz(); ++k)
    for (int j = 0; j < s.ny(); ++j)
      for (int i = 0; i < s.nx(); ++i)
        if (grid.occupied(i, j, k) != expected(i, j, k) && ++wrong <= 10)
          ADD_FAILURE() << "cell (" << i << ", " << j << ", " << k << ") is " << int(grid.at(i, j, k));
  EXPECT_EQ(wrong, 0);
}

bool inRange(int c, int lo, int hi)
{
  return c >= lo && c <= hi;
}

VoxelizeOptions withThreads(int threads, bool fill = false)
{
  VoxelizeOptions options;
  options.threads = threads;
  options.fill_interior = fill;
  return options;
}

// ------------------------------------------------------------------------------- exact cell sets

// Unit cube [0, 1]^3 on g = 0.25 with origin (-0.5, -0.5, 0) and LO = 2: along every axis cell c spans
// [-0.5 + c/4, -0.25 + c/4]. The closed box meets the closed cube along an axis iff -0.5 + c/4 <= 1 and
// -0.25 + c/4 >= 0, i.e. c in [1, 6] (c = 1 and c = 6 only touch the faces x = 0 and x = 1). It lies inside the
// open cube iff -0.5 + c/4 > 0 and -0.25 + c/4 < 1, i.e. c in [3, 4]. Surface cells: [1, 6]^3 minus [3, 4]^3 =
// 216 - 8 = 208; interior fill adds the 8.
TEST(VoxelizerFast, UnitCubeWithFacesOnCellPlanes)
{
  const TriangleMesh cube = boxMesh(Vec(0, 0, 0), Vec(1, 1, 1));
  const GridSpec spec = makeSpec(-0.5, -0.5, 0.0, 0.25, 8, 8, 6, 2);
  for (int threads : { 1, 2 })
  {
    const DenseGrid surface = FastVoxelizer().voxelize(cube, spec, withThreads(threads));
    EXPECT_EQ(surface.occupiedCount(), 208u);
    expectCells(surface,
                [](int i, int j, int k)
                {
                  const bool meets = inRange(i, 1, 6) && inRange(j, 1, 6) && inRange(k, 1, 6);
                  const bool inside = inRange(i, 3, 4) && inRange(j, 3, 4) && inRange(k, 3, 4);
                  return meets && !inside;
                });
    const DenseGrid filled = FastVoxelizer().voxelize(cube, spec, withThreads(threads, true));
    EXPECT_EQ(filled.occupiedCount(), 216u);
    expectCells(filled, [](int i, int j, int k) { return inRange(i, 1, 6) && inRange(j, 1, 6) && inRange(k, 1, 6); });
  }
}

// The same cube with the origin shifted by 0.37 g on every axis: cell c spans [-0.4075 + c/4, -0.1575 + c/4]. It
// meets the cube iff c <= 5.63 and c >= 0.63 -> [1, 5]; it is inside iff c >= 1.63 and c <= 4.63 - 1 -> [2, 4].
// Surface 5^3 - 3^3 = 98, filled 125.
TEST(VoxelizerFast, UnitCubeOnOffsetGrid)
{
  const TriangleMesh cube = boxMesh(Vec(0, 0, 0), Vec(1, 1, 1));
  const double shift = 0.37 * 0.25;
  const GridSpec spec = makeSpec(-0.5 + shift, -0.5 + shift, shift, 0.25, 8, 8, 6, 2);
  const DenseGrid surface = FastVoxelizer().voxelize(cube, spec);
  EXPECT_EQ(surface.occupiedCount(), 98u);
  expectCells(surface,
              [](int i, int j, int k)
              {
                return inRange(i, 1, 5) && inRange(j, 1, 5) && inRange(k, 1, 5) &&
                       !(inRange(i, 2, 4) && inRange(j, 2, 4) && inRange(k, 2, 4));
              });
  EXPECT_EQ(FastVoxelizer().voxelize(cube, spec, withThreads(0, true)).occupiedCount(), 125u);
}

// Box [0.25, 0.75] x [0.5, 1] x [0.125, 0.375] on g = 0.125 from the origin: cell c spans [c/8, (c+1)/8].
// x: meets for c/8 <= 0.75, (c+1)/8 >= 0.25 -> [1, 6], inside for c/8 > 0.25, (c+1)/8 < 0.75 -> [3, 4];
// y: meets [3, 8], inside [5, 6]; z: meets [0, 3], inside none (c > 1 and c < 2). So fill adds nothing.
TEST(VoxelizerFast, AxisAlignedBoxAtKnownPosition)
{
  const TriangleMesh box = boxMesh(Vec(0.25, 0.5, 0.125), Vec(0.75, 1.0, 0.375));
  const GridSpec spec = makeSpec(0, 0, 0, 0.125, 10, 10, 5, 0);
  const auto expected = [](int i, int j, int k) { return inRange(i, 1, 6) && inRange(j, 3, 8) && inRange(k, 0, 3); };
  expectCells(FastVoxelizer().voxelize(box, spec), expected);
  expectCells(FastVoxelizer().voxelize(box, spec, withThreads(2, true)), expected);
  EXPECT_EQ(FastVoxelizer().voxelize(box, spec).occupiedCount(), 6u * 6u * 4u);
}

// The triangle x + y + z = 1, x, y, z >= 0 (corners (1,0,0), (0,1,0), (0,0,1)). A closed box meets it iff its upper
// corner is >= 0 on every axis and sum(max(lower, 0)) <= 1 <= sum(upper) (the clipped box is connected, so the sum
// takes every value in between). With g = 0.25 from -0.5 many boxes touch the triangle exactly at a corner or an
// edge, where sum(upper) == 1 or sum(lower) == 1.
TEST(VoxelizerFast, SlopedTriangleTouchingCellCorners)
{
  TriangleMesh mesh;
  mesh.triangles.push_back({ Vec(1, 0, 0), Vec(0, 1, 0), Vec(0, 0, 1) });
  for (bool offset : { false, true })
  {
    const double ox = offset ? -0.5 + 0.37 * 0.25 : -0.5;
    const GridSpec spec = makeSpec(ox, ox, ox, 0.25, 8, 8, 8, 0);
    const DenseGrid grid = FastVoxelizer().voxelize(mesh, spec);
    int touching = 0;
    expectCells(grid,
                [&](int i, int j, int k)
                {
                  const double lo[3] = { ox + 0.25 * i, ox + 0.25 * j, ox + 0.25 * k };
                  double low_sum = 0, high_sum = 0;
                  for (double l : lo)
                  {
                    if (l + 0.25 < 0)
                      return false;
                    low_sum += std::max(l, 0.0);
                    high_sum += l + 0.25;
                  }
                  touching += low_sum == 1.0 || high_sum == 1.0;
                  return low_sum <= 1.0 && 1.0 <= high_sum;
                });
    if (!offset)
    {
      EXPECT_GT(touching, 10) << "the lattice grid must exercise exact touching";
    }
  }
}

// The flat triangle x, y >= 0, x + y <= 1 in z = 0: cells in the two layers around z = 0 whose square has its upper
// corner >= 0 and its lower-left corner within x + y <= 1 (both bounds exact multiples of 1/4).
TEST(VoxelizerFast, FlatTriangleOnCellPlane)
{
  TriangleMesh mesh;
  mesh.triangles.push_back({ Vec(0, 0, 0), Vec(1, 0, 0), Vec(0, 1, 0) });
  const GridSpec spec = makeSpec(-0.5, -0.5, 0, 0.25, 8, 8, 2, 2);
  expectCells(FastVoxelizer().voxelize(mesh, spec),
              [](int i, int j, int k)
              {
                const double x0 = -0.5 + 0.25 * i, y0 = -0.5 + 0.25 * j;
                return (k == 1 || k == 2) && x0 + 0.25 >= 0 && y0 + 0.25 >= 0 &&
                       std::max(x0, 0.0) + std::max(y0, 0.0) <= 1.0;
              });
}

// Zero-area triangles still occupy the cells they touch. The segment (0,0,0)-(1,1,0) (third vertex its midpoint)
// meets a square iff [x0, x1] and [y0, y1] share a t in [0, 1]: it passes through lattice points, so diagonal
// neighbours that touch it only at a corner count. A point on a lattice corner touches the 8 cells around it.
TEST(VoxelizerFast, DegenerateTrianglesTouchingExactly)
{
  TriangleMesh segment;
  segment.triangles.push_back({ Vec(0, 0, 0), Vec(1, 1, 0), Vec(0.5, 0.5, 0) });
  const GridSpec spec = makeSpec(-0.5, -0.5, 0, 0.25, 8, 8, 2, 2);
  expectCells(FastVoxelizer().voxelize(segment, spec),
              [](int i, int j, int k)
              {
                const double x0 = -0.5 + 0.25 * i, y0 = -0.5 + 0.25 * j;
                const double lo = std::max({ x0, y0, 0.0 }), hi = std::min({ x0 + 0.25, y0 + 0.25, 1.0 });
                return (k == 1 || k == 2) && lo <= hi;
              });
  // Along the diagonal: cells (c, c) for c in [1, 6] and the corner-touching (c, c+1), (c+1, c) for c in [1, 5]:
  // 6 + 10 = 16 per layer, 32 in total.
  EXPECT_EQ(FastVoxelizer().voxelize(segment, spec).occupiedCount(), 32u);

  TriangleMesh point;
  point.triangles.push_back({ Vec(0.25, 0.5, 0.0), Vec(0.25, 0.5, 0.0), Vec(0.25, 0.5, 0.0) });
  expectCells(FastVoxelizer().voxelize(point, spec),
              [](int i, int j, int k) { return inRange(i, 2, 3) && inRange(j, 3, 4) && inRange(k, 1, 2); });
  TriangleMesh inner_point;
  inner_point.triangles.push_back({ Vec(0.3, 0.6, 0.1), Vec(0.3, 0.6, 0.1), Vec(0.3, 0.6, 0.1) });
  expectCells(FastVoxelizer().voxelize(inner_point, spec),
              [](int i, int j, int k) { return i == 3 && j == 4 && k == 2; });
}

// triangleIntersectsBox on contacts decided by a single exact comparison or orientation.
TEST(VoxelizerBoxTest, TouchingAndNearMisses)
{
  const Vec zero(0, 0, 0), half(0.5, 0.5, 0.5);
  const double below_half = std::nextafter(0.5, 0.0);
  const Vec just_under(below_half, below_half, below_half);
  // The plane x + y + z = 1.5 passes through the box's upper corner (0.5, 0.5, 0.5).
  const Triangle plane = { Vec(1.5, 0, 0), Vec(0, 1.5, 0), Vec(0, 0, 1.5) };
  EXPECT_TRUE(triangleIntersectsBox(plane, zero, half));
  EXPECT_FALSE(triangleIntersectsBox(plane, zero, just_under));
  // A segment ending on the corner, and one along x + y = 1 at z = 0.5 passing through the corner (an edge x edge
  // contact that only the cross-product axes decide).
  const Triangle from_corner = { half, Vec(1, 1, 1), Vec(1, 1, 1) };
  EXPECT_TRUE(triangleIntersectsBox(from_corner, zero, half));
  EXPECT_FALSE(triangleIntersectsBox(from_corner, zero, just_under));
  const Triangle skew = { Vec(0, 1, 0.5), Vec(1, 0, 0.5), Vec(0.25, 0.75, 0.5) };
  EXPECT_TRUE(triangleIntersectsBox(skew, zero, half));
  EXPECT_FALSE(triangleIntersectsBox(skew, zero, just_under));
  // Its bounding box overlaps the box [0, 0.45]^2 x [0, 1] but the segment (x + y = 1) does not reach it.
  EXPECT_FALSE(triangleIntersectsBox(skew, zero, Vec(0.45, 0.45, 1.0)));
  // A segment lying in the top face's plane z = 1 of [0, 1]^3 touches it along its length.
  const Triangle on_face = { Vec(0, 0.5, 1), Vec(0.5, 0, 1), Vec(0.5, 0, 1) };
  EXPECT_TRUE(triangleIntersectsBox(on_face, zero, Vec(1, 1, 1)));
  EXPECT_FALSE(triangleIntersectsBox(on_face, zero, Vec(1, 1, std::nextafter(1.0, 0.0))));
  // A point on a box corner, and one just outside.
  const Triangle corner_point = { half, half, half };
  EXPECT_TRUE(triangleIntersectsBox(corner_point, zero, half));
  EXPECT_FALSE(triangleIntersectsBox(corner_point, zero, just_under));
  // A triangle containing the box (it crosses it) and one whose plane crosses the box but which lies beside it.
  EXPECT_TRUE(triangleIntersectsBox({ Vec(-5, -5, 0.3), Vec(5, -5, 0.3), Vec(0, 5, 0.3) }, zero, half));
  EXPECT_FALSE(triangleIntersectsBox({ Vec(1, 1, 0), Vec(2, 1, 0), Vec(1, 2, 1) }, zero, half));
  // An empty box meets nothing.
  EXPECT_FALSE(triangleIntersectsBox(plane, half, zero));
}

/**
 * Independent oracle: the textbook 13-axis separating-axis test (box normals, triangle normal, edge x box axes,
 * zero axes skipped, which also covers segments and points), evaluated in doubles. On inputs that are multiples
 * of 1/8 within a few metres every product and sum below is exact, so the oracle is exact there.
 */
bool satOverlap(const Triangle& t, const Vec& lo, const Vec& hi)
{
  const Vec centre = (lo + hi) / 2, half = (hi - lo) / 2;
  const Vec v[3] = { t[0] - centre, t[1] - centre, t[2] - centre };
  const auto separated = [&](const Vec& axis)
  {
    if (axis.isZero(0.0))
      return false;
    const double p0 = axis.dot(v[0]), p1 = axis.dot(v[1]), p2 = axis.dot(v[2]);
    const double r = half.x() * std::abs(axis.x()) + half.y() * std::abs(axis.y()) + half.z() * std::abs(axis.z());
    return std::min({ p0, p1, p2 }) > r || std::max({ p0, p1, p2 }) < -r;
  };
  const Vec edges[3] = { v[1] - v[0], v[2] - v[1], v[0] - v[2] };
  if (separated(Vec::UnitX()) || separated(Vec::UnitY()) || separated(Vec::UnitZ()) ||
      separated(edges[0].cross(edges[1])))
    return false;
  for (const Vec& edge : edges)
    for (int k = 0; k < 3; ++k)
      if (separated(Vec::Unit(k).cross(edge)))
        return false;
  return true;
}

/// A random triangle with vertices on the 1/4 lattice in [-1.5, 1.5]^3; one in four is a segment or a point.
Triangle latticeTriangle(std::mt19937& random)
{
  std::uniform_int_distribution<int> coordinate(-6, 6);
  auto vertex = [&]() -> Vec { return Vec(coordinate(random), coordinate(random), coordinate(random)) / 4.0; };
  Triangle t = { vertex(), vertex(), vertex() };
  switch (random() % 8)
  {
    case 0:
      t[2] = t[0];  // a segment with a repeated vertex
      break;
    case 1:
      t[2] = t[0] + 2.0 * (t[1] - t[0]);  // three collinear vertices
      break;
    case 2:
      t[1] = t[2] = t[0];  // a point
      break;
    case 3:
      t[1].z() = t[2].z() = t[0].z();  // axis-aligned, like floors and walls
      break;
    default:
      break;
  }
  return t;
}

// Random lattice triangles and boxes (including flat and zero-size boxes): contacts at corners, edges and faces are
// everywhere, and every decision must equal the exact oracle's.
TEST(VoxelizerBoxTest, AgreesWithExactOracleOnLatticeInputs)
{
  std::mt19937 random(2024);
  std::uniform_int_distribution<int> corner(-7, 6), size(0, 4);
  int touching = 0, meets = 0;
  for (int trial = 0; trial < 200000; ++trial)
  {
    const Triangle t = latticeTriangle(random);
    const Vec lo = Vec(corner(random), corner(random), corner(random)) / 4.0;
    const Vec hi = lo + Vec(size(random), size(random), size(random)) / 4.0;
    const bool expected = satOverlap(t, lo, hi);
    ASSERT_EQ(triangleIntersectsBox(t, lo, hi), expected)
        << "trial " << trial << ": (" << t[0].transpose() << ") (" << t[1].transpose() << ") (" << t[2].transpose()
        << ") box (" << lo.transpose() << ") - (" << hi.transpose() << ")";
    meets += expected;
    const Vec shrink = Vec::Constant(1.0 / 1024);
    touching += expected && (hi - lo).minCoeff() > 0 && !satOverlap(t, lo + shrink, hi - shrink);
  }
  EXPECT_GT(meets, 5000);
  EXPECT_GT(touching, 1000) << "enough contacts exactly on the boundary";
}

// The same oracle on whole grids: every cell of the voxelisation of random lattice triangles, alone and in meshes,
// on a grid whose cell planes are lattice planes. This exercises the row searches around every kind of contact.
TEST(VoxelizerFast, RandomLatticeTrianglesMatchExactOracle)
{
  std::mt19937 random(77);
  for (double g : { 0.25, 0.125 })
  {
    const int n = int(3.5 / g);
    const GridSpec spec = makeSpec(-1.75, -1.75, -1.75 + 4 * g, g, n, n, n - 4, 4);
    for (int trial = 0; trial < (g == 0.25 ? 600 : 150); ++trial)
    {
      TriangleMesh mesh;
      const int count = trial % 3 == 0 ? 5 : 1;
      for (int m = 0; m < count; ++m)
        mesh.triangles.push_back(latticeTriangle(random));
      const DenseGrid grid = FastVoxelizer().voxelize(mesh, spec, withThreads(1 + trial % 3));
      for (int k = 0; k < spec.nz(); ++k)
        for (int j = 0; j < spec.ny(); ++j)
          for (int i = 0; i < spec.nx(); ++i)
          {
            const Vec lo(cellLowerX(spec, i), cellLowerY(spec, j), cellLowerZ(spec, k));
            const Vec hi(cellLowerX(spec, i + 1), cellLowerY(spec, j + 1), cellLowerZ(spec, k + 1));
            bool expected = false;
            for (const Triangle& t : mesh.triangles)
              expected = expected || satOverlap(t, lo, hi);
            ASSERT_EQ(grid.occupied(i, j, k), expected)
                << "g " << g << " trial " << trial << " cell " << i << " " << j << " " << k;
          }
    }
  }
}

// ------------------------------------------------------------------------------ fast vs reference

/// A grid covering `mesh` with a margin of two cells, its origin moved by `shift` cells off the g lattice.
GridSpec coveringSpec(const TriangleMesh& mesh, double g, const Vec& shift)
{
  const Eigen::AlignedBox3d box = mesh.bounds();
  const double ox = (std::floor(box.min().x() / g) - 2 + shift.x()) * g;
  const double oy = (std::floor(box.min().y() / g) - 2 + shift.y()) * g;
  const double oz = (std::floor(box.min().z() / g) + 1 + shift.z()) * g;
  const int nx = int(std::ceil((box.max().x() - ox) / g)) + 2, ny = int(std::ceil((box.max().y() - oy) / g)) + 2;
  const int hi = std::max(1, int(std::ceil((box.max().z() - oz) / g)) + 2);
  return makeSpec(ox, oy, oz, g, nx, ny, hi, 3);
}

// Generic position: a different fraction of g per axis, so that no face or edge of a model with decimal coordinates
// (slopes 0, +-1, +-2, ...) passes exactly through cell corners. The same fraction on every axis is not enough: an
// edge along x = y would then meet cell corners exactly.
const Vec GENERIC(0.37, 0.61, 0.23);
const Vec LATTICE(0, 0, 0);

/// Whether the box of cell c, grown by `margin` on every side (shrunk when negative), meets a triangle.
bool boxMeetsMesh(const TriangleMesh& mesh, const GridSpec& s, int i, int j, int k, double margin)
{
  const Vec lo = Vec(cellLowerX(s, i), cellLowerY(s, j), cellLowerZ(s, k)).array() - margin;
  const Vec hi = Vec(cellLowerX(s, i + 1), cellLowerY(s, j + 1), cellLowerZ(s, k + 1)).array() + margin;
  for (const Triangle& t : mesh.triangles)
    if (triangleIntersectsBox(t, lo, hi))
      return true;
  return false;
}

struct Comparison
{
  std::size_t cells = 0, compared = 0, mismatches = 0, fast_occupied = 0;
  double fast_seconds = 0, reference_seconds = 0;
};

/**
 * Compares the fast voxeliser with the reference. Grids up to `full_budget` cells are compared cell by cell;
 * larger ones on a sample (every near-surface cell with probability 1/8 and 4000 uniform cells) through the probe.
 * With `exact`, every compared cell must agree; otherwise each disagreement must be a cell within 1e-6 m of
 * touching (its box grown by 1e-6 m meets the mesh, shrunk by 1e-6 m it does not).
 */
Comparison compareWithReference(const TriangleMesh& mesh, const GridSpec& spec, bool exact,
                                std::size_t full_budget = 700000)
{
  Comparison result;
  result.cells = spec.cellCount();
  auto start = std::chrono::steady_clock::now();
  const DenseGrid fast = FastVoxelizer().voxelize(mesh, spec, withThreads(2));
  result.fast_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.fast_occupied = fast.occupiedCount();

  std::vector<std::size_t> sample;
  std::vector<std::uint8_t> reference_cells;
  start = std::chrono::steady_clock::now();
  if (result.cells <= full_budget)
  {
    reference_cells = ReferenceVoxelizer().voxelize(mesh, spec, withThreads(2)).cells();
    for (std::size_t c = 0; c < result.cells; ++c)
      sample.push_back(c);
  }
  else
  {
    std::mt19937 random(7);
    const int nx = spec.nx(), ny = spec.ny(), nz = spec.nz();
    const auto& f = fast.cells();
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
        {
          bool near = false;
          for (int d = 0; d < 7 && !near; ++d)
          {
            const int di = d == 1 ? -1 : d == 2 ? 1 : 0, dj = d == 3 ? -1 : d == 4 ? 1 : 0;
            const int dk = d == 5 ? -1 : d == 6 ? 1 : 0;
            const int ii = i + di, jj = j + dj, kk = k + dk;
            near = ii >= 0 && ii < nx && jj >= 0 && jj < ny && kk >= 0 && kk < nz && f[cellIndex(spec, ii, jj, kk)];
          }
          if (near && random() % 8 == 0)
            sample.push_back(cellIndex(spec, i, j, k));
        }
    std::uniform_int_distribution<std::size_t> any(0, result.cells - 1);
    for (int n = 0; n < 4000; ++n)
      sample.push_back(any(random));
    const ReferenceVoxelizer::CellProbe probe(mesh);
    reference_cells.assign(result.cells, 0);
    std::vector<std::thread> threads;
    for (int t = 0; t < 2; ++t)
      threads.emplace_back(
          [&, t]
          {
            for (std::size_t n = std::size_t(t); n < sample.size(); n += 2)
            {
              const std::size_t c = sample[n];
              const int i = int(c % std::size_t(nx)), j = int(c / std::size_t(nx) % std::size_t(ny));
              const int k = int(c / (std::size_t(nx) * std::size_t(ny)));
              reference_cells[c] = probe.occupied(spec, i, j, k);
            }
          });
    for (std::thread& thread : threads)
      thread.join();
  }
  result.reference_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.compared = sample.size();

  for (std::size_t c : sample)
  {
    if ((fast.cells()[c] != 0) == (reference_cells[c] != 0))
      continue;
    ++result.mismatches;
    const int i = int(c % std::size_t(spec.nx())), j = int(c / std::size_t(spec.nx()) % std::size_t(spec.ny()));
    const int k = int(c / (std::size_t(spec.nx()) * std::size_t(spec.ny())));
    if (exact)
    {
      ADD_FAILURE() << "fast " << int(fast.cells()[c]) << " vs reference " << int(reference_cells[c]) << " at (" << i
                    << ", " << j << ", " << k << ") on " << spec.toString();
      continue;
    }
    EXPECT_TRUE(boxMeetsMesh(mesh, spec, i, j, k, 1e-6)) << "cell (" << i << ", " << j << ", " << k << ") is not near";
    EXPECT_FALSE(boxMeetsMesh(mesh, spec, i, j, k, -1e-6))
        << "cell (" << i << ", " << j << ", " << k << ") clearly meets the mesh";
  }
  return result;
}

void report(const std::string& what, const GridSpec& spec, const Comparison& c)
{
  std::printf(
      "  %-36s g %.3f %9zu cells, %8zu compared, %6zu occupied, %4zu mismatches; fast %.4f s, "
      "reference %.2f s\n",
      what.c_str(), spec.grid_size, c.cells, c.compared, c.fast_occupied, c.mismatches, c.fast_seconds,
      c.reference_seconds);
}

/// Exact agreement on generic grids (origin shifted by 0.37 g), near-touching differences only on lattice ones.
void checkAgainstReference(const std::string& what, const TriangleMesh& mesh, const std::vector<double>& sizes)
{
  for (double g : sizes)
  {
    const GridSpec generic = coveringSpec(mesh, g, GENERIC);
    const Comparison exact = compareWithReference(mesh, generic, true);
    report(what + " (generic)", generic, exact);
    EXPECT_EQ(exact.mismatches, 0u) << what << " on " << generic.toString();
    EXPECT_GT(exact.fast_occupied, 0u);
    const GridSpec lattice = coveringSpec(mesh, g, LATTICE);
    report(what + " (lattice)", lattice, compareWithReference(mesh, lattice, false));
  }
}

TEST(VoxelizerFast, MatchesReferenceOnHandMadeMeshes)
{
  checkAgainstReference("unit cube", boxMesh(Vec(0, 0, 0), Vec(1, 1, 1)), { 0.1, 0.0625 });
  checkAgainstReference(
      "rotated box",
      boxMesh(Vec(-0.4, -0.3, -0.2), Vec(0.4, 0.3, 0.2), rotation(0.6, Vec(1, 2, 3), Vec(0.3, 0.1, 0.5))), { 0.05 });
  checkAgainstReference("sphere", sphereMesh(Vec(0.1, 0.2, 0.3), 0.7, 12, 20), { 0.05 });
  checkAgainstReference("room", roomMesh(), { 0.1, 0.05 });
}

// FCL's GJK misjudges zero-area and sliver triangles (it misses a point touching cell corners and reports a box 2 mm
// away from the sliver as colliding), so these are checked against the segment rule instead: on a generic grid a
// sliver 1e-16 m wide occupies exactly the cells of its long edge, and a segment those of the same segment given
// with its vertices in another order.
TEST(VoxelizerFast, SliversAndSegmentsAgree)
{
  const TriangleMesh parts = degenerateMesh();
  for (double g : { 0.1, 0.05, 0.02 })
  {
    const GridSpec spec = coveringSpec(roomMesh(), g, GENERIC);
    TriangleMesh sliver, segment, reversed;
    sliver.triangles = { parts.triangles[0] };
    segment.triangles = { parts.triangles[1] };
    reversed.triangles = { { Vec(1.9, 1.3, 1.1), Vec(1.9, 1.3, 1.1), Vec(0.3, 0.4, 0.2) } };
    const DenseGrid cells = FastVoxelizer().voxelize(segment, spec);
    EXPECT_GE(cells.occupiedCount(), std::size_t(1.6 / g)) << "at least one cell per g along x";
    EXPECT_TRUE(FastVoxelizer().voxelize(sliver, spec) == cells) << g;
    EXPECT_TRUE(FastVoxelizer().voxelize(reversed, spec) == cells) << g;
  }
}

TEST(VoxelizerFast, ResultDoesNotDependOnThreads)
{
  TriangleMesh mesh = roomMesh();
  mesh.append(degenerateMesh());
  mesh.append(sphereMesh(Vec(2, 1.5, 0.5), 1.2, 20, 31));
  for (bool offset : { false, true })
  {
    const GridSpec spec = coveringSpec(mesh, 0.02, offset ? GENERIC : LATTICE);
    const DenseGrid one = FastVoxelizer().voxelize(mesh, spec, withThreads(1));
    EXPECT_GT(one.occupiedCount(), 10000u);
    for (int threads : { 2, 3, 0 })
      EXPECT_TRUE(FastVoxelizer().voxelize(mesh, spec, withThreads(threads)) == one) << threads << " threads";
    const DenseGrid filled = FastVoxelizer().voxelize(mesh, spec, withThreads(1, true));
    EXPECT_TRUE(FastVoxelizer().voxelize(mesh, spec, withThreads(3, true)) == filled);
  }
}

// ------------------------------------------------------------------------------------- models

std::string modelFile(const std::string& name)
{
  return std::string(MAP_BUILDER_SOURCE_DIR) + "/models/" + name;
}

TEST(VoxelizerFast, SampleWorldMatchesReference)
{
  const LoadedModel model = loadModel(modelFile("EnvSampleWithBumpAndObstacle.wrl"));
  checkAgainstReference("EnvSampleWithBumpAndObstacle", model.mesh, { 0.1, 0.05 });
}

TEST(VoxelizerFast, FixturesMatchReference)
{
  const std::string data = std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data";
  int loaded = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(data))
  {
    if (!entry.is_regular_file())
      continue;
    const std::string path = entry.path().string();
    ModelPlacement placement;
    if (path.find("_mm.") != std::string::npos)
      placement.scale = 0.001;
    LoadedModel model;
    try
    {
      model = loadModel(path, placement);
    }
    catch (const ModelLoadError&)
    {
      continue;  // the loader's rejection fixtures
    }
    ++loaded;
    checkAgainstReference(entry.path().filename().string(), model.mesh, { 0.1, 0.05 });
  }
  EXPECT_GE(loaded, 8);
}

// The models of test/data/openhrp/, written as OpenHRP3's are: zero-thickness floors, quads, wedges with zero-area
// triangles, an uneven patch, thin boards turned Z up and scaled, Joints with every Transform field. Named one by one,
// so that one failing to load fails here rather than being passed over as a rejection fixture.
TEST(VoxelizerFast, OpenHrpStyleFixturesMatchReference)
{
  const std::string dir = std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/openhrp/";
  for (const char* name : { "floor_segments.wrl", "boxes_on_floor.wrl", "ramps_on_floor.wrl", "room_with_cabinet.wrl",
                            "joint_pose.wrl", "extern_protos.wrl" })
    checkAgainstReference(name, loadModel(dir + name).mesh, { 0.1, 0.05 });
  // Boards 0.02 to 0.04 m thick, at cells of their thickness.
  checkAgainstReference("cabinet.wrl", loadModel(dir + "cabinet.wrl").mesh, { 0.1, 0.05, 0.02 });
}

// An extra on OpenHRP3's own sample models, where present (see test::openHrpModelsDir()).
TEST(VoxelizerFast, OpenHrpModelsMatchReference)
{
  const std::string dir = test::openHrpModelsDir();
  if (!std::filesystem::is_directory(dir))
    GTEST_SKIP() << dir
                 << " is absent; VoxelizerFast.OpenHrpStyleFixturesMatchReference checks the same on the "
                    "repository's fixtures (test/data/openhrp/)";
  int loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
  {
    if (entry.path().extension() != ".wrl")
      continue;
    ++loaded;
    checkAgainstReference(entry.path().filename().string(), loadModel(entry.path().string()).mesh, { 0.1, 0.05 });
  }
  EXPECT_GE(loaded, 8);
}

// ------------------------------------------------------------------------------ interface details

TEST(VoxelizerReference, ProbeAgreesWithVoxelize)
{
  // voxelize() skips cells far from the mesh's bounds; the probe tests every cell it is asked about.
  const TriangleMesh mesh = roomMesh();
  const GridSpec spec = coveringSpec(mesh, 0.25, LATTICE);
  const DenseGrid grid = ReferenceVoxelizer().voxelize(mesh, spec);
  const ReferenceVoxelizer::CellProbe probe(mesh);
  for (int k = 0; k < spec.nz(); ++k)
    for (int j = 0; j < spec.ny(); ++j)
      for (int i = 0; i < spec.nx(); ++i)
        ASSERT_EQ(probe.occupied(spec, i, j, k), grid.occupied(i, j, k)) << i << " " << j << " " << k;
  EXPECT_GT(grid.occupiedCount(), 100u);
}

/// Both voxelisers by name, so one test body checks the same contract on each.
DenseGrid voxelizeWith(const std::string& name, const TriangleMesh& mesh, const GridSpec& spec,
                       const VoxelizeOptions& options = VoxelizeOptions())
{
  if (name == "reference")
    return ReferenceVoxelizer().voxelize(mesh, spec, options);
  return FastVoxelizer().voxelize(mesh, spec, options);
}

TEST(Voxelizer, InvalidSpecIsRefused)
{
  const TriangleMesh cube = boxMesh(Vec(0, 0, 0), Vec(1, 1, 1));
  for (const char* name : { "fast", "reference" })
  {
    EXPECT_THROW(voxelizeWith(name, cube, makeSpec(0, 0, 0, 0.0, 4, 4, 4, 0)), GridSpecError) << name;
    EXPECT_THROW(voxelizeWith(name, cube, makeSpec(0, 0, 0, 0.1, 0, 4, 4, 0)), GridSpecError) << name;
    EXPECT_THROW(voxelizeWith(name, cube, makeSpec(NAN, 0, 0, 0.1, 4, 4, 4, 0)), GridSpecError) << name;
  }
}

TEST(Voxelizer, EmptyMeshAndNonFiniteTrianglesOccupyNothing)
{
  const GridSpec spec = makeSpec(-1, -1, 0, 0.25, 8, 8, 4, 4);
  TriangleMesh bad;
  bad.triangles.push_back({ Vec(0, 0, 0), Vec(NAN, 0, 0), Vec(0, 1, 0) });
  bad.triangles.push_back({ Vec(0, 0, 0), Vec(INFINITY, 0, 0), Vec(0, 1, 0) });
  for (const char* name : { "fast", "reference" })
  {
    EXPECT_EQ(voxelizeWith(name, TriangleMesh(), spec).occupiedCount(), 0u) << name;
    EXPECT_EQ(voxelizeWith(name, bad, spec).occupiedCount(), 0u) << name;
  }
}

TEST(Voxelizer, MeshOutsideTheGridOccupiesNothing)
{
  const GridSpec spec = makeSpec(0, 0, 0, 0.25, 4, 4, 4, 0);
  EXPECT_EQ(FastVoxelizer().voxelize(boxMesh(Vec(2, 0, 0), Vec(3, 1, 1)), spec).occupiedCount(), 0u);
  // A box enclosing the whole grid has no face inside it: nothing occupied, and fill finds no enclosed cell since
  // every cell connects to the grid boundary.
  EXPECT_EQ(
      FastVoxelizer().voxelize(boxMesh(Vec(-5, -5, -5), Vec(5, 5, 5)), spec, withThreads(1, true)).occupiedCount(), 0u);
  // A face exactly on the grid's outer plane x = 1 touches the last column.
  const DenseGrid touching = FastVoxelizer().voxelize(boxMesh(Vec(1, 0, 0), Vec(2, 1, 1)), spec);
  expectCells(touching, [](int i, int, int) { return i == 3; });
}

TEST(Voxelizer, ProgressFromTheCallingThread)
{
  const TriangleMesh mesh = roomMesh();
  const GridSpec spec = coveringSpec(mesh, 0.1, GENERIC);
  for (const char* name : { "fast", "reference" })
  {
    std::vector<double> seen;
    bool other_thread = false;
    const std::thread::id caller = std::this_thread::get_id();
    VoxelizeOptions options = withThreads(2);
    options.progress = [&](double fraction)
    {
      seen.push_back(fraction);
      other_thread = other_thread || std::this_thread::get_id() != caller;
    };
    voxelizeWith(name, mesh, spec, options);
    ASSERT_FALSE(seen.empty()) << name;
    EXPECT_FALSE(other_thread) << name;
    EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end())) << name;
    EXPECT_GE(seen.front(), 0.0);
    EXPECT_EQ(seen.back(), 1.0) << name;
  }
}

// ------------------------------------------------------------------------------------ interior fill

/// Independent check: breadth-first search from the boundary over 6-connected free cells.
DenseGrid naiveFill(DenseGrid grid)
{
  const GridSpec& s = grid.spec();
  std::vector<char> reached(grid.cells().size(), 0);
  std::queue<std::array<int, 3>> queue;
  auto visit = [&](int i, int j, int k)
  {
    if (i < 0 || j < 0 || k < 0 || i >= s.nx() || j >= s.ny() || k >= s.nz())
      return;
    const std::size_t c = cellIndex(s, i, j, k);
    if (grid.cells()[c] == 0 && !reached[c])
    {
      reached[c] = 1;
      queue.push({ i, j, k });
    }
  };
  for (int k = 0; k < s.nz(); ++k)
    for (int j = 0; j < s.ny(); ++j)
      for (int i = 0; i < s.nx(); ++i)
        if (i == 0 || j == 0 || k == 0 || i == s.nx() - 1 || j == s.ny() - 1 || k == s.nz() - 1)
          visit(i, j, k);
  while (!queue.empty())
  {
    const auto c = queue.front();
    queue.pop();
    visit(c[0] - 1, c[1], c[2]);
    visit(c[0] + 1, c[1], c[2]);
    visit(c[0], c[1] - 1, c[2]);
    visit(c[0], c[1] + 1, c[2]);
    visit(c[0], c[1], c[2] - 1);
    visit(c[0], c[1], c[2] + 1);
  }
  for (std::size_t c = 0; c < reached.size(); ++c)
    grid.cells()[c] = grid.cells()[c] != 0 || !reached[c];
  return grid;
}

TEST(VoxelizerFill, EnclosedCellBecomesOccupied)
{
  // A 5^3 grid with a one-cell shell around the centre (2, 2, 2): only the centre is enclosed. A shell missing one
  // face cell encloses nothing (6-connectivity through the gap). Diagonal gaps do not leak.
  DenseGrid grid(makeSpec(0, 0, 0, 1, 5, 5, 5, 0));
  for (int k = 1; k <= 3; ++k)
    for (int j = 1; j <= 3; ++j)
      for (int i = 1; i <= 3; ++i)
        grid.set(i, j, k, (i != 2 || j != 2 || k != 2) ? 1 : 0);
  DenseGrid filled = grid;
  fillInterior(filled);
  EXPECT_EQ(filled.occupiedCount(), 27u);
  EXPECT_TRUE(filled.occupied(2, 2, 2));

  DenseGrid leaky = grid;
  leaky.set(2, 2, 3, 0);
  fillInterior(leaky);
  EXPECT_EQ(leaky.occupiedCount(), 25u);

  DenseGrid corners_only = grid;  // the shell's 8 corners removed: faces and edges still seal the centre
  for (int n = 0; n < 8; ++n)
    corners_only.set(n & 1 ? 3 : 1, n & 2 ? 3 : 1, n & 4 ? 3 : 1, 0);
  fillInterior(corners_only);
  EXPECT_EQ(corners_only.occupiedCount(), 27u - 8u);
  EXPECT_TRUE(corners_only.occupied(2, 2, 2));
}

TEST(VoxelizerFill, BoundaryCellsAreNeverFilled)
{
  // Free cells on the grid boundary are reachable by definition, even when walled in on the inside.
  DenseGrid grid(makeSpec(0, 0, 0, 1, 3, 3, 1, 0));
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i)
      grid.set(i, j, 0, (i == 1 && j == 1) ? 0 : 1);
  fillInterior(grid);
  EXPECT_FALSE(grid.occupied(1, 1, 0)) << "a 1-layer grid has no interior";
}

TEST(VoxelizerFill, AgreesWithBreadthFirstSearch)
{
  std::mt19937 random(99);
  // Random occupancy around the percolation threshold gives many small enclosed pockets; the large grid has many
  // short runs, enough to overflow the fill's bounded stack and take its rescan path.
  for (const GridSpec& spec : { makeSpec(0, 0, 0, 1, 7, 9, 6, 0), makeSpec(0, 0, 0, 1, 40, 30, 20, 5),
                                makeSpec(0, 0, 0, 1, 120, 110, 100, 0) })
  {
    for (double density : { 0.3, 0.55, 0.7 })
    {
      DenseGrid grid(spec);
      std::bernoulli_distribution occupied(density);
      for (std::uint8_t& cell : grid.cells())
        cell = occupied(random);
      const DenseGrid expected = naiveFill(grid);
      fillInterior(grid);
      EXPECT_TRUE(grid == expected) << spec.toString() << " density " << density;
    }
  }
}

TEST(VoxelizerFill, HollowAndOpenBoxes)
{
  // A closed box is filled; the same box without its top face (an open crate) is not.
  const TriangleMesh closed = boxMesh(Vec(0.2, 0.2, 0.2), Vec(0.8, 0.8, 0.8));
  TriangleMesh open = closed;
  open.triangles.erase(open.triangles.begin() + 2, open.triangles.begin() + 4);  // the z = hi face
  const GridSpec spec = makeSpec(0.037, 0.037, 0.037, 0.1, 10, 10, 10, 0);
  const DenseGrid surface = FastVoxelizer().voxelize(closed, spec);
  const DenseGrid filled = FastVoxelizer().voxelize(closed, spec, withThreads(0, true));
  // Cell c spans [0.037 + 0.1 c, 0.137 + 0.1 c]: it meets [0.2, 0.8] for c in [1, 7] and lies inside for c in [2, 6].
  EXPECT_EQ(surface.occupiedCount(), 7u * 7u * 7u - 5u * 5u * 5u);
  EXPECT_EQ(filled.occupiedCount(), 7u * 7u * 7u);
  const DenseGrid open_filled = FastVoxelizer().voxelize(open, spec, withThreads(0, true));
  EXPECT_TRUE(open_filled == FastVoxelizer().voxelize(open, spec));
}

}  // namespace
}  // namespace map_builder::core