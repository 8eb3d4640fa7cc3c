// The SDF files of one load as sdformat will read them (see sdf_source_files.h).

#include "loaders/gazebo/internal/sdf_source_files.h"

#include <stdlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sdf/Filesystem.hh>
#include <sdf/parser.hh>
#include <sstream>

#include "loaders/gazebo/internal/sdf_parsing.h"
#include "loaders/internal/load_inputs.h"
#include "loaders/internal/loaders_internal.h"
#include "loaders/urdf/internal/urdf_loader.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/number_format.h"
#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
namespace fs = std::filesystem;

std::string normalPath(const std::string& path)
{
  std::error_code error;
  const fs::path absolute = fs::absolute(fs::path(path), error);
  return (error ? fs::path(path) : absolute).lexically_normal().string();
}

/// A chain of files as "a -> b -> c", the middle left out when it is long.
std::string chainText(const std::vector<std::string>& chain)
{
  constexpr std::size_t SHOWN_AT_EACH_END = 3;
  std::string text;
  for (std::size_t i = 0; i < chain.size(); ++i)
  {
    if (chain.size() > 2 * SHOWN_AT_EACH_END + 1 && i == SHOWN_AT_EACH_END)
    {
      text += " -> ... (" + std::to_string(chain.size() - 2 * SHOWN_AT_EACH_END) + " more)";
      i = chain.size() - SHOWN_AT_EACH_END - 1;
      continue;
    }
    text += (i ? " -> " : "") + chain[i];
  }
  return text;
}

/// The folder's SDF file as sdformat's getModelFilePath() finds it through its model.config, or
/// "" with `reason` saying why there is none (sdformat's own words: the config's XML error, no
/// <model>, no SDF version it supports).
std::string modelFileOfFolder(const std::string& folder, std::string& reason)
{
  std::string file;
  {
    const SdformatOutputCapture capture;
    file = sdf::getModelFilePath(folder);
    reason = capture.console();
  }
  while (!reason.empty() && std::isspace(static_cast<unsigned char>(reason.back())))
    reason.pop_back();
  const std::size_t bracket = reason.find("] ");
  if (reason.compare(0, 5, "Error") == 0 && bracket != std::string::npos)
    reason.erase(0, bracket + 2);  // "Error [parser.cc:1205] " goes
  reason = clippedMessage(reason.empty() ? "sdformat gives no reason" : reason);
  return file;
}

bool parseNumber(const std::string& text, double& value)
{
  if (text.empty())
    return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtod(text.c_str(), &end);
  return errno == 0 && end != nullptr && *end == '\0';
}

}  // namespace

SdfSourceFiles::SdfSourceFiles(const std::string& world, const GazeboPaths& paths) : world_(world), paths_(paths) {}

SdfSourceFiles::~SdfSourceFiles()
{
  if (!temp_dir_.empty())
  {
    std::error_code ignored;
    fs::remove_all(temp_dir_, ignored);
  }
}

