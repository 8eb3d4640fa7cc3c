#include "map_builder/geometry/triangle_mesh.h"

namespace map_builder::core
{
void TriangleMesh::append(const TriangleMesh& other)
{
  triangles.insert(triangles.end(), other.triangles.begin(), other.triangles.end());
}

void TriangleMesh::transform(const Eigen::Affine3d& transform)
{
  for (Triangle& triangle : triangles)
    for (Eigen::Vector3d& vertex : triangle)
      vertex = transform * vertex;
}

Eigen::AlignedBox3d TriangleMesh::bounds() const
{
  Eigen::AlignedBox3d box;  // default-constructed: empty
  for (const Triangle& triangle : triangles)
    for (const Eigen::Vector3d& vertex : triangle)
      box.extend(vertex);
  return box;
}

std::size_t TriangleMesh::degenerateCount() const
{
  std::size_t count = 0;
  for (const Triangle& triangle : triangles)
    count += isDegenerate(triangle) ? 1 : 0;
  return count;
}

bool isDegenerate(const Triangle& triangle)
{
  return (triangle[1] - triangle[0]).cross(triangle[2] - triangle[0]).isZero(0.0);
}

Eigen::Affine3d poseFromXYZRPY(double x, double y, double z, double roll, double pitch, double yaw)
{
  Eigen::Affine3d pose = Eigen::Affine3d::Identity();
  pose.translate(Eigen::Vector3d(x, y, z));
  pose.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
              Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
  return pose;
}

}  // namespace map_builder::core