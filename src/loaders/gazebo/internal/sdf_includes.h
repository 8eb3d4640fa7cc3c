#pragma once

// Private to src/loaders: world-level <include>s the loader places itself. sdformat 12 reads each
// <include> into a fresh copy of the whole SDF description (parser.cc clones its template root for
// every one: about 20 ms, and as long again to free it), so a world of 89 includes of 64 models
// spends most of its load copying descriptions. An <include> that only says "this model file,
// named N, at pose P" is read instead once per file, on its own, through loadSdfRoot() (shared
// descriptions), and its model placed by the loader at P. Anything whose meaning needs the world
// (a frame reference, placement_frame, merge, a name another element uses or shares), anything
// sdformat reports about the file, and anything the rules below do not prove the same, is left to
// sdformat inside the world, as before.

#include <cstddef>
#include <ignition/math/Pose3.hh>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "loaders/gazebo/internal/gazebo_paths.h"
#include "loaders/gazebo/internal/sdf_parsing.h"
#include "loaders/gazebo/internal/sdf_source_files.h"

namespace map_builder::core
{
namespace detail
{
/// A world-level model that only wraps an included one (as the AWS RoboMaker worlds write every model).
struct Wrapper
{
  std::string name;
  ignition::math::Pose3d pose;  ///< relative to the world (zero without a <pose>)
};

/// An <include> whose model the loader places.
struct DetachedInclude
{
  std::string file;  ///< the model file
  std::string name;  ///< the model's name in the world: the include's <name>, else the file's
  /// The include's <pose> (relative to the world); without one, the file's own model pose counts.
  std::optional<ignition::math::Pose3d> pose;
  std::shared_ptr<const ParsedSdf> parsed;  ///< the model file, parsed on its own, with no error
  /// The model around the include, placed by the loader too; the include is then its only model.
  std::optional<Wrapper> wrapper;
};

struct DetachedIncludes
{
  std::vector<DetachedInclude> includes;
  /// The models of one parent in file order: -1 for the next model sdformat read, i >= 0 for includes[i].
  struct Group
  {
    std::vector<int> order;
    std::size_t sdformat_models = 0;  ///< number of -1 entries
  };
  /// By the parent's scoped name: "" the world, "a" or "a::b" a model. A parent without a group
  /// holds only models sdformat read.
  std::map<std::string, Group> groups;
  std::size_t world_includes = 0;  ///< <include>s of the world file, placed or not
};

/**
 * Model files parsed on their own: each once per load, and with `keep` also across loads in this
 * process (while the file's text and the search folders are the same), for batches of worlds
 * that share their models. Used under sdformatMutex().
 */
class ParsedModelFiles
{
public:
  explicit ParsedModelFiles(bool keep) : keep_(keep) {}

  /// `file` parsed on its own (its text as read now is `text`); null when sdformat reported
  /// anything about it, or it holds no single model: then sdformat is to read it in the world.
  std::shared_ptr<const ParsedSdf> get(const std::string& file, const std::string& text, const GazeboPaths& paths);

private:
  bool keep_;
  std::string folders_key_;  ///< foldersKey() of the load's search folders, once a file is kept
  std::map<std::string, std::shared_ptr<const ParsedSdf>> parsed_;
};

/**
 * Chooses the <include>s of the world file (read by prepare()) whose models the loader can place
 * itself, parses their files through `files`, records them in `detached` and returns their
 * elements with the text that replaces each (for SdfSourceFiles::detach()). An <include> is
 * placed by the loader when all hold:
 * - it is a child of the world or of a <model> whose scoped name no other model of the file has
 *   (not inside a <state>);
 * - it has no attributes (no merge) and only <uri>, <name>, <pose> without attributes, <static>
 *   and <plugin> children (static and plugins change no geometry);
 * - its file is an SDF file of one <model> (attributes name and canonical_link only, a <pose>
 *   without attributes), that includes nothing and needs no repaired copy, and that sdformat
 *   parses on its own with no error;
 * - its <pose> is six numbers (read by sdformat's own pose parameter);
 * - the model's name is no sibling's, and nothing else in the world file names it (outside its
 *   <include> and the <state>s, which the loader applies by name).
 * A <model> that is not static and is left with no link and no model gets an empty stand-in link
 * in the include's place, so that sdformat still takes it as valid (its frame and pose do not
 * depend on the link). A world-level <model> that holds nothing but such an include, a <static>
 * and a plain <pose> (and whose name passes the same checks) is placed by the loader as well.
 */
std::map<int, std::string> detachIncludes(const SdfSourceFiles& sources, const GazeboPaths& paths,
                                          ParsedModelFiles& files, DetachedIncludes& detached);

/// Frees the model files kept across loads (ModelLoadOptions::keep_parsed_model_files).
void releaseKeptModelFiles();

}  // namespace detail
}  // namespace map_builder::core