SdfSourceFiles::SourceFile& SdfSourceFiles::read(const std::string& path, std::vector<std::string>& stack)
{
  const auto in_stack = std::find(stack.begin(), stack.end(), path);
  if (in_stack != stack.end())
  {
    std::vector<std::string> cycle(in_stack, stack.end());
    cycle.push_back(path);
    throw modelLoadError(world_,
                         "its <include>s form a cycle (sdformat would read them without end): " + chainText(cycle));
  }
  auto known = files_.find(path);
  if (known != files_.end())
    return known->second;
  if (stack.size() > MAX_INCLUDE_DEPTH)
  {
    std::vector<std::string> chain = stack;
    chain.push_back(path);
    throw modelLoadError(world_, "its <include>s nest more than " + std::to_string(MAX_INCLUDE_DEPTH) +
                                     " levels deep (sdformat holds every level's copy of its SDF description "
                                     "while it reads the next, about 11 MB each): " +
                                     chainText(chain));
  }

  SourceFile& file = files_[path];
  std::uintmax_t file_bytes = 0;
  if (!readXmlFile(path, file.text, file_bytes))
    throw modelLoadError(world_, (path == normalPath(world_) ? "it" : "the included file " + path) +
                                     " cannot be read: " + std::strerror(errno));
  file.scan = scanXml(file.text);
  const std::string bound_fault = xmlBoundFault(file.scan, file_bytes);
  if (!bound_fault.empty())
    throw modelLoadError(world_, (path == normalPath(world_) ? "" : "the included file " + path + ": ") + bound_fault);
  stack.push_back(path);
  const std::vector<XmlElementSpan>& elements = file.scan.elements;
  for (std::size_t e = 0; e < elements.size(); ++e)
  {
    if (elements[e].name != "uri" || elements[e].parent < 0 || elements[e].has_children ||
        elements[std::size_t(elements[e].parent)].name != "include")
      continue;
    Include include;
    include.element = elements[e].parent;
    include.uri_begin = elements[e].content_begin;
    include.uri_end = elements[e].content_end;
    // A model folder is read as sdformat's resolveFileNameFromUri() reads it: its model.config names the SDF file.
    const std::string uri = elementText(file.text, elements[e]);
    const std::string place = (path == normalPath(world_) ? std::string() : path + " ") + "line " +
                              std::to_string(elements[std::size_t(elements[e].parent)].line) + ": <include>";
    // sdformat 12 reads an empty <uri> as a null string and throws std::logic_error.
    if (uri.empty())
      throw modelLoadError(world_, place + " has an empty <uri>");
    const std::string uri_shown = "uri " + quoted(uri);
    std::string searched;
    std::string target = paths_.resolve(uri, fs::path(path).parent_path().string(), searched);
    if (target.empty())
      throw modelLoadError(world_, place + " " + uri_shown + " cannot be resolved (" + searched + ")");
    if (fs::is_directory(target))
    {
      // getModelFilePath() opens the folder's model.config.
      const std::string config = (fs::path(target) / "model.config").string();
      const std::string config_fault = fs::exists(config) ? notARegularFile(config) : "";
      if (!config_fault.empty())  // "it is a FIFO ...": said of the model.config
        throw modelLoadError(world_, place + " " + uri_shown + " names the model folder " + target +
                                         " whose model.config " + config_fault.substr(3));
      // tinyxml2 reads a model.config whole.
      std::error_code size_error;
      const std::uintmax_t config_bytes = fs::exists(config) ? fs::file_size(config, size_error) : 0;
      if (!size_error && config_bytes > MAX_XML_FILE_BYTES)
        throw modelLoadError(world_, place + " " + uri_shown + " names the model folder " + target +
                                         " whose model.config is " + std::to_string(config_bytes) +
                                         " bytes, over the 64 MiB that map_builder reads of one XML file");
      std::string reason;
      const std::string folder = target;
      target = modelFileOfFolder(folder, reason);
      // sdformat would then say only that the folder "does not contain a model.config file".
      if (target.empty())
        throw modelLoadError(world_, place + " " + uri_shown + " names the model folder " + folder +
                                         (fs::exists(config) ? ", whose model.config cannot be used: "
                                                             : ", which has no model.config: ") +
                                         reason);
    }
    // sdformat would open it and wait for a writer (a FIFO) or read without end (a device).
    const std::string not_a_file = target.empty() ? "" : notARegularFile(target);
    if (!not_a_file.empty() && !fs::is_directory(target))
      throw modelLoadError(world_, place + " " + uri_shown + " names " + target + ": " + not_a_file);
    recordFileRead(target);  // for the load cache: every file below is read as an include's target
    if (!target.empty() && isSdfFile(target) && fs::is_regular_file(target))
    {
      include.target = normalPath(target);
      read(include.target, stack);
    }
    else if (isUrdfFile(target) && fs::is_regular_file(target))
    {
      // sdformat converts it with its own URDF reader, which recurses per element and per link.
      std::string urdf_text;
      std::uintmax_t urdf_bytes = 0;
      const std::string urdf_fault = readXmlFile(target, urdf_text, urdf_bytes)
                                         ? urdfBoundFault(urdf_text, urdf_bytes, MAX_SDFORMAT_URDF_LINKS)
                                         : std::string("it cannot be read: ") + std::strerror(errno);
      if (!urdf_fault.empty())
        throw modelLoadError(world_, place + " " + uri_shown + " names the URDF " + target + ": " + urdf_fault);
    }
    file.includes.push_back(include);
  }
  stack.pop_back();
  return file;
}

bool SdfSourceFiles::needsCopy(const std::string& path, std::map<std::string, bool>& memo) const
{
  auto known = memo.find(path);
  if (known != memo.end())
    return known->second;
  const SourceFile& file = files_.at(path);
  bool needed = !file.scan.leniencies.empty() || !file.dropped.empty() || (path == world() && !detached_.empty());
  for (const Include& include : file.includes)
    needed = (!include.target.empty() && needsCopy(include.target, memo)) || needed;
  memo[path] = needed;
  return needed;
}

