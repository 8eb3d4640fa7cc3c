// Running sdformat: its printed output captured, its errors turned into ModelLoadError.

#include "sdf_parsing.h"

#include "loaders_internal.h"
#include "sdf_loader.h"

#include <console_bridge/console.h>
#include <tinyxml2.h>

#include <cctype>
#include <filesystem>
#include <sstream>
#include <thread>
#include <vector>

namespace map_builder::core
{
namespace detail
{
namespace
{
namespace fs = std::filesystem;

/// Messages of one sdformat call, shown when the file is refused.
constexpr std::size_t MAX_REPORTED_ERRORS = 3;

/**
 * For the duration of one load: sdformat's console goes into a string (its XML error details are
 * only printed, and the core prints nothing), and console_bridge messages from this thread (the
 * URDF parser sdformat tries on a broken SDF) are dropped; messages of other threads still reach
 * the previous handler. Both are restored afterwards.
 */
class ParserOutputCapture : public console_bridge::OutputHandler
{
public:
  ParserOutputCapture()
    : console_(sdf::Console::Instance())
    , previous_stream_(console_->GetMsgStream().GetStream())
    , previous_handler_(console_bridge::getOutputHandler())
    , thread_(std::this_thread::get_id())
  {
    console_->GetMsgStream().SetStream(&text_);
    console_bridge::useOutputHandler(this);
  }
  ~ParserOutputCapture() override
  {
    console_bridge::useOutputHandler(previous_handler_);
    console_->GetMsgStream().SetStream(previous_stream_);
  }
  ParserOutputCapture(const ParserOutputCapture&) = delete;
  ParserOutputCapture& operator=(const ParserOutputCapture&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char* filename, int line) override
  {
    if (std::this_thread::get_id() != thread_ && previous_handler_ != nullptr)
      previous_handler_->log(text, level, filename, line);
  }

  /// The captured "Error" lines without colour codes and source locations, joined by "; ".
  std::string errors() const
  {
    std::string plain;
    const std::string raw = text_.str();
    for (std::size_t i = 0; i < raw.size(); ++i)
    {
      if (raw[i] == '\033')
      {
        while (i < raw.size() && raw[i] != 'm')
          ++i;
        continue;
      }
      plain += raw[i];
    }
    std::string joined;
    std::istringstream lines(plain);
    for (std::string line; std::getline(lines, line);)
    {
      if (line.compare(0, 5, "Error") != 0)
        continue;
      const std::size_t bracket = line.find("] ");
      line = bracket == std::string::npos ? line.substr(5) : line.substr(bracket + 2);
      while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back())))
        line.pop_back();
      if (!line.empty())
        joined += (joined.empty() ? "" : "; ") + line;
    }
    return joined;
  }

private:
  sdf::ConsolePtr console_;
  std::ostream* previous_stream_;
  console_bridge::OutputHandler* previous_handler_;
  std::thread::id thread_;
  std::ostringstream text_;
};

/**
 * sdformat's findFile tries the URI paths of its ParserConfig first, then the working directory,
 * and asks the find callback last. Gazebo never looks in the working directory for model://
 * (a folder there named like a model must not shadow it), so every folder Gazebo searches is
 * given to sdformat as a URI path, in Gazebo's order; the callback resolves what is left.
 */
sdf::ParserConfig parserConfig(const std::string& world_dir, const GazeboPaths& paths)
{
  sdf::ParserConfig config;
  for (const std::string& dir : paths.modelDirs())
    config.AddURIPath("model://", dir);
  for (const auto& package : paths.packages().by_name)
  {
    // Keys are prefixes: "model://NAME" also matches model://NAMEx, whose rest ("x") is then looked
    // for inside the package and is not there; the "model://" key with Gazebo's folders comes first.
    config.AddURIPath("package://" + package.first + "/", package.second.dir);
    config.AddURIPath("model://" + package.first, package.second.dir);
  }
  std::vector<std::string> relative = { world_dir };
  for (const std::string& dir : paths.resourceDirs())
    for (const char* suffix : { "", "/models", "/media/models", "/Media/models" })
      relative.push_back(dir + suffix);
  for (const std::string& dir : relative)
  {
    config.AddURIPath("file://", dir);
    config.AddURIPath("", dir);  // a plain relative <uri>: every name starts with ""
  }
  config.SetFindCallback([world_dir, &paths](const std::string& uri) {
    std::string searched;
    return paths.resolve(uri, world_dir, searched);
  });
  return config;
}

