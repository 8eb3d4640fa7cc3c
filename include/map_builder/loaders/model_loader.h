#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "map_builder/geometry/loaded_model.h"

namespace map_builder::core
{
/// How a model file is placed in the map frame (doc/contract.md section 7).
struct ModelPlacement
{
  /// x y z roll pitch yaw [m, rad] of the model in the map frame.
  double pose[6] = { 0.0, 0.0, 0.0, 0.0, 0.0, 0.0 };
  /// Uniform scale applied before the pose (0.001 for a millimetre STL). Must be finite and > 0.
  double scale = 1.0;
};

/// Which geometry of an SDF world is mapped (parameter `geometry_source`).
enum class GeometrySource
{
  COLLISION,  ///< every link's <collision> elements (default: what the robot bumps into)
  VISUAL,     ///< every link's <visual> elements
};

/// "collision" or "visual".
std::string toString(GeometrySource source);

/// Parses "collision" or "visual". @throws ParameterError naming `geometry_source` and the value.
GeometrySource parseGeometrySource(const std::string& text);

/// Options that select what an SDF world contributes. VRML and mesh files ignore them.
struct ModelLoadOptions
{
  /**
   * Models left out of the map (parameter `exclude_models`): model names or fnmatch(3) glob
   * patterns (`*`, `?`, `[...]`), each matched against a model's own name and against its scoped
   * name `outer::inner`. An excluded model takes its nested models with it.
   */
  std::vector<std::string> exclude_models;
  GeometrySource geometry_source = GeometrySource::COLLISION;
  /**
   * Parameter `strict_world`: refuse a world with a fault Gazebo 11 tolerates (a mesh it cannot
   * find or read, an sdformat error that concerns no geometry) instead of mapping it without what
   * the fault concerns, with a warning, as Gazebo simulates it.
   */
  bool strict_world = false;
  /**
   * Keep the model files of a world's <include>s parsed for later loads in this process (as long
   * as a file's text and the model search folders stay the same), so that a batch of worlds
   * sharing their models parses each once. Off by default: a node loads one world and should
   * not hold its parse; releaseKeptModelFiles() frees what was kept.
   */
  bool keep_parsed_model_files = false;
  /**
   * Let sdformat read every <include> inside the world, as Root::Load() does. By default the
   * loader reads each model file an <include> names once, on its own, and places its model
   * itself wherever that is provably what sdformat would do (doc/gazebo_worlds.md, "How a world
   * is read"); the result is the same, many times faster. This is the reference the tests and
   * the bench compare that with.
   */
  bool read_includes_in_world = false;
};

/// Frees the model files kept by loads with ModelLoadOptions::keep_parsed_model_files.
void releaseKeptModelFiles();

/**
 * Loads one model file into map-frame triangles.
 *
 * - VRML97 (`.wrl`, `.vrml`, `.wrz`, `.wrl.gz`, or any file starting with `#VRML`) through
 *   Coin3D — PROTO, EXTERNPROTO where resolvable, Inline with URLs relative to the including
 *   file, DEF/USE, nested Transforms (center, scale, scaleOrientation), IndexedFaceSet and the
 *   Box/Cylinder/Sphere/Cone/ElevationGrid/Extrusion primitives.
 * - Gazebo SDF (`.world`, `.sdf`; SDF 1.4 and later through sdformat) as described in
 *   sdf_loader.cpp and doc/gazebo_worlds.md: every model's collision (or, with
 *   `options.geometry_source`, visual) geometry placed by the world, model, nested-model, link and
 *   geometry poses; `options.exclude_models` drops models; <plane> collisions become `planes`.
 * - URDF (`.urdf`, and `.xacro` expanded by the `xacro` command on PATH) through urdfdom, as
 *   described in urdf_loader.h and doc/urdf.md: every link at its joints' zero position, its
 *   collision (or visual) elements; package:// meshes through ROS_PACKAGE_PATH;
 *   `options.exclude_models` matches the robot and its links.
 * - Any other format through assimp, with every node transform applied (the root's too, which
 *   carries COLLADA's `<unit>`).
 *
 * Conventions (doc/contract.md section 8): metres, Z up, as the ROS tools load each format. COLLADA
 * (`.dae`, `.zae`): the vertices as written through the node transforms, scaled by `<unit meter>`,
 * `<up_axis>` ignored, as Gazebo's ColladaLoader, rviz and MoveIt load it. glTF (`.gltf`, `.glb`),
 * Y-up by its specification, is turned Z-up by (x, y, z) -> (x, -z, y). OBJ, STL, PLY and the
 * like are taken as written. The same rule holds for meshes inside SDF worlds and their
 * `<submesh>`es (COLLADA submeshes named as Gazebo's ColladaLoader names them). Round VRML
 * primitives are tessellated at a fixed complexity: a Cylinder is a 20-sided prism (76
 * triangles), a Cone a 20-sided pyramid (38), a Sphere 15 x 15 (390). Zero-area triangles are
 * kept; points and lines are ignored.
 * `placement` is applied last: scale, then pose (to the planes as well). Coin3D and sdformat are
 * used under process-wide locks, so concurrent calls are safe.
 *
 * @param path an existing file path (the ROS layer resolves package:// before calling).
 * @throws ModelLoadError naming the file and the reason: missing, a directory, empty,
 *         unreadable or unparsable (with the parser's own message and line), an Inline that
 *         cannot be read, no geometry (no triangles and no planes), an invalid `placement` (scale
 *         not finite and > 0, pose not finite), or after placement a non-finite coordinate or one
 *         beyond +-1e9 m; for SDF also an unresolved URI, an unknown or unsupported geometry
 *         (naming the model), or no geometry left after `exclude_models`. Whatever a parser
 *         library throws leaves as a ModelLoadError naming `path` too (std::bad_alloc as "ran out
 *         of memory while loading it").
 */
LoadedModel loadModel(const std::string& path, const ModelPlacement& placement = ModelPlacement(),
                      const ModelLoadOptions& options = ModelLoadOptions());

/**
 * The file a `map_model` or `map_models` name means: the name itself when it exists; otherwise,
 * for a relative name, the first Gazebo resource folder that holds it, as gzserver finds the world
 * it is given (`worlds/empty.world`): /usr/share/gazebo*, GAZEBO_RESOURCE_PATH and the
 * `gazebo_media_path` exports of the packages on ROS_PACKAGE_PATH, each also with the suffixes
 * `models`, `media/models` and `Media/models`. A name found nowhere is returned unchanged
 * (loadModel() then says it does not exist).
 */
std::string resolveModelFileName(const std::string& name);

/// True for the file names loadModel() reads as SDF: `.world` and `.sdf` (any case).
bool isSdfFile(const std::string& path);

/// True for the file names loadModel() reads as URDF: `.urdf` and `.xacro` (`.urdf.xacro`), any case.
bool isUrdfFile(const std::string& path);

/// The stem of a path, a trailing ".gz" dropped first ("a/b/EnvSample.wrl" and "EnvSample.wrl.gz" -> "EnvSample"),
/// and ".urdf.xacro" as one extension ("cell.urdf.xacro" -> "cell").
std::string modelNameFromPath(const std::string& path);

}  // namespace map_builder::core
