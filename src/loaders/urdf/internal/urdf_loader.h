#pragma once

// Private to src/loaders (and its tests): the URDF back end of loadModel() and the xacro expansion.

#include <cstddef>
#include <cstdint>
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
 * The link tree is walked without recursion, so a chain of any length loads.
 * @throws ModelLoadError through modelLoadError(path, ...): a file (or xacro's output) beyond
 *         the XML bounds (xml_text.h: its line and element, never the value), urdfdom's reason
 *         for a URDF it cannot read, an unresolved mesh, a mesh that cannot be loaded, no
 *         geometry left.
 */
void loadUrdf(const std::string& path, const ModelLoadOptions& options, LoadedModel& model);

/**
 * Deepest link tree of a URDF (a root link alone is 1 level deep). urdfdom frees a robot's links
 * recursively, one call per level (a chain of 240 000 links overflowed an 8 MB stack, 20 000
 * needed between 1 and 2 MB), also when it refuses a robot it has half built; robots are tens of
 * levels deep.
 */
constexpr std::size_t MAX_URDF_TREE_DEPTH = 10000;

/**
 * Most links of a URDF that sdformat converts, for an SDF <include> naming it. sdformat's
 * converter builds an SDF link and joint per link, about 1.7 MB each (2000 links took 3.4 GB and
 * 40 s), and recurses once per level of the link tree (20 000 levels overflow the stack);
 * loadUrdf() reads any number.
 */
constexpr std::size_t MAX_SDFORMAT_URDF_LINKS = 1000;

/**
 * Why the URDF `text` (the first bytes of a file of `file_bytes` bytes) is not handed to a URDF
 * parser: beyond the XML bounds of xml_text.h (TinyXML, which urdfdom and sdformat's converter
 * read with, recurses per nesting level without a bound), a link tree deeper than
 * MAX_URDF_TREE_DEPTH (naming its root and deepest link), or more than `max_links` links; ""
 * when it is within them.
 */
std::string urdfBoundFault(const std::string& text, std::uintmax_t file_bytes, std::size_t max_links = SIZE_MAX);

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
