#pragma once

#include "map_builder/core/triangle_mesh.h"

#include <cstddef>
#include <string>

namespace map_builder::core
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
 * Loads a VRML97 file (`.wrl`, `.vrml`, `.wrz`, `.wrl.gz`, or any file starting with `#VRML`)
 * through Coin3D — PROTO, EXTERNPROTO where resolvable, Inline with URLs relative to the including
 * file, DEF/USE, nested Transforms (center, scale, scaleOrientation), IndexedFaceSet and the
 * Box/Cylinder/Sphere/Cone/ElevationGrid/Extrusion primitives — or any other format through
 * assimp, with every node transform applied (the root's too, which carries COLLADA's `<unit>`).
 *
 * Conventions: metres, Z up. COLLADA and glTF, which assimp delivers Y-up, are turned Z-up by
 * (x, y, z) -> (x, -z, y), so a Z_UP COLLADA comes out as written and a Y_UP one stands on z;
 * OBJ, STL, PLY and the like are taken as written. Round VRML primitives are tessellated at a
 * fixed complexity: a Cylinder is a 20-sided prism (76 triangles), a Cone a 20-sided pyramid
 * (38), a Sphere 15 x 15 (390). Zero-area triangles are kept; points and lines are ignored.
 * `placement` is applied last: scale, then pose. Coin3D is used under a process-wide lock, so
 * concurrent calls are safe (VRML loads run one at a time).
 *
 * @param path an existing file path (the ROS layer resolves package:// before calling).
 * @throws ModelLoadError naming the file and the reason: missing, a directory, empty,
 *         unreadable or unparsable (with the parser's own message and line), an Inline that
 *         cannot be read, no triangles, an invalid `placement` (scale not finite and > 0, pose
 *         not finite), or after placement a non-finite coordinate or one beyond +-1e9 m.
 */
LoadedModel loadModel(const std::string& path, const ModelPlacement& placement = ModelPlacement());

/// The stem of a path, a trailing ".gz" dropped first ("a/b/EnvSample.wrl" and "EnvSample.wrl.gz" -> "EnvSample").
std::string modelNameFromPath(const std::string& path);

}  // namespace map_builder::core