#pragma once
// Small builders shared by the core tests: a grid from its eight values and a box as triangles.

#include "map_builder/core/grid_spec.h"
#include "map_builder/core/triangle_mesh.h"

#include <cstdint>

namespace map_builder::core::test
{
/// The eight SetGrid values in their order (no validation).
inline GridSpec makeSpec(double ox, double oy, double oz, double g, int nx, int ny, int hi, int lo)
{
  GridSpec spec;
  spec.origin_x = ox;
  spec.origin_y = oy;
  spec.origin_z = oz;
  spec.grid_size = g;
  spec.grid_number_x = std::int16_t(nx);
  spec.grid_number_y = std::int16_t(ny);
  spec.grid_number_z_hi = std::int16_t(hi);
  spec.grid_number_z_lo = std::int16_t(lo);
  return spec;
}

/// The 12 triangles of the box [lo, hi], moved by `pose`.
inline TriangleMesh boxMesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                            const Eigen::Affine3d& pose = Eigen::Affine3d::Identity())
{
  Eigen::Vector3d c[8];
  for (int n = 0; n < 8; ++n)
    c[n] = pose * Eigen::Vector3d(n & 1 ? hi.x() : lo.x(), n & 2 ? hi.y() : lo.y(), n & 4 ? hi.z() : lo.z());
  const int faces[6][4] = { { 0, 2, 3, 1 }, { 4, 5, 7, 6 }, { 0, 1, 5, 4 },
                            { 2, 6, 7, 3 }, { 0, 4, 6, 2 }, { 1, 3, 7, 5 } };
  TriangleMesh mesh;
  for (const auto& f : faces)
  {
    mesh.triangles.push_back({ c[f[0]], c[f[1]], c[f[2]] });
    mesh.triangles.push_back({ c[f[0]], c[f[2]], c[f[3]] });
  }
  return mesh;
}

}  // namespace map_builder::core::test
