#include "map_builder/geometry/loaded_model.h"

#include <iomanip>
#include <sstream>

namespace map_builder::core
{
TriangleMesh clipPlane(const InfinitePlane& plane, const Eigen::AlignedBox3d& box)
{
  TriangleMesh mesh;
  const Eigen::Vector3d& n = plane.normal;
  int w = 0;
  n.cwiseAbs().maxCoeff(&w);
  if (box.isEmpty() || n[w] == 0.0)
    return mesh;
  const int u = (w + 1) % 3, v = (w + 2) % 3;
  const double d = n.dot(plane.point);
  // The plane as a height field w(u, v) over the box's (u, v) rectangle; exact where n_u = n_v = 0.
  auto height = [&](const Eigen::Vector2d& p) { return (d - n[u] * p.x() - n[v] * p.y()) / n[w]; };
  std::vector<Eigen::Vector2d> polygon = { { box.min()[u], box.min()[v] },
                                           { box.max()[u], box.min()[v] },
                                           { box.max()[u], box.max()[v] },
                                           { box.min()[u], box.max()[v] } };
  // Keep the part where the height lies in [min_w, max_w] (Sutherland-Hodgman, one bound at a time).
  for (int side = 0; side < 2 && !polygon.empty(); ++side)
  {
    auto inside = [&](const Eigen::Vector2d& p)
    { return side == 0 ? height(p) - box.min()[w] : box.max()[w] - height(p); };
    std::vector<Eigen::Vector2d> clipped;
    for (std::size_t i = 0; i < polygon.size(); ++i)
    {
      const Eigen::Vector2d& a = polygon[i];
      const Eigen::Vector2d& b = polygon[(i + 1) % polygon.size()];
      const double fa = inside(a), fb = inside(b);
      if (fa >= 0.0)
        clipped.push_back(a);
      if ((fa >= 0.0) != (fb >= 0.0))
        clipped.push_back(a + (b - a) * (fa / (fa - fb)));
    }
    polygon.swap(clipped);
  }
  if (polygon.size() < 3)
    return mesh;
  auto lift = [&](const Eigen::Vector2d& p)
  {
    Eigen::Vector3d q;
    q[u] = p.x();
    q[v] = p.y();
    q[w] = height(p);
    return q;
  };
  for (std::size_t i = 1; i + 1 < polygon.size(); ++i)
    mesh.triangles.push_back({ lift(polygon[0]), lift(polygon[i]), lift(polygon[i + 1]) });
  return mesh;
}

const TriangleMesh& meshForGrid(const LoadedModel& model, const GridSpec& spec, TriangleMesh& storage)
{
  if (model.planes.empty())
    return model.mesh;
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(spec.grid_size);
  const Eigen::AlignedBox3d box(gridMin(spec) - margin, gridMax(spec) + margin);
  storage = model.mesh;
  for (const InfinitePlane& plane : model.planes)
    storage.append(clipPlane(plane, box));
  return storage;
}

std::string LoadedModel::timingSummary() const
{
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << "loaded in " << load_seconds << " s";
  for (std::size_t s = 0; s < stages.size(); ++s)
  {
    out << (s ? ", " : ": ") << stages[s].name << " " << stages[s].seconds << " s";
    if (!stages[s].detail.empty())
      out << " (" << stages[s].detail << ")";
  }
  return out.str();
}

std::string LoadedModel::summary() const
{
  std::ostringstream out;
  out << path << ": " << format << ", " << mesh.size() << " triangles (" << degenerate_triangles << " degenerate)";
  if (!planes.empty())
    out << " and " << planes.size() << " infinite plane(s)";
  if (!excluded_models.empty())
  {
    out << ", " << excluded_models.size() << " model(s) excluded (";
    for (std::size_t i = 0; i < excluded_models.size(); ++i)
      out << (i ? ", " : "") << excluded_models[i];
    out << ")";
  }
  if (!mesh.empty())
  {
    const Eigen::AlignedBox3d box = mesh.bounds();
    out.precision(6);
    out << ", bounds x [" << box.min().x() << ", " << box.max().x() << "] y [" << box.min().y() << ", " << box.max().y()
        << "] z [" << box.min().z() << ", " << box.max().z() << "] m";
  }
  return out.str();
}

}  // namespace map_builder::core
