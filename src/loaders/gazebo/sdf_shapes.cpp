// Tessellation of SDF's analytic shapes (see sdf_loader.h for the segment counts).

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "loaders/gazebo/internal/sdf_loader.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
const double PI = 3.14159265358979323846;

void addQuad(TriangleMesh& mesh, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
             const Eigen::Vector3d& d)
{
  mesh.triangles.push_back({ a, b, c });
  mesh.triangles.push_back({ a, c, d });
}

/// Ring of ROUND_SEGMENTS points of `radius` at height `z`, vertex k at angle 2 pi k / N from +x.
std::vector<Eigen::Vector3d> ring(double radius_x, double radius_y, double z)
{
  std::vector<Eigen::Vector3d> points(ROUND_SEGMENTS);
  for (int k = 0; k < ROUND_SEGMENTS; ++k)
  {
    const double angle = 2.0 * PI * k / ROUND_SEGMENTS;
    points[std::size_t(k)] = Eigen::Vector3d(radius_x * std::cos(angle), radius_y * std::sin(angle), z);
  }
  return points;
}

/// Triangles between two rings of the same size (`lower` below `upper`).
void addBand(TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& lower, const std::vector<Eigen::Vector3d>& upper)
{
  for (std::size_t k = 0; k < lower.size(); ++k)
  {
    const std::size_t next = (k + 1) % lower.size();
    addQuad(mesh, lower[k], lower[next], upper[next], upper[k]);
  }
}

/// Triangles from a ring to a single pole point.
void addFan(TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& ring_points, const Eigen::Vector3d& pole)
{
  for (std::size_t k = 0; k < ring_points.size(); ++k)
    mesh.triangles.push_back({ ring_points[k], ring_points[(k + 1) % ring_points.size()], pole });
}

struct Edge
{
  Eigen::Vector2d a, b;  // a.x() < b.x()
};

/// y of the edge at x; exact at the edge's end points, so neighbouring trapezoids share vertices.
double yAt(const Edge& edge, double x)
{
  if (x == edge.a.x())
    return edge.a.y();
  if (x == edge.b.x())
    return edge.b.y();
  return edge.a.y() + (edge.b.y() - edge.a.y()) * ((x - edge.a.x()) / (edge.b.x() - edge.a.x()));
}
}  // namespace

