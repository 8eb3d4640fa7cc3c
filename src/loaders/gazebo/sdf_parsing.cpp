// Running sdformat: its printed output captured, the files it reads prepared (sdf_source_files.h),
// and the faults that stop it reading either tolerated by the table (sdf_tolerance.h) or turned
// into ModelLoadError.

#include "loaders/gazebo/internal/sdf_parsing.h"

#include <console_bridge/console.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include "loaders/gazebo/internal/sdf_loader.h"
#include "loaders/gazebo/internal/sdf_source_files.h"
#include "loaders/gazebo/internal/sdf_tolerance.h"
#include "loaders/internal/loaders_internal.h"
#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
namespace fs = std::filesystem;

/// Messages of one sdformat call, shown when the file is refused.
constexpr std::size_t MAX_REPORTED_ERRORS = 3;

/// Rounds of dropping refused values before a world is given up (each round re-reads the world).
constexpr int MAX_REPAIR_ROUNDS = 32;

std::string withoutColour(const std::string& raw)
{
  std::string plain;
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
  return plain;
}

/**
 * Parses a line sdformat prints for an sdf::Error ("Error Code 13: [/sdf/model[@name=\"m\"]/uri:
 * /path/model.sdf:L5]: Msg: Unable to find uri[model://x]", sdformat's Error.cc operator<<).
 */
std::optional<sdf::Error> parsePrintedError(const std::string& line)
{
  const std::string prefix = "Error Code ";
  if (line.compare(0, prefix.size(), prefix) != 0)
    return std::nullopt;
  std::size_t at = prefix.size();
  const int code = std::atoi(line.c_str() + at);
  at = line.find(": ", at);
  if (at == std::string::npos)
    return std::nullopt;
  at += 2;
  std::string info;
  if (line.compare(at, 1, "[") == 0)
  {
    const std::size_t close = line.find("]: Msg: ", at);
    if (close == std::string::npos)
      return std::nullopt;
    info = line.substr(at + 1, close - at - 1);
    at = close + 3;
  }
  if (line.compare(at, 5, "Msg: ") != 0)
    return std::nullopt;
  sdf::Error error(static_cast<sdf::ErrorCode>(code), line.substr(at + 5));
  // info is "xmlpath[:file][:Lline]"; xml paths may hold ':' in names, files are existing paths.
  const std::size_t l = info.rfind(":L");
  if (l != std::string::npos && l + 2 < info.size() && info.find_first_not_of("0123456789", l + 2) == std::string::npos)
  {
    error.SetLineNumber(std::atoi(info.c_str() + l + 2));
    info.erase(l);
  }
  for (std::size_t colon = info.rfind(':'); colon != std::string::npos && colon > 0; colon = info.rfind(':', colon - 1))
  {
    std::error_code ignored;
    if (fs::exists(info.substr(colon + 1), ignored))
    {
      error.SetFilePath(info.substr(colon + 1));
      info.erase(colon);
      break;
    }
  }
  if (!info.empty())
    error.SetXmlPath(info);
  return error;
}

/**
 * sdformat 12.3 reads the files of nested <include>s with its global parser configuration, not
 * the one given to Root::Load() (parser.cc, readXml()), so for one load the global one is ours.
 */
class GlobalParserConfig
{
public:
  explicit GlobalParserConfig(const sdf::ParserConfig& config) : saved_(sdf::ParserConfig::GlobalConfig())
  {
    sdf::ParserConfig::GlobalConfig() = config;
  }
  ~GlobalParserConfig() { sdf::ParserConfig::GlobalConfig() = saved_; }
  GlobalParserConfig(const GlobalParserConfig&) = delete;
  GlobalParserConfig& operator=(const GlobalParserConfig&) = delete;

private:
  sdf::ParserConfig saved_;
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
  config.SetFindCallback(
      [world_dir, &paths](const std::string& uri)
      {
        std::string searched;
        return paths.resolve(uri, world_dir, searched);
      });
  return config;
}

/// The first line of `text` at or after `at`, without its end.
std::string lineAt(const std::string& text, std::size_t at)
{
  return at == std::string::npos ? "" : text.substr(at, text.find('\n', at) - at);
}

