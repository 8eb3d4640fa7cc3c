#pragma once

// Private to src/loaders (and its tests): the SDF back end of loadModel() and the tessellation of
// SDF's analytic shapes. Shapes are built in their own frame (SDF conventions: centred on the
// origin, round shapes about the z axis) with vertices on the true surface (inscribed).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "map_builder/geometry/triangle_mesh.h"
#include "map_builder/loaders/model_loader.h"

namespace map_builder::core
{
namespace detail
{
/// Segments around every round SDF shape (cylinder, sphere, capsule, ellipsoid): a vertex every
/// 360/32 = 11.25 deg starting on the +x axis; the chord's radial error is r (1 - cos 5.625 deg) = 0.48 % r.
constexpr int ROUND_SEGMENTS = 32;
/// Latitude bands of a sphere or ellipsoid, pole to pole (180/16 = 11.25 deg each).
constexpr int SPHERE_STACKS = 16;
/// Latitude bands of each capsule half-sphere, pole to equator (90/8 = 11.25 deg each).
constexpr int CAPSULE_CAP_STACKS = 8;

/// Box of `size` centred on the origin: 12 triangles.
TriangleMesh boxTriangles(const Eigen::Vector3d& size);

/**
 * Cylinder of `radius` about z, z in [-length/2, length/2]: a ROUND_SEGMENTS-sided prism whose
 * vertex k lies at angle 2 pi k / ROUND_SEGMENTS from +x. 2 * 32 side + 2 * 30 cap = 124 triangles.
 */
TriangleMesh cylinderTriangles(double radius, double length);

/**
 * Ellipsoid with semi-axes `radii` (a sphere when all are equal): a UV sphere with poles on z,
 * SPHERE_STACKS bands and ROUND_SEGMENTS slices, vertex (rx sin t cos p, ry sin t sin p, rz cos t)
 * at t = pi i / 16, p = 2 pi j / 32. 2 * 32 pole + 2 * 32 * 14 band = 960 triangles.
 */
TriangleMesh ellipsoidTriangles(const Eigen::Vector3d& radii);

/**
 * Capsule: a cylinder of `radius` about z between z = -length/2 and length/2 closed by two
 * half-spheres of CAPSULE_CAP_STACKS bands each, ROUND_SEGMENTS slices as the cylinder.
 * 2 * (32 + 2 * 32 * 7) + 2 * 32 = 1024 triangles.
 */
TriangleMesh capsuleTriangles(double radius, double length);

/**
 * Extruded polylines (SDF <polyline>, as Gazebo builds them): every polygon's edges give side
 * walls from z = 0 to z = `height`; the bottom and top caps cover the region inside an odd number
 * of polygons (so a polygon inside another is a hole), cut into trapezoids between the vertices'
 * x coordinates. A closing point equal to the first is dropped; polygons need 3 points.
 */
TriangleMesh polylineTriangles(const std::vector<std::vector<Eigen::Vector2d>>& polygons, double height);

/**
 * The SDF back end of loadModel(): reads `path` (a world, or a file with one top-level model) and
 * fills `model.mesh`, `model.planes`, `model.format`, `model.excluded_models` and
 * `model.warnings`, in the file's world frame (before the user's placement).
 * @throws ModelLoadError through modelLoadError(path, ...).
 */
void loadSdf(const std::string& path, const ModelLoadOptions& options, LoadedModel& model);

/// GazeboPaths(world_dir).resolve(uri, file_dir, searched): see gazebo_paths.h for the search order.
std::string resolveSdfUri(const std::string& uri, const std::string& file_dir, const std::string& world_dir,
                          std::string& searched);

}  // namespace detail
}  // namespace map_builder::core