std::string SdfSourceFiles::copyPath(const std::string& path)
{
  SourceFile& file = files_.at(path);
  if (!file.copy.empty())
    return file.copy;
  if (temp_dir_.empty())
  {
    std::string pattern = (fs::temp_directory_path() / "map_builder_sdf_XXXXXX").string();
    if (mkdtemp(&pattern[0]) == nullptr)
      throw modelLoadError(world_, "cannot create a temporary folder for repaired copies of its SDF files: " +
                                       std::string(std::strerror(errno)));
    temp_dir_ = pattern;
  }
  std::size_t index = 0;
  for (const auto& [other, source] : files_)
    index += !source.copy.empty();
  file.copy = (fs::path(temp_dir_) / (std::to_string(index) + "_" + fs::path(path).filename().string())).string();
  return file.copy;
}

void SdfSourceFiles::writeCopy(const std::string& path, std::map<std::string, bool>& memo)
{
  SourceFile& file = files_.at(path);
  std::vector<XmlEdit> edits;
  for (const TinyXmlLeniency& leniency : file.scan.leniencies)
    edits.push_back(leniency.edit);
  for (int e : file.dropped)
  {
    const XmlElementSpan& element = file.scan.elements[std::size_t(e)];
    edits.push_back(XmlEdit{ element.begin, element.end - element.begin, "" });
  }
  for (const Include& include : file.includes)
    if (!include.target.empty() && needsCopy(include.target, memo))
      edits.push_back(XmlEdit{ include.uri_begin, include.uri_end - include.uri_begin, copyPath(include.target) });
  if (path == world())
    for (const auto& [e, replacement] : detached_)
    {
      // Replaced whole: applyXmlEdits() keeps its line ends, and an edit of its <uri> inside it gives way.
      const XmlElementSpan& element = file.scan.elements.at(std::size_t(e));
      edits.push_back(XmlEdit{ element.begin, element.end - element.begin, replacement });
    }
  const std::string copy = copyPath(path);
  std::ofstream out(copy, std::ios::binary | std::ios::trunc);
  out << applyXmlEdits(file.text, edits);
  out.close();
  if (!out)
    throw modelLoadError(world_, "cannot write the repaired copy " + copy + " of " + path);
}

void SdfSourceFiles::readFiles()
{
  std::vector<std::string> stack;
  read(normalPath(world_), stack);
}

bool SdfSourceFiles::readBySdformat(const std::string& path, const Include& include) const
{
  if (path != world())
    return true;
  const XmlScan& scan = files_.at(path).scan;
  const XmlElementSpan& element = scan.elements.at(std::size_t(include.element));
  for (const auto& [e, replacement] : detached_)
  {
    const XmlElementSpan& replaced = scan.elements.at(std::size_t(e));
    if (element.begin >= replaced.begin && element.begin < replaced.end)
      return false;
  }
  return true;
}

void SdfSourceFiles::checkIncludeCount() const
{
  // How often sdformat reads each file, top down (the include graph has no cycle: read() refused those).
  std::vector<std::string> order;  // reverse topological
  std::set<std::string> seen;
  const std::function<void(const std::string&)> visit = [&](const std::string& path)
  {
    if (!seen.insert(path).second)
      return;
    for (const Include& include : files_.at(path).includes)
      if (!include.target.empty() && readBySdformat(path, include))
        visit(include.target);
    order.push_back(path);
  };
  visit(world());
  // Doubles: a file read 2^60 times is counted without overflow, and compared, not printed exactly.
  std::map<std::string, double> reads = { { world(), 1.0 } };
  double total = 0.0, most = 0.0;
  std::string most_from;
  std::size_t most_own = 0;
  for (auto it = order.rbegin(); it != order.rend(); ++it)
  {
    const double times = reads[*it];
    std::size_t own = 0;
    for (const Include& include : files_.at(*it).includes)
      if (readBySdformat(*it, include))
      {
        ++own;
        if (!include.target.empty())
          reads[include.target] += times;
      }
    total += times * double(own);
    if (times * double(own) > most)
    {
      most = times * double(own);
      most_from = *it;
      most_own = own;
    }
  }
  if (!(total > double(MAX_SDFORMAT_INCLUDES)))
    return;
  const auto count = [](double n) { return n < 1e15 ? std::to_string(std::uint64_t(n)) : formatSignificant(n, 3); };
  throw modelLoadError(
      world_,
      "its <include>s make sdformat read " + count(total) +
          " included files (each include counted as often as the file holding it is read), "
          "more than the " +
          std::to_string(MAX_SDFORMAT_INCLUDES) + " map_builder lets it read (each takes about 2.5 MB and 50 ms); " +
          (most_from == world() ? "the world file itself holds " + count(most)
                                : count(most) + " come from the " + std::to_string(most_own) + " <include>s of " +
                                      most_from + ", read " + count(reads[most_from]) + " times"));
}