/// `error` with every repaired copy's path replaced by the user's file.
sdf::Error withOriginalPaths(const sdf::Error& error, const SdfSourceFiles& sources)
{
  sdf::Error mapped(error.Code(), sources.originalPaths(error.Message()));
  if (error.FilePath())
    mapped.SetFilePath(sources.original(*error.FilePath()));
  if (error.LineNumber())
    mapped.SetLineNumber(*error.LineNumber());
  if (error.XmlPath())
    mapped.SetXmlPath(*error.XmlPath());
  return mapped;
}

/// "model 'ragdoll' link 'hip' collision 'hip_geom' <surface><friction><ode><mu>" from an XmlPath.
std::string describeXmlPath(const std::string& xml_path)
{
  std::string named, elements;
  const std::string& rest = xml_path;
  for (std::size_t at = 0; at < rest.size();)
  {
    if (rest[at] == '/')
    {
      ++at;
      continue;
    }
    std::size_t end = at;
    bool quoted = false;
    while (end < rest.size() && (quoted || rest[end] != '/'))
    {
      quoted = rest[end] == '"' ? !quoted : quoted;
      ++end;
    }
    const std::string step = rest.substr(at, end - at);
    const std::size_t name_at = step.find("[@name=\"");
    const std::string element = step.substr(0, step.find('['));
    if (name_at != std::string::npos && element != "sdf")
      named +=
          (named.empty() ? "" : " ") + element + " '" + step.substr(name_at + 8, step.rfind('"') - name_at - 8) + "'";
    else if (element != "sdf" && name_at == std::string::npos && !named.empty())
      elements += "<" + element + ">";
    at = end;
  }
  return named + (elements.empty() ? "" : " " + elements);
}

/// The bound a value broke, from sdformat's "The value [v] is less than the minimum allowed value of [m] for key [k]".
std::optional<ValueBound> brokenBound(const std::string& console, const std::string& key)
{
  for (const auto& [phrase, is_minimum] :
       { std::pair<const char*, bool>{ "less than the minimum allowed value of [", true },
         std::pair<const char*, bool>{ "greater than the maximum allowed value of [", false } })
  {
    for (std::size_t at = console.find(phrase); at != std::string::npos; at = console.find(phrase, at + 1))
    {
      const std::size_t limit_at = at + std::char_traits<char>::length(phrase);
      const std::string line = lineAt(console, limit_at);
      if (line.find("for key [" + key + "]") == std::string::npos)
        continue;
      char* end = nullptr;
      const double limit = std::strtod(line.c_str(), &end);
      if (end != line.c_str())
        return ValueBound{ is_minimum, limit };
    }
  }
  return std::nullopt;
}

/// What sdformat printed about the value of `key` ("The value [-1] is less than ... for key [mu]").
std::string valueReason(const std::string& console, const std::string& key)
{
  std::istringstream lines(console);
  for (std::string line; std::getline(lines, line);)
  {
    if (line.find("for key [" + key + "]") == std::string::npos &&
        line.find("for key[" + key + "]") == std::string::npos)
      continue;
    const std::size_t bracket = line.find("] ");
    line = line.compare(0, 5, "Error") == 0 && bracket != std::string::npos ? line.substr(bracket + 2) : line;
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back())))
      line.pop_back();
    return clippedMessage(line);
  }
  return "";
}

/**
 * The root element a file is read into, as sdf::init() makes it but without copying the SDF
 * description tree: the element descriptions are shared with one description built once. init()
 * builds (or clones) the whole tree, a few thousand elements and parameters, for every file:
 * about 45 ms, most of a model file's parse. Reading never changes a description (each element
 * read is a Clone() of its description, and sdformat never Reset()s one), so sharing them gives
 * the very elements init()'s copy gives.
 */
