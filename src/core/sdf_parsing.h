#pragma once

// Private to src/core: running sdformat on an SDF file. sdformat's console and the
// console_bridge it logs through are process-wide, so callers hold sdformatMutex() for the whole
// load (parsing and reading the DOM).

#include "gazebo_paths.h"

#include <sdf/sdf.hh>

#include <mutex>
#include <string>

namespace map_builder::core
{
namespace detail
{
/// The lock every SDF load holds.
std::mutex& sdformatMutex();

/// The first few errors as "file line N: message; ...; and K more".
std::string describeErrors(const sdf::Errors& errors);

/**
 * Parses `path` into `root`, resolving <include> URIs through `paths` (Gazebo's folders, never
 * the working directory). @throws ModelLoadError naming the file: an <include> of the world that
 * cannot be resolved (with the folders searched), malformed XML (with tinyxml2's reason and line),
 * an SDF value sdformat cannot read, or any other sdformat error.
 */
void parseSdfFile(const std::string& path, const GazeboPaths& paths, sdf::Root& root);

}  // namespace detail
}  // namespace map_builder::core
