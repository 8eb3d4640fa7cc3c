#pragma once

#include "map_builder/core/triangle_mesh.h"

#include <cstddef>
#include <string>

namespace map_builder
{
/// How a model file is placed in the map frame (SPEC section 7).
struct ModelPlacement
{
  /// x y z roll pitch yaw [m, rad] of the model in the map frame.
  double pose[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  /// Uniform scale applied before the pose (0.001 for a millimetre STL). Must be finite and > 0.
  double scale = 1.0;
};

/// A loaded model: the world-space triangles and what the user is told about them.
struct LoadedModel
{
  TriangleMesh mesh;
  std::string path;        ///< the file that was read (as given, after package:// resolution)
  std::string name;        ///< the file's stem, e.g. "EnvSampleWithBumpAndObstacle"
  std::string format;      ///< "VRML97 (Coin3D)" or "assimp: <importer>"
  std::size_t degenerate_triangles = 0;  ///< zero-area triangles, kept (they still touch cells)

  /// One line: file, format, triangle count, degenerate count, bounding box.
  std::string summary() const;
};

/**
 * Loads a VRML97 file (`.wrl`, `.vrml`, optionally gzipped) through Coin3D — PROTO, EXTERNPROTO
 * where resolvable, Inline with URLs relative to the including file, DEF/USE, nested Transforms,
 * IndexedFaceSet and the Box/Cylinder/Sphere/Cone/ElevationGrid/Extrusion primitives — or any
 * other format through assimp (its root transform applied so Z stays up, units in metres).
 * `placement` is applied last: scale, then pose.
 *
 * @param path an existing file path (the ROS layer resolves package:// before calling).
 * @throws ModelLoadError naming the file and the reason: missing, a directory, empty,
 *         unreadable or unparsable, no triangles, or a non-finite / absurdly large coordinate.
 */
LoadedModel loadModel(const std::string& path, const ModelPlacement& placement = ModelPlacement());

/// The stem of a path ("a/b/EnvSample.wrl" -> "EnvSample").
std::string modelNameFromPath(const std::string& path);

}  // namespace map_builder