sdf::ElementPtr freshRootElement()
{
  static const sdf::SDFPtr described = []
  {
    sdf::SDFPtr sdf(new sdf::SDF());
    sdf::init(sdf);
    return sdf;
  }();
  const sdf::ElementPtr& description = described->Root();
  sdf::ElementPtr root(new sdf::Element());
  root->SetName(description->GetName());
  root->SetRequired(description->GetRequired());
  root->SetCopyChildren(description->GetCopyChildren());
  root->SetDescription(description->GetDescription());
  root->SetReferenceSDF(description->ReferenceSDF());
  for (std::size_t a = 0; a < description->GetAttributeCount(); ++a)
  {
    const sdf::ParamPtr attribute = description->GetAttribute(a);
    root->AddAttribute(attribute->GetKey(), attribute->GetTypeName(), attribute->GetDefaultAsString(),
                       attribute->GetRequired(), attribute->GetDescription());
  }
  for (std::size_t e = 0; e < description->GetElementDescriptionCount(); ++e)
    root->AddElementDescription(description->GetElementDescription(e));
  return root;
}

}  // namespace

sdf::Errors loadSdfRoot(sdf::Root& root, const std::string& file, const sdf::ParserConfig& config)
{
  // As Root::Load(file, config), which is readFile() into an init()ed SDF, then Root::Load(sdf, config).
  sdf::Errors errors;
  sdf::SDFPtr sdf(new sdf::SDF());
  sdf->Root(freshRootElement());
  if (!sdf::readFile(file, config, sdf, errors))
  {
    errors.push_back({ sdf::ErrorCode::FILE_READ, "Unable to read file:" + file });
    return errors;
  }
  const sdf::Errors loaded = root.Load(sdf, config);
  errors.insert(errors.end(), loaded.begin(), loaded.end());
  return errors;
}

SdformatOutputCapture::SdformatOutputCapture()
  : console_(sdf::Console::Instance())
  , previous_stream_(console_->GetMsgStream().GetStream())
  , previous_handler_(console_bridge::getOutputHandler())
  , previous_cerr_(std::cerr.rdbuf(cerr_.rdbuf()))
  , thread_(std::this_thread::get_id())
{
  console_->GetMsgStream().SetStream(&text_);
  console_bridge::useOutputHandler(this);
}

SdformatOutputCapture::~SdformatOutputCapture()
{
  console_bridge::useOutputHandler(previous_handler_);
  console_->GetMsgStream().SetStream(previous_stream_);
  std::cerr.rdbuf(previous_cerr_);
  std::istringstream lines(cerr_.str());
  for (std::string line; std::getline(lines, line);)
    if (!parsePrintedError(line))
      std::cerr << line << "\n";
}

void SdformatOutputCapture::log(const std::string& text, console_bridge::LogLevel level, const char* filename, int line)
{
  if (std::this_thread::get_id() != thread_ && previous_handler_ != nullptr)
    previous_handler_->log(text, level, filename, line);
}

std::string SdformatOutputCapture::console() const
{
  return withoutColour(text_.str());
}

sdf::Errors SdformatOutputCapture::printedErrors() const
{
  sdf::Errors errors;
  std::istringstream lines(cerr_.str());
  for (std::string line; std::getline(lines, line);)
    if (std::optional<sdf::Error> error = parsePrintedError(line))
      errors.push_back(*error);
  return errors;
}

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
    // sdformat quotes values whole ("Unable to set value [...]"); a file's value may be 1 MiB.
    std::string entry = clippedMessage(errors[i].Message());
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

std::string ParsedSdf::original(const std::string& path) const
{
  const auto found = originals.find(path);
  return found == originals.end() ? path : found->second;
}

