#pragma once

// Private to src/loaders: what every loader shares (loaders_internal.cpp), and the two format back
// ends behind loadModel(). Each returns the model's triangles in file coordinates (metres, Z up)
// before the user's placement is applied, and throws ModelLoadError through modelLoadError() for
// anything it cannot read.

#include <exception>
#include <new>
#include <string>
#include <vector>

#include "map_builder/geometry/triangle_mesh.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/text.h"

struct aiMesh;

namespace map_builder::core
{
namespace detail
{
/// How the loaders' messages name things and print numbers: 'name' (clipped(): a file's name
/// may be a megabyte long), and 9 significant digits.
inline std::string quoted(const std::string& text)
{
  return "'" + clipped(text) + "'";
}
std::string number(double value);

/// Longest reason modelLoadError() passes on whole: beyond it, a message built of many parts
/// (each within its own bound) is cut, saying so.
constexpr std::size_t MAX_REASON_BYTES = 16384;

/// The error every loader throws: `Cannot load model "<path>": <reason>`.
ModelLoadError modelLoadError(const std::string& path, const std::string& reason);

/// An exception as a message says it: "std::logic_error: <what, clippedMessage()>".
std::string describeException(const std::exception& error);

/**
 * Runs `load`, the back end reading `path` with `library` (e.g. "sdformat 12"), so that nothing
 * but ModelLoadError leaves it: another core error keeps its message, std::bad_alloc becomes
 * "out of memory while <library> read it", any other exception (sdformat 12 throws
 * std::logic_error on some input it does not check, the standard library std::out_of_range, ...)
 * "<library> stopped with <type>: <what>"; each naming `path`.
 */
template <typename Load>
void atLoaderBoundary(const std::string& path, const std::string& library, const Load& load)
{
  try
  {
    load();
  }
  catch (const ModelLoadError&)
  {
    throw;
  }
  catch (const MapBuilderError& error)
  {
    throw modelLoadError(path, error.what());
  }
  catch (const std::bad_alloc&)
  {
    throw modelLoadError(path, "out of memory while " + library + " read it (std::bad_alloc)");
  }
  catch (const std::exception& error)
  {
    throw modelLoadError(path, library + " stopped with " + describeException(error));
  }
  catch (...)
  {
    throw modelLoadError(path, library + " stopped with an exception of unknown type");
  }
}

/**
 * Why `path` is not a file a parser may open ("" when it is a regular file): checked by type,
 * before anything opens it, since opening a FIFO blocks until a writer comes and a device may
 * never end. Symbolic links are followed.
 */
std::string notARegularFile(const std::string& path);

/// Throws modelLoadError(path, notARegularFile(path)) unless `path` is a regular file.
void requireRegularFile(const std::string& path);

/**
 * The reason given for a std::bad_alloc during a load: the file is named by the message it goes
 * into (modelLoadError()), so this says what ran out and the likely cause.
 */
std::string outOfMemory();

/// A fault at one element of a file: throws modelLoadError(path, "<where>: <reason>").
[[noreturn]] void failAt(const std::string& path, const std::string& where, const std::string& reason);

/**
 * ModelLoadOptions::exclude_models as every loader applies it: a model (or link) is left out when a
 * pattern matches its own name or its scoped name (fnmatch, shell wildcards). Remembers which patterns
 * matched, so that the ones that never did are reported.
 */
class ExcludePatterns
{
public:
  explicit ExcludePatterns(const std::vector<std::string>& patterns);

  /// Whether a pattern matches `name` or `scoped`; every pattern that does is marked used.
  bool matches(const std::string& name, const std::string& scoped);

  /// Appends "<path>: exclude_models pattern '<pattern>' <tail>" to `model.warnings` for each pattern never matched.
  void warnUnused(const std::string& path, const std::string& tail, LoadedModel& model) const;

private:
  std::vector<std::string> patterns_;
  std::vector<bool> used_;
};

/**
 * A fault Gazebo 11 tolerates in a world (it logs an error and simulates the rest: a mesh it
 * cannot find or read, an sdformat 12 check it does not make, see sdf_tolerance.h): appended to
 * `model.warnings` as "<path>: <what>" (with " (tolerated: <why>)" when `why` is given), or, with
 * `options.strict_world`, thrown as the load error. Every tolerated fault of every loader goes
 * through here, so that they are listed, counted and refused alike.
 * @throws ModelLoadError through modelLoadError(path, ...) when `options.strict_world`.
 */
void tolerateFault(const std::string& path, const std::string& what, const ModelLoadOptions& options,
                   LoadedModel& model, const std::string& why = "");

/// The value of the environment variable `name`, "" when it is not set.
std::string environmentVariable(const char* name);

/// Appends `item` to `list` unless it is empty or already there.
void addUnique(std::vector<std::string>& list, const std::string& item);

/// VRML97 through Coin3D. `format` receives a description such as "VRML97 (Coin3D)".
TriangleMesh loadVrml(const std::string& path, std::string& format);

/// Any format assimp reads. `format` receives "assimp: <importer name>".
TriangleMesh loadWithAssimp(const std::string& path, std::string& format);

/// One part of a mesh file (see MeshParts) and the names it answers to.
struct MeshPart
{
  std::vector<std::string> names;
  TriangleMesh triangles;
};

/// A mesh file's triangles in map axes (readMeshScene() in assimp_loader.cpp), by parts.
struct MeshParts
{
  std::string format;  ///< "assimp: <importer name>"
  /**
   * COLLADA: one part per primitive group, named as Gazebo's ColladaLoader names submeshes, in
   * its loading order. Other formats: one part per assimp mesh, named after it and its nodes.
   */
  std::vector<MeshPart> parts;
  /// COLLADA: a <submesh> is the first part of its name, as Gazebo's Mesh::GetSubMesh(); else every part of it.
  bool first_match_only = false;

  /// Every part, in order.
  TriangleMesh all() const;
  /**
   * The SDF <submesh> `name` of the file `path`; with `center` moved so that its bounding box is
   * centred on the origin (Gazebo's SubMesh::Center()).
   * @throws ModelLoadError naming `path` when no part of that name has triangles (listing the names).
   */
  TriangleMesh submesh(const std::string& path, const std::string& name, bool center) const;
};

/// Reads a mesh file through assimp. @throws ModelLoadError naming the file and assimp's reason.
MeshParts loadMeshParts(const std::string& path);

/// Appends the triangles of one assimp mesh, moved by `world`; points and lines are skipped.
void appendAssimpMesh(const aiMesh& part, const Eigen::Affine3d& world, TriangleMesh& mesh);

}  // namespace detail
}  // namespace map_builder::core