/**
 * Every <include> of the world file must resolve through Gazebo's paths (see parserConfig()):
 * one that does not is refused here, naming the places searched, before sdformat could find it
 * in the working directory. A file tinyxml2 cannot read is left to sdformat's error.
 */
void checkIncludes(const std::string& path, const std::string& world_dir, const GazeboPaths& paths)
{
  tinyxml2::XMLDocument document;
  if (document.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS)
    return;
  std::vector<const tinyxml2::XMLElement*> pending = { document.RootElement() };
  while (!pending.empty())
  {
    const tinyxml2::XMLElement* element = pending.back();
    pending.pop_back();
    if (element == nullptr)
      continue;
    if (std::string(element->Name()) == "include")
    {
      const tinyxml2::XMLElement* uri = element->FirstChildElement("uri");
      std::string text = uri != nullptr && uri->GetText() ? uri->GetText() : "";
      text.erase(0, text.find_first_not_of(" \t\r\n"));
      text.erase(text.find_last_not_of(" \t\r\n") + 1);
      std::string searched;
      if (!text.empty() && paths.resolve(text, world_dir, searched).empty())
        throw modelLoadError(path, "line " + std::to_string(element->GetLineNum()) + ": <include> uri '" + text +
                                       "' cannot be resolved (" + searched + ")");
      continue;
    }
    for (const tinyxml2::XMLElement* child = element->FirstChildElement(); child != nullptr;
         child = child->NextSiblingElement())
      pending.push_back(child);
  }
}

}  // namespace

// sdformat's console and console_bridge (which its URDF fallback logs through) are process-wide,
// so every SDF load runs under this lock.
std::mutex& sdformatMutex()
{
  static std::mutex mutex;
  return mutex;
}

std::string describeErrors(const sdf::Errors& errors)
{
  std::string text;
  for (std::size_t i = 0; i < errors.size() && i < MAX_REPORTED_ERRORS; ++i)
  {
    std::string entry = errors[i].Message();
    if (errors[i].LineNumber())
      entry = "line " + std::to_string(*errors[i].LineNumber()) + ": " + entry;
    if (errors[i].FilePath() && !errors[i].FilePath()->empty())
      entry = fs::path(*errors[i].FilePath()).filename().string() + " " + entry;
    text += (text.empty() ? "" : "; ") + entry;
  }
  if (errors.size() > MAX_REPORTED_ERRORS)
    text += "; and " + std::to_string(errors.size() - MAX_REPORTED_ERRORS) + " more";
  return text;
}

void parseSdfFile(const std::string& path, const GazeboPaths& paths, sdf::Root& root)
{
  const std::string world_dir = fs::absolute(fs::path(path)).parent_path().string();
  checkIncludes(path, world_dir, paths);
  const sdf::ParserConfig config = parserConfig(world_dir, paths);
  std::string console;
  sdf::Errors errors;
  {
    ParserOutputCapture capture;
    errors = root.Load(path, config);
    console = capture.errors();
  }
  if (!errors.empty())
  {
    // sdformat reports broken XML only as "Unable to read file"; tinyxml2's reason and line are
    // in what it printed: "Error parsing XML in file [<path>]: Error=<code> ... Line number=<n>...".
    const std::size_t xml = console.find("Error parsing XML");
    const std::size_t detail = xml == std::string::npos ? xml : console.find("]: ", xml);
    if (detail != std::string::npos)
    {
      std::string reason = console.substr(detail + 3);
      reason = reason.substr(0, reason.find("; "));
      if (reason.compare(0, 6, "Error=") == 0)
        reason.erase(0, 6);
      throw modelLoadError(path, "it is not well-formed XML: " + reason);
    }
    // A value sdformat cannot parse is explained only in what it printed ("Unable to set value ...").
    const std::size_t value = console.find("Unable to set value");
    std::string printed = value == std::string::npos ? "" : console.substr(value);
    printed = printed.substr(0, printed.find("; "));
    const std::string reasons = describeErrors(errors);
    throw modelLoadError(path, "the SDF is not valid: " + reasons + (printed.empty() ? "" : " (" + printed + ")"));
  }
}

}  // namespace detail
}  // namespace map_builder::core
