#pragma once

// Private to src/loaders (and its tests): the URDF back end of loadModel() and the xacro expansion.

#include <string>

#include "map_builder/loaders/model_loader.h"

namespace map_builder::core
{
namespace detail
{
/**
 * The URDF back end of loadModel(): reads `path` (a `.urdf`, or a `.xacro` expanded by
 * expandXacro()) with urdfdom and fills `model.mesh`, `model.format` and
 * `model.excluded_models`, in the URDF's root-link frame (before the user's placement).
 * Every link is placed at its joints' zero position (the chain of joint origins from the root,
 * as robot_state_publisher publishes a URDF before any joint state), and each of its collision
 * (or, with `options.geometry_source`, visual) elements at its origin in the link. Shapes are the
 * SDF loader's (box, cylinder about z, sphere, same tessellation); a mesh filename resolves as an
 * SDF mesh URI (package:// through ROS_PACKAGE_PATH first, relative names against the URDF's
 * folder) and loads through loadModel(), scaled by its `scale`. `options.exclude_models`
 * matches the robot name and each link's name and `robot::link`; an excluded link takes the
 * links below it with it.
 * @throws ModelLoadError through modelLoadError(path, ...): urdfdom's reason for a URDF it cannot
 *         read, an unresolved mesh, a mesh that cannot be loaded, no geometry left.
 */
void loadUrdf(const std::string& path, const ModelLoadOptions& options, LoadedModel& model);

/**
 * The URDF text of a xacro file, as the `xacro` command found on PATH writes it to stdout (run
 * with the file's folder as working directory, the environment passed on, at most
 * XACRO_TIMEOUT_SECONDS).
 * @throws ModelLoadError naming the file: no `xacro` on PATH (naming the command and PATH), xacro
 *         failing (its exit status and last lines of stderr), no output, a time-out.
 */
std::string expandXacro(const std::string& path);

/// How long expandXacro() waits for xacro before it kills it.
constexpr int XACRO_TIMEOUT_SECONDS = 120;

}  // namespace detail
}  // namespace map_builder::core
