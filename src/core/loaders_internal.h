#pragma once

// Private to src/core: the two format back ends behind loadModel(). Each returns the model's
// triangles in file coordinates (metres, Z up) before the user's placement is applied, and throws
// ModelLoadError through modelLoadError() for anything it cannot read.

#include "map_builder/core/errors.h"
#include "map_builder/core/model_loader.h"
#include "map_builder/core/triangle_mesh.h"

#include <string>

struct aiMesh;

namespace map_builder::core
{
namespace detail
{
/// The error every loader throws: `Cannot load model "<path>": <reason>`.
ModelLoadError modelLoadError(const std::string& path, const std::string& reason);

/**
 * A fault Gazebo 11 tolerates in a world (it logs an error and simulates the rest, e.g. a mesh it
 * cannot find or read): appended to `model.warnings` as "<path>: <what>", or, with
 * `options.strict_world`, thrown as the load error.
 * @throws ModelLoadError through modelLoadError(path, ...) when `options.strict_world`.
 */
void tolerateFault(const std::string& path, const std::string& what, const ModelLoadOptions& options,
                   LoadedModel& model);

/// VRML97 through Coin3D. `format` receives a description such as "VRML97 (Coin3D)".
TriangleMesh loadVrml(const std::string& path, std::string& format);

/// Any format assimp reads. `format` receives "assimp: <importer name>".
TriangleMesh loadWithAssimp(const std::string& path, std::string& format);

/**
 * The triangles of a mesh file's part `name` (an SDF <submesh>), in the same frame as
 * loadWithAssimp(); with `center` moved so that their bounding box is centred on the origin.
 * @throws ModelLoadError when the file cannot be read or has no part of that name (listing the names).
 */
TriangleMesh loadAssimpSubmesh(const std::string& path, const std::string& name, bool center);

/// Appends the triangles of one assimp mesh, moved by `world`; points and lines are skipped.
void appendAssimpMesh(const aiMesh& part, const Eigen::Affine3d& world, TriangleMesh& mesh);

}  // namespace detail
}  // namespace map_builder::core