#pragma once

// Private to src/loaders: the SDF files of one load as sdformat will read them. Gazebo 11 reads
// SDF with TinyXML and checks no value ranges; sdformat 12 reads with tinyxml2 and refuses a
// whole world for a negative friction coefficient in one included model. Files that need it are
// read from repaired copies in a temporary folder: every edit keeps the line numbers, and each
// <include> on the way to a copy is pointed at the copy, so sdformat reads the copies whatever
// folder its own lookup would take. Every <include> is resolved here through GazeboPaths first:
// one Gazebo's folders do not hold is refused before sdformat could find it elsewhere (in the
// working directory).

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "loaders/gazebo/internal/gazebo_paths.h"
#include "loaders/gazebo/internal/xml_text.h"

namespace map_builder::core
{
namespace detail
{
/**
 * Deepest chain of <include>s (the world's own are level 1). sdformat holds a copy of its SDF
 * description for every level while it reads the next (about 11 MB each: 600 levels took 6.7 GB);
 * the AWS RoboMaker worlds nest 2 levels deep.
 */
constexpr std::size_t MAX_INCLUDE_DEPTH = 32;

/**
 * Most <include>s sdformat reads in one load, each counted as often as the file holding it is
 * included (so that a file including another twice, which includes another twice, ... counts
 * 2^n). Each costs sdformat a copy of its description, about 2.5 MB and 50 ms; includes the
 * loader places itself are not counted. The AWS hospital with three floors holds 541 includes,
 * 540 of them placed by the loader.
 */
constexpr std::size_t MAX_SDFORMAT_INCLUDES = 1024;

/// A value bound sdformat 12 checks (the spec's min / max) that a value broke.
struct ValueBound
{
  bool is_minimum = true;
  double limit = 0.0;
};

class SdfSourceFiles
{
public:
  /// `world` is the file the user gave; `paths` resolves <include> URIs as Gazebo does.
  SdfSourceFiles(const std::string& world, const GazeboPaths& paths);
  ~SdfSourceFiles();
  SdfSourceFiles(const SdfSourceFiles&) = delete;
  SdfSourceFiles& operator=(const SdfSourceFiles&) = delete;

  /**
   * Reads the world and every SDF file it includes (once each), resolving each <include><uri>
   * with GazeboPaths::resolve() (relative URIs next to the file naming them) and a model folder
   * to its SDF file by its model.config as sdformat does. Safe to call again.
   * @throws ModelLoadError naming the world: an <include> that cannot be resolved (the file
   *         naming it unless it is the world, the line and the folders searched; a model folder
   *         with sdformat's reason its model.config cannot be used), the files of an include
   *         cycle (sdformat would recurse without end) or of a chain over MAX_INCLUDE_DEPTH, a
   *         file beyond the XML bounds of xml_text.h (its line and element, never the value), an
   *         included URDF beyond urdfBoundFault()'s.
   */
  void readFiles();

  /**
   * readFiles(), then applies the TinyXML leniencies (xml_text.h) and the elements dropped so
   * far, writes the copies that need writing and returns the file sdformat is to load. Safe to
   * call again after dropElements().
   * @throws ModelLoadError as readFiles(), and when sdformat would read more than
   *         MAX_SDFORMAT_INCLUDES <include>s (naming the count and the file most of them come from).
   */
  std::string prepare();

  /**
   * Drops from the SDF file `file` (the user's path or its copy) the element `name` that starts
   * at `line`, and, when `bound` is given, every other element `name` in that file outside
   * `<geometry>` whose number breaks the same bound. Returns the number dropped (0 when the
   * element cannot be found or was dropped already).
   */
  std::size_t dropElements(const std::string& file, int line, const std::string& name,
                           const std::optional<ValueBound>& bound, bool (*droppable)(const std::string& path));

  /// The user's file for `path` when it is one of the copies, else `path`.
  std::string original(const std::string& path) const;
  /// `text` with every copy's path replaced by the user's file.
  std::string originalPaths(std::string text) const;
  /// Every copy written, copy path -> the user's file.
  std::map<std::string, std::string> copies() const;
  /// Number of SDF files read (the world and every file it includes).
  std::size_t fileCount() const { return files_.size(); }
  /// An <include> of the world file itself, in file order.
  struct WorldInclude
  {
    int element = -1;    ///< the <include> in scan(world())
    std::string target;  ///< the SDF file it resolves to, "" when none or not SDF (a URDF)
  };
  std::vector<WorldInclude> worldIncludes() const;
  /// The world file as the keys of text() and scan() name it (absolute, normalised).
  std::string world() const;
  /// The text and scan of a file read by prepare() (absolute, normalised path).
  const std::string& text(const std::string& path) const { return files_.at(path).text; }
  const XmlScan& scan(const std::string& path) const { return files_.at(path).scan; }
  /// True when sdformat would read `path` from a repaired copy, or `path` includes other files.
  bool needsMoreThanItself(const std::string& path) const;
  /**
   * <include>s of the world file (elements of scan(world())) sdformat is not to read: the next
   * prepare() replaces each in a copy of the world by its text here ("" or a stand-in element),
   * every line kept, for the caller to place the models they name itself.
   */
  void detach(const std::map<int, std::string>& includes) { detached_ = includes; }

  /// One line per file read with a TinyXML leniency: the file (not for the world itself), the lines and
  /// what was read as TinyXML reads it ("<file>: line 5: XML declaration after a comment, line 9: ...").
  std::vector<std::string> leniencyNotes() const;

private:
  struct Include
  {
    int element = -1;                        ///< the <include> element
    std::size_t uri_begin = 0, uri_end = 0;  ///< the <uri> element's content
    std::string target;                      ///< the SDF file it resolves to, "" when none or not SDF
  };
  struct SourceFile
  {
    std::string text;
    XmlScan scan;
    std::vector<Include> includes;
    std::set<int> dropped;  ///< element indices
    std::string copy;       ///< path of the copy, "" when sdformat reads the file itself
  };

  SourceFile& read(const std::string& path, std::vector<std::string>& stack);
  /// Throws when sdformat would read more than MAX_SDFORMAT_INCLUDES <include>s (see prepare()).
  void checkIncludeCount() const;
  /// Whether sdformat reads the world's <include> element `element` (not detached, nor inside a detached element).
  bool readBySdformat(const std::string& path, const Include& include) const;
  bool needsCopy(const std::string& path, std::map<std::string, bool>& memo) const;
  void writeCopy(const std::string& path, std::map<std::string, bool>& memo);
  std::string copyPath(const std::string& path);
  /// How the user knows `source`: the world as they gave it, every other file by its full path.
  std::string shown(const std::string& source) const;

  const std::string world_;
  const GazeboPaths& paths_;
  std::map<std::string, SourceFile> files_;
  std::map<int, std::string> detached_;  ///< <include>s of the world replaced, and their replacements
  std::string temp_dir_;
};

}  // namespace detail
}  // namespace map_builder::core
