#pragma once

// Private to src/loaders: running sdformat on an SDF file. sdformat's console, its global parser
// configuration and the console_bridge it logs through are process-wide, so callers hold
// sdformatMutex() for the whole load (parsing and reading the DOM).

#include <console_bridge/console.h>

#include <cstddef>
#include <functional>
#include <map>
#include <mutex>
#include <sdf/sdf.hh>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "loaders/gazebo/internal/gazebo_paths.h"
#include "loaders/gazebo/internal/sdf_source_files.h"
#include "loaders/gazebo/internal/sdf_tolerance.h"

namespace map_builder::core
{
namespace detail
{
/// The lock every SDF load holds.
std::mutex& sdformatMutex();

/**
 * While it lives: sdformat's console goes into a string (the core prints nothing, and tinyxml2's
 * reasons are only printed), std::cerr too (sdformat 12 prints the errors of files it reads for
 * nested <include>s there instead of returning them), and console_bridge messages from this
 * thread (the URDF parser sdformat tries on a broken SDF) are dropped. Messages of other threads
 * reach the previous console_bridge handler; text on std::cerr that is no sdformat error is
 * written to the previous std::cerr when the capture ends. Captures nest.
 */
class SdformatOutputCapture : public console_bridge::OutputHandler
{
public:
  SdformatOutputCapture();
  ~SdformatOutputCapture() override;
  SdformatOutputCapture(const SdformatOutputCapture&) = delete;
  SdformatOutputCapture& operator=(const SdformatOutputCapture&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char* filename, int line) override;

  /// sdformat's console text so far, without colour codes.
  std::string console() const;
  /// The errors sdformat printed to std::cerr so far, in order.
  sdf::Errors printedErrors() const;

private:
  sdf::ConsolePtr console_;
  std::ostream* previous_stream_;
  console_bridge::OutputHandler* previous_handler_;
  std::ostringstream cerr_;
  std::streambuf* previous_cerr_;
  std::thread::id thread_;
  std::ostringstream text_;
};

/// The first few errors as "file line N: message; ...; and K more".
std::string describeErrors(const sdf::Errors& errors);

/**
 * Root::Load(file, config), read into a root whose element descriptions are shared with one
 * built once instead of sdf::init()'s fresh copy of the whole description (most of the time a
 * model file takes). Same errors, same DOM.
 */
sdf::Errors loadSdfRoot(sdf::Root& root, const std::string& file, const sdf::ParserConfig& config);

/// What parseSdfFile() leaves for the DOM walk.
struct ParsedSdf
{
  sdf::Root root;
  /**
   * Every error sdformat reported once it had read the files (those Root::Load() returns and
   * those it only prints, from files it reads for nested <include>s), with the user's paths.
   * sdf_diagnostics.cpp decides them.
   */
  sdf::Errors errors;
  /// A fault tolerated on the way, for tolerateSdfFault().
  struct Fault
  {
    SdfFault fault;    ///< TINYXML_LENIENCY or VALUE_ELSEWHERE
    std::string what;  ///< where (faultPlace()) and what, e.g. "line 20: model 'm' ...: <mu> left out"
  };
  /// Parse faults tolerated on the way (TinyXML leniencies, dropped values), in the order found.
  std::vector<Fault> faults;
  /// Repaired copy -> the user's file, for paths the DOM holds (a mesh URI relative to its SDF file).
  std::map<std::string, std::string> originals;
  std::size_t files = 0;  ///< SDF files read: the world and every file it includes

  /// The user's file for a path of the DOM.
  std::string original(const std::string& path) const;
};

/**
 * Parses `path` into `parsed`, resolving every <include> URI, nested ones too, through `paths`
 * (Gazebo's folders, never the working directory). Faults of the tolerance table (sdf_tolerance.h) that
 * stop sdformat reading are handled here: the TinyXML leniencies and values outside geometry are
 * tolerated (read from repaired copies, with a warning); the rest throw. `detach`, when given, is
 * asked once the files are read which <include>s of the world sdformat is not to read
 * (SdfSourceFiles::detach()): the caller places their models itself.
 * @throws ModelLoadError naming the file: an <include> that cannot be resolved (with its file,
 *         line and the folders searched), malformed XML (with tinyxml2's reason and line, and the
 *         file that is broken when it is an included one), a value in geometry sdformat cannot
 *         read, an include cycle, or any other sdformat error that leaves nothing to read.
 */
void parseSdfFile(const std::string& path, const GazeboPaths& paths, ParsedSdf& parsed,
                  const std::function<std::map<int, std::string>(const SdfSourceFiles&)>& detach = {});

}  // namespace detail
}  // namespace map_builder::core
