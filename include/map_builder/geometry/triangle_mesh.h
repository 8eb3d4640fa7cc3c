#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <vector>

namespace map_builder::core
{
/// One triangle as three world-space vertices [m]. Zero-area triangles are allowed.
using Triangle = std::array<Eigen::Vector3d, 3>;

/**
 * A world-space triangle soup, the common output of every model loader and the only input of the
 * voxelisers. Vertices are stored per triangle (no index buffer) so each triangle is read with
 * one contiguous access in the voxeliser's hot loop.
 */
struct TriangleMesh
{
  std::vector<Triangle> triangles;

  std::size_t size() const { return triangles.size(); }
  bool empty() const { return triangles.empty(); }

  /// Appends every triangle of `other`.
  void append(const TriangleMesh& other);
  /// Applies `transform` to every vertex.
  void transform(const Eigen::Affine3d& transform);
  /// Axis-aligned bounds of all vertices; min > max (empty box) when there are no triangles.
  Eigen::AlignedBox3d bounds() const;
  /// Triangles whose area is zero in double arithmetic (repeated or collinear vertices).
  std::size_t degenerateCount() const;
};

/// True when the triangle's cross product is exactly zero (a point or a segment).
bool isDegenerate(const Triangle& triangle);

/**
 * The pose of doc/contract.md section 7's `model_pose`: translation (x, y, z) [m] and fixed-axis roll,
 * pitch, yaw [rad] (R = Rz(yaw) * Ry(pitch) * Rx(roll), the ROS/tf convention).
 */
Eigen::Affine3d poseFromXYZRPY(double x, double y, double z, double roll, double pitch, double yaw);

}  // namespace map_builder::core