void parseSdfFile(const std::string& path, const GazeboPaths& paths, ParsedSdf& parsed,
                  const std::function<std::map<int, std::string>(const SdfSourceFiles&)>& detach)
{
  const std::string world_dir = fs::absolute(fs::path(path)).parent_path().string();
  const sdf::ParserConfig config = parserConfig(world_dir, paths);
  const GlobalParserConfig global(config);
  SdfSourceFiles sources(path, paths);
  if (detach)
  {
    sources.readFiles();
    sources.detach(detach(sources));
  }
  for (int round = 0;; ++round)
  {
    std::string top;
    std::string console;
    sdf::Errors errors;
    {
      SdformatOutputCapture capture;
      top = sources.prepare();
      parsed.root = sdf::Root();
      const sdf::Errors returned = loadSdfRoot(parsed.root, top, config);
      console = sources.originalPaths(capture.console());
      for (const sdf::Errors& list : { capture.printedErrors(), returned })
        for (const sdf::Error& error : list)
          errors.push_back(withOriginalPaths(error, sources));
    }
    if (parsed.root.Element() != nullptr)
    {
      // sdformat read every file: what is left is for sdf_diagnostics.cpp.
      for (const sdf::Error& error : errors)
        if (!(error.Code() == sdf::ErrorCode::ELEMENT_INVALID && error.Message() == "Failed to load a world."))
          parsed.errors.push_back(error);
      break;
    }

    // sdformat reports broken XML only as "Unable to read file"; tinyxml2's reason and line are
    // in what it printed: "Error parsing XML in file [<path>]: Error=<code> ... Line number=<n>...".
    const std::size_t xml = console.find("Error parsing XML in file [");
    if (xml != std::string::npos)
    {
      const std::size_t file_at = xml + std::char_traits<char>::length("Error parsing XML in file [");
      const std::size_t detail = console.find("]: ", file_at);
      const std::string file = console.substr(file_at, detail - file_at);
      std::string reason = clippedMessage(lineAt(console, detail == std::string::npos ? detail : detail + 3));
      if (reason.compare(0, 6, "Error=") == 0)
        reason.erase(0, 6);
      const bool included = fs::path(file).lexically_normal() != fs::absolute(path).lexically_normal();
      throw modelLoadError(path, (included ? "the included file " + file + " is" : std::string("it is")) +
                                     " not well-formed XML: " + reason);
    }

    // A value sdformat refused: the first "Error reading element <x>" is the element whose value
    // failed (sdformat adds no error of its own for it), unless another error came first.
    const sdf::Error* leaf = nullptr;
    for (const sdf::Error& error : errors)
    {
      const bool reading = error.Code() == sdf::ErrorCode::ELEMENT_INVALID &&
                           error.Message().compare(0, 23, "Error reading element <") == 0;
      if (reading && error.FilePath() && error.LineNumber() && error.XmlPath())
        leaf = &error;
      if (reading || error.Code() != sdf::ErrorCode::URI_LOOKUP)
        break;
    }
    const std::string name = leaf == nullptr ? "" : leaf->Message().substr(23, leaf->Message().find('>') - 23);
    const std::string reason = name.empty() ? "" : valueReason(console, name);
    if (leaf != nullptr && !reason.empty() && !xmlPathShapesGeometry(*leaf->XmlPath()) && round < MAX_REPAIR_ROUNDS)
    {
      const std::optional<ValueBound> bound = brokenBound(console, name);
      const std::size_t count =
          sources.dropElements(*leaf->FilePath(), *leaf->LineNumber(), name, bound, droppableElement);
      if (count > 0)
      {
        parsed.faults.push_back(
            { SdfFault::VALUE_ELSEWHERE, faultPlace(*leaf->FilePath(), *leaf->LineNumber(), path) + ": " +
                                             clippedMessage(describeXmlPath(*leaf->XmlPath())) + ": " + reason + "; <" +
                                             clipped(name) + "> left out" +
                                             (count > 1 ? " there and in " + std::to_string(count - 1) + " more <" +
                                                              clipped(name) + "> of this file breaking the same bound"
                                                        : "") });
        continue;
      }
    }

    const std::string reasons = describeErrors(errors);
    throw modelLoadError(path, "the SDF is not valid: " + reasons + (reason.empty() ? "" : " (" + reason + ")"));
  }

  parsed.files = sources.fileCount();
  // The leniencies come first: the files were read with them before any value was dropped.
  std::vector<ParsedSdf::Fault> leniencies;
  for (const std::string& note : sources.leniencyNotes())
    leniencies.push_back({ SdfFault::TINYXML_LENIENCY, note });
  parsed.faults.insert(parsed.faults.begin(), leniencies.begin(), leniencies.end());
  parsed.originals = sources.copies();
}

}  // namespace detail
}  // namespace map_builder::core
