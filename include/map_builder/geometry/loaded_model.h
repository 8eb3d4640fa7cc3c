#pragma once

// A loaded model as the map building sees it: world-space triangles, infinite planes and what the
// user is told about the load. The loaders (library map_builder_loaders) fill it; everything after
// them (fitting, building, the CLI's reports) reads it without depending on any parser.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <string>
#include <vector>

#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/triangle_mesh.h"

namespace map_builder::core
{
/**
 * An infinite plane {p : normal . (p - point) = 0} in the map frame: an SDF <plane> collision,
 * which is infinite in Gazebo's physics. It stays a plane until a grid is known; meshForGrid()
 * turns it into the polygon that lies inside that grid's bounds plus one cell.
 */
struct InfinitePlane
{
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    ///< a point of the plane [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit normal
  std::string source;                                 ///< e.g. "model 'ground_plane' link 'link' collision 'collision'"
};

/// One stage of loading a model and its time, for the load log (node and CLI).
struct LoadStage
{
  std::string name;      ///< "parse" (reading the files), "meshes" (mesh files of an SDF world), "triangles"
  double seconds = 0.0;  ///< wall-clock time of the stage [s]
  std::string detail;    ///< what it handled, e.g. "sdformat 12.3.0, 92 SDF files", "14 mesh files"
};

/// A loaded model: the world-space triangles and what the user is told about them.
struct LoadedModel
{
  TriangleMesh mesh;
  /// Infinite planes (SDF <plane> collisions), map frame; use meshForGrid() to voxelise them.
  std::vector<InfinitePlane> planes;
  std::string path;    ///< the file that was read (as given, after package:// resolution)
  std::string name;    ///< the file's stem, e.g. "EnvSampleWithBumpAndObstacle"; the archive's model name
  std::string format;  ///< "VRML97 (Coin3D)", "assimp: <importer>" or "SDF <version> (sdformat ...)"
  std::size_t degenerate_triangles = 0;  ///< zero-area triangles, kept (they still touch cells)
  /// Scoped names of the SDF models left out by `exclude_models`, in file order.
  std::vector<std::string> excluded_models;
  /// Things the user should be told but that do not stop the load (e.g. an exclude pattern that
  /// matches no model); the ROS layer logs each as a warning.
  std::vector<std::string> warnings;
  /// Where the load spent its time, stage by stage (a scene sums its entries' stages of the same name).
  std::vector<LoadStage> stages;
  double load_seconds = 0.0;  ///< the whole load [s]

  /// One line: file, format, triangle count, degenerate count, planes, excluded models, bounding box.
  std::string summary() const;
  /// One line: "loaded in 5.21 s: parse 4.80 s (sdformat 12.3.0, 92 SDF files), meshes 0.35 s (14 mesh files), ...".
  std::string timingSummary() const;
};

/**
 * The part of `plane` inside `box` (closed), as a fan of triangles over the convex polygon
 * plane ∩ box; empty when they do not meet. Vertices are solved from the plane equation along the
 * normal's largest axis, so an axis-aligned plane comes out exactly at its offset (a ground plane
 * at z = 0 has every vertex at z = 0).
 */
TriangleMesh clipPlane(const InfinitePlane& plane, const Eigen::AlignedBox3d& box);

/**
 * The triangles to voxelise for `spec`: the model's mesh plus every infinite plane clipped to the
 * grid's bounds grown by one cell on every side, [gridMin - g, gridMax + g] (so the boundary
 * cells are wholly covered and nothing depends on how the plane ends). Without planes this is
 * `model.mesh` itself (no copy); otherwise the combined mesh is built in `storage` and returned.
 * Call it with the requested grid before buildMaps(); the spec must be valid.
 */
const TriangleMesh& meshForGrid(const LoadedModel& model, const GridSpec& spec, TriangleMesh& storage);

}  // namespace map_builder::core