TriangleMesh boxTriangles(const Eigen::Vector3d& size)
{
  const Eigen::Vector3d h = size / 2.0;
  auto corner = [&h](int i)
  { return Eigen::Vector3d((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z()); };
  TriangleMesh mesh;
  // Faces as corner indices (bit 0: +x, bit 1: +y, bit 2: +z).
  const int faces[6][4] = { { 0, 2, 3, 1 }, { 4, 5, 7, 6 }, { 0, 1, 5, 4 },
                            { 2, 6, 7, 3 }, { 0, 4, 6, 2 }, { 1, 3, 7, 5 } };
  for (const auto& face : faces)
    addQuad(mesh, corner(face[0]), corner(face[1]), corner(face[2]), corner(face[3]));
  return mesh;
}

TriangleMesh cylinderTriangles(double radius, double length)
{
  const std::vector<Eigen::Vector3d> bottom = ring(radius, radius, -length / 2.0);
  const std::vector<Eigen::Vector3d> top = ring(radius, radius, length / 2.0);
  TriangleMesh mesh;
  addBand(mesh, bottom, top);
  // Caps as fans from vertex 0: the cap polygon is convex.
  for (int k = 1; k + 1 < ROUND_SEGMENTS; ++k)
  {
    mesh.triangles.push_back({ bottom[0], bottom[std::size_t(k + 1)], bottom[std::size_t(k)] });
    mesh.triangles.push_back({ top[0], top[std::size_t(k)], top[std::size_t(k + 1)] });
  }
  return mesh;
}

TriangleMesh ellipsoidTriangles(const Eigen::Vector3d& radii)
{
  std::vector<std::vector<Eigen::Vector3d>> rings;
  for (int i = 1; i < SPHERE_STACKS; ++i)
  {
    const double polar = PI * i / SPHERE_STACKS;
    rings.push_back(ring(radii.x() * std::sin(polar), radii.y() * std::sin(polar), radii.z() * std::cos(polar)));
  }
  TriangleMesh mesh;
  addFan(mesh, rings.front(), Eigen::Vector3d(0.0, 0.0, radii.z()));
  for (std::size_t i = 0; i + 1 < rings.size(); ++i)
    addBand(mesh, rings[i + 1], rings[i]);
  addFan(mesh, rings.back(), Eigen::Vector3d(0.0, 0.0, -radii.z()));
  return mesh;
}

TriangleMesh capsuleTriangles(double radius, double length)
{
  const double half = length / 2.0;
  // Top half-sphere rings from the pole down to the equator (i = CAPSULE_CAP_STACKS, z = half).
  std::vector<std::vector<Eigen::Vector3d>> top, bottom;
  for (int i = 1; i <= CAPSULE_CAP_STACKS; ++i)
  {
    const double polar = (PI / 2.0) * i / CAPSULE_CAP_STACKS;
    const double r = i == CAPSULE_CAP_STACKS ? radius : radius * std::sin(polar);
    const double dz = i == CAPSULE_CAP_STACKS ? 0.0 : radius * std::cos(polar);
    top.push_back(ring(r, r, half + dz));
    bottom.push_back(ring(r, r, -half - dz));
  }
  TriangleMesh mesh;
  addFan(mesh, top.front(), Eigen::Vector3d(0.0, 0.0, half + radius));
  for (std::size_t i = 0; i + 1 < top.size(); ++i)
    addBand(mesh, top[i + 1], top[i]);
  addBand(mesh, bottom.back(), top.back());
  for (std::size_t i = 0; i + 1 < bottom.size(); ++i)
    addBand(mesh, bottom[i], bottom[i + 1]);
  addFan(mesh, bottom.front(), Eigen::Vector3d(0.0, 0.0, -half - radius));
  return mesh;
}

TriangleMesh polylineTriangles(const std::vector<std::vector<Eigen::Vector2d>>& polygons, double height)
{
  TriangleMesh mesh;
  std::vector<Edge> edges;
  std::vector<double> xs;
  for (std::vector<Eigen::Vector2d> points : polygons)
  {
    if (points.size() > 1 && points.front() == points.back())
      points.pop_back();
    if (points.size() < 3)
      continue;
    for (std::size_t k = 0; k < points.size(); ++k)
    {
      const Eigen::Vector2d& p = points[k];
      const Eigen::Vector2d& q = points[(k + 1) % points.size()];
      addQuad(mesh, Eigen::Vector3d(p.x(), p.y(), 0.0), Eigen::Vector3d(q.x(), q.y(), 0.0),
              Eigen::Vector3d(q.x(), q.y(), height), Eigen::Vector3d(p.x(), p.y(), height));
      xs.push_back(p.x());
      // Edges parallel to y bound no slab: the caps' sides there are the side walls.
      if (p.x() != q.x())
        edges.push_back(p.x() < q.x() ? Edge{ p, q } : Edge{ q, p });
    }
  }
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());

  // Caps: between consecutive vertex abscissae no edge starts, ends or (for simple polygons)
  // crosses another, so the edges spanning a slab sorted by y bound the inside (even-odd) in pairs.
  std::vector<std::pair<double, const Edge*>> spanning;
  for (std::size_t s = 0; s + 1 < xs.size(); ++s)
  {
    const double x0 = xs[s], x1 = xs[s + 1];
    spanning.clear();
    for (const Edge& edge : edges)
      if (edge.a.x() <= x0 && edge.b.x() >= x1)
        spanning.emplace_back(yAt(edge, x0) + yAt(edge, x1), &edge);
    std::sort(spanning.begin(), spanning.end(), [](const auto& lhs, const auto& rhs) { return lhs.first < rhs.first; });
    for (std::size_t e = 0; e + 1 < spanning.size(); e += 2)
    {
      const Edge& low = *spanning[e].second;
      const Edge& high = *spanning[e + 1].second;
      for (double z : { 0.0, height })
        addQuad(mesh, Eigen::Vector3d(x0, yAt(low, x0), z), Eigen::Vector3d(x1, yAt(low, x1), z),
                Eigen::Vector3d(x1, yAt(high, x1), z), Eigen::Vector3d(x0, yAt(high, x0), z));
    }
  }
  return mesh;
}

}  // namespace detail
}  // namespace map_builder::core