std::string SdfSourceFiles::prepare()
{
  const std::string world = normalPath(world_);
  readFiles();
  checkIncludeCount();
  std::map<std::string, bool> memo;
  for (auto& [path, file] : files_)
    if (needsCopy(path, memo))
      writeCopy(path, memo);
  return needsCopy(world, memo) ? files_.at(world).copy : world_;
}

std::size_t SdfSourceFiles::dropElements(const std::string& path, int line, const std::string& name,
                                         const std::optional<ValueBound>& bound,
                                         bool (*droppable)(const std::string& path))
{
  auto found = files_.find(normalPath(original(path)));
  if (found == files_.end())
    return 0;
  SourceFile& file = found->second;
  const std::vector<XmlElementSpan>& elements = file.scan.elements;
  std::size_t dropped = 0;
  for (std::size_t e = 0; e < elements.size(); ++e)
  {
    if (elements[e].name != name || file.dropped.count(int(e)) || !droppable(elementPath(file.scan, int(e))))
      continue;
    bool drop = elements[e].line == line;
    double value = 0.0;
    if (!drop && bound && !elements[e].has_children && parseNumber(elementText(file.text, elements[e]), value))
      drop = bound->is_minimum ? value < bound->limit : value > bound->limit;
    if (drop)
    {
      file.dropped.insert(int(e));
      ++dropped;
    }
  }
  return dropped;
}

std::string SdfSourceFiles::world() const
{
  return normalPath(world_);
}

std::vector<SdfSourceFiles::WorldInclude> SdfSourceFiles::worldIncludes() const
{
  std::vector<WorldInclude> includes;
  for (const Include& include : files_.at(world()).includes)
    includes.push_back(WorldInclude{ include.element, include.target });
  return includes;
}

bool SdfSourceFiles::needsMoreThanItself(const std::string& path) const
{
  const SourceFile& file = files_.at(path);
  return !file.includes.empty() || !file.scan.leniencies.empty() || !file.dropped.empty();
}

std::string SdfSourceFiles::shown(const std::string& source) const
{
  return source == normalPath(world_) ? world_ : source;
}

std::string SdfSourceFiles::original(const std::string& path) const
{
  for (const auto& [source, file] : files_)
    if (!file.copy.empty() && file.copy == path)
      return shown(source);
  return path;
}

std::map<std::string, std::string> SdfSourceFiles::copies() const
{
  std::map<std::string, std::string> copies;
  for (const auto& [source, file] : files_)
    if (!file.copy.empty())
      copies[file.copy] = shown(source);
  return copies;
}

std::string SdfSourceFiles::originalPaths(std::string text) const
{
  for (const auto& [source, file] : files_)
  {
    if (file.copy.empty())
      continue;
    const std::string user = shown(source);
    for (std::size_t at = text.find(file.copy); at != std::string::npos; at = text.find(file.copy, at + user.size()))
      text.replace(at, file.copy.size(), user);
  }
  return text;
}

std::vector<std::string> SdfSourceFiles::leniencyNotes() const
{
  constexpr std::size_t MAX_LISTED = 3;
  std::vector<std::string> notes;
  for (const auto& [path, file] : files_)
  {
    const std::vector<TinyXmlLeniency>& leniencies = file.scan.leniencies;
    if (leniencies.empty())
      continue;
    // The world's own lines without its name (the warning starts with it), another file's with its path.
    std::string note = path == normalPath(world_) ? "" : path + ":";
    for (std::size_t l = 0; l < leniencies.size() && l < MAX_LISTED; ++l)
      note += std::string(l              ? ", "
                          : note.empty() ? ""
                                         : " ") +
              "line " + std::to_string(leniencies[l].line) + ": " + leniencies[l].what;
    if (leniencies.size() > MAX_LISTED)
      note += " and " + std::to_string(leniencies.size() - MAX_LISTED) + " more";
    notes.push_back(note);
  }
  return notes;
}

}  // namespace detail
}  // namespace map_builder::core
