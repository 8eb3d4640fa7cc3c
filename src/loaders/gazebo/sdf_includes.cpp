// World-level <include>s the loader places itself (see sdf_includes.h).

#include "loaders/gazebo/internal/sdf_includes.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <sdf/Param.hh>
#include <utility>

#include "map_builder/util/errors.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
namespace fs = std::filesystem;

/// How many model files a process keeps across loads; the oldest used goes first. A parsed file
/// holds its elements' copies of the SDF description, about 2.5 MB each (the AWS hospital's 72:
/// 180 MB), so this bounds the kept parses to about 640 MB.
constexpr std::size_t MAX_KEPT_FILES = 256;

struct KeptFile
{
  std::string text;
  std::shared_ptr<const ParsedSdf> parsed;
  std::uint64_t used = 0;
};

std::map<std::string, KeptFile>& keptFiles()
{
  static std::map<std::string, KeptFile> kept;
  return kept;
}

std::uint64_t& useCounter()
{
  static std::uint64_t counter = 0;
  return counter;
}

/// What the search folders are: a file parsed with other folders is parsed again.
std::string foldersKey(const GazeboPaths& paths)
{
  std::string key;
  for (const std::string& dir : paths.modelDirs())
    key += dir + '\n';
  key += '\n';
  for (const std::string& dir : paths.resourceDirs())
    key += dir + '\n';
  key += '\n';
  for (const auto& [name, package] : paths.packages().by_name)
    key += name + '=' + package.dir + '\n';
  key += '\n';
  for (const fs::path& dir : paths.fuelCacheDirs())
    key += dir.string() + '\n';
  return key;
}

/// A leaf element's text as tinyxml2 gives it to sdformat (COLLAPSE_WHITESPACE): trimmed, runs of white space one
/// space.
std::string collapsedText(const std::string& text, const XmlElementSpan& element)
{
  std::string collapsed;
  for (char c : elementText(text, element))
  {
    if (std::isspace(static_cast<unsigned char>(c)))
    {
      if (!collapsed.empty() && collapsed.back() != ' ')
        collapsed += ' ';
    }
    else
    {
      collapsed += c;
    }
  }
  if (!collapsed.empty() && collapsed.back() == ' ')
    collapsed.pop_back();
  return collapsed;
}

bool hasNoAttributes(const std::string& text, const XmlElementSpan& element)
{
  const auto found = xmlAttributes(text, element);
  return found && found->empty();
}

/// Children of every element of a scan, in file order.
std::vector<std::vector<int>> childrenOf(const XmlScan& scan)
{
  std::vector<std::vector<int>> children(scan.elements.size() + 1);  // the last: the top-level elements
  for (std::size_t e = 0; e < scan.elements.size(); ++e)
  {
    const int parent = scan.elements[e].parent;
    children[parent < 0 ? scan.elements.size() : std::size_t(parent)].push_back(int(e));
  }
  return children;
}

/// What an included file holds, read from its text.
struct IncludedFile
{
  bool model_only = false;  ///< <sdf> holds one <model> and nothing else, in the plain form the rules allow
  bool has_model = false;   ///< sdformat takes a <model> from it (it prefers a model to an actor or a light)
  std::string model_name;   ///< the name of what sdformat takes from it (a model, else an actor, else a light)
};

IncludedFile readIncludedFile(const std::string& text, const XmlScan& scan)
{
  IncludedFile file;
  const std::vector<std::vector<int>> children = childrenOf(scan);
  const std::vector<int>& top = children.back();
  if (top.size() != 1 || scan.elements[std::size_t(top[0])].name != "sdf")
    return file;
  const std::vector<int>& entries = children[std::size_t(top[0])];
  int model = -1;
  for (const char* kind : { "model", "actor", "light" })
    for (int e : entries)
      if (model < 0 && scan.elements[std::size_t(e)].name == kind)
        model = e;
  if (model < 0)
    return file;
  file.has_model = scan.elements[std::size_t(model)].name == "model";
  const XmlElementSpan& element = scan.elements[std::size_t(model)];
  const auto attrs = xmlAttributes(text, element);
  if (!attrs || attrs->count("name") == 0)
    return file;
  file.model_name = attrs->at("name");
  bool plain = entries.size() == 1 && file.has_model;
  for (const auto& [name, value] : *attrs)
    plain = plain && (name == "name" || name == "canonical_link");
  for (int child : children[std::size_t(model)])
    if (scan.elements[std::size_t(child)].name == "pose")
      plain = plain && hasNoAttributes(text, scan.elements[std::size_t(child)]);
  file.model_only = plain;
  return file;
}

/// An <include>'s own children, when they are only the plain ones the rules allow.
struct IncludeChildren
{
  bool plain = true;
  int name = -1, pose = -1;
};

IncludeChildren readIncludeChildren(const std::string& text, const XmlScan& scan, const std::vector<int>& children)
{
  IncludeChildren found;
  std::set<std::string> seen;
  for (int c : children)
  {
    const XmlElementSpan& child = scan.elements[std::size_t(c)];
    if (child.name == "plugin")
      continue;
    const bool known = child.name == "uri" || child.name == "name" || child.name == "pose" || child.name == "static";
    if (!known || !seen.insert(child.name).second || child.has_children || !hasNoAttributes(text, child))
      found.plain = false;
    if (child.name == "name")
      found.name = c;
    if (child.name == "pose")
      found.pose = c;
  }
  return found;
}

/// The include's <pose> as sdformat's pose parameter reads it; nullopt unless it is six plain numbers.
std::optional<ignition::math::Pose3d> readPose(const std::string& value)
{
  std::size_t numbers = 0;
  for (std::size_t at = 0; at < value.size();)
  {
    const std::size_t end = std::min(value.find(' ', at), value.size());
    const std::string token = value.substr(at, end - at);
    char* stop = nullptr;
    const double number = std::strtod(token.c_str(), &stop);
    if (token.empty() || *stop != '\0' || !std::isfinite(number))
      return std::nullopt;
    ++numbers;
    at = end + 1;
  }
  if (numbers != 6)
    return std::nullopt;
  sdf::Param param("pose", "pose", "0 0 0 0 0 0", true);
  ignition::math::Pose3d pose;
  if (!param.SetFromString(value) || !param.Get(pose))
    return std::nullopt;
  return pose;
}

/// True when `name` occurs in `text` as a whole value (an attribute's or an element's, or a scope before "::")
/// anywhere outside the spans in `skip`.
bool namedElsewhere(const std::string& text, const std::string& name,
                    const std::vector<std::pair<std::size_t, std::size_t>>& skip)
{
  const auto before_ok = [](char c)
  { return c == '>' || c == '"' || c == '\'' || std::isspace(static_cast<unsigned char>(c)); };
  const auto after_ok = [&text](std::size_t at)
  {
    if (at >= text.size())
      return true;
    const char c = text[at];
    return c == '<' || c == '"' || c == '\'' || std::isspace(static_cast<unsigned char>(c)) ||
           text.compare(at, 2, "::") == 0;
  };
  for (std::size_t at = text.find(name); at != std::string::npos; at = text.find(name, at + 1))
  {
    bool skipped = false;
    for (const auto& [begin, end] : skip)
      skipped = skipped || (at >= begin && at < end);
    if (!skipped && at > 0 && before_ok(text[at - 1]) && after_ok(at + name.size()))
      return true;
  }
  return false;
}

/// True when a model's <static> says so, as sdformat's bool parameter reads it.
bool isStatic(const std::string& text, const XmlScan& scan, const std::vector<int>& children)
{
  for (int c : children)
    if (scan.elements[std::size_t(c)].name == "static")
    {
      std::string value = collapsedText(text, scan.elements[std::size_t(c)]);
      for (char& ch : value)
        ch = char(std::tolower(static_cast<unsigned char>(ch)));
      return value == "true" || value == "1";
    }
  return false;
}

/// A model that holds only one <include>, its <static> and a <pose> with no attribute but an
/// empty frame or relative_to (relative to its parent, as sdformat reads it).
std::optional<Wrapper> readWrapper(const std::string& text, const XmlScan& scan, int model,
                                   const std::vector<int>& children)
{
  const auto attrs = xmlAttributes(text, scan.elements[std::size_t(model)]);
  if (!attrs || attrs->size() != 1 || attrs->count("name") == 0 || attrs->at("name").empty() ||
      attrs->at("name").find(' ') != std::string::npos)
    return std::nullopt;
  Wrapper wrapper;
  wrapper.name = attrs->at("name");
  std::set<std::string> seen;
  for (int c : children)
  {
    const XmlElementSpan& child = scan.elements[std::size_t(c)];
    if (!seen.insert(child.name).second)
      return std::nullopt;
    if (child.name == "include")
      continue;
    if ((child.name != "static" && child.name != "pose") || child.has_children)
      return std::nullopt;
    const auto child_attrs = xmlAttributes(text, child);
    if (!child_attrs)
      return std::nullopt;
    for (const auto& [name, value] : *child_attrs)
      if (child.name != "pose" || (name != "frame" && name != "relative_to") || !value.empty())
        return std::nullopt;
    if (child.name == "pose")
    {
      const std::optional<ignition::math::Pose3d> pose = readPose(collapsedText(text, child));
      if (!pose)
        return std::nullopt;
      wrapper.pose = *pose;
    }
  }
  return seen.count("include") ? std::optional<Wrapper>(wrapper) : std::nullopt;
}

}  // namespace

std::shared_ptr<const ParsedSdf> ParsedModelFiles::get(const std::string& file, const std::string& text,
                                                       const GazeboPaths& paths)
{
  const auto known = parsed_.find(file);
  if (known != parsed_.end())
    return known->second;
  // Only a kept parse needs its key; the search folders are the same for the whole load.
  if (keep_ && folders_key_.empty())
    folders_key_ = foldersKey(paths);
  const std::string key = keep_ ? file + '\n' + folders_key_ : std::string();
  std::map<std::string, KeptFile>& kept = keptFiles();
  const auto kept_entry = keep_ ? kept.find(key) : kept.end();
  std::shared_ptr<const ParsedSdf> parsed;
  if (kept_entry != kept.end() && kept_entry->second.text == text)
  {
    parsed = kept_entry->second.parsed;
  }
  else
  {
    auto fresh = std::make_shared<ParsedSdf>();
    try
    {
      parseSdfFile(file, paths, *fresh);
      const bool clean = fresh->errors.empty() && fresh->faults.empty() && fresh->files == 1 &&
                         fresh->root.Model() != nullptr && fresh->root.WorldCount() == 0;
      parsed = clean ? std::move(fresh) : nullptr;
    }
    catch (const ModelLoadError&)
    {
      parsed = nullptr;  // sdformat says why when it reads the file inside the world
    }
  }
  parsed_[file] = parsed;
  if (keep_)
  {
    kept[key] = KeptFile{ text, parsed, ++useCounter() };
    while (kept.size() > MAX_KEPT_FILES)
    {
      auto oldest = kept.begin();
      for (auto it = kept.begin(); it != kept.end(); ++it)
        oldest = it->second.used < oldest->second.used ? it : oldest;
      kept.erase(oldest);
    }
  }
  return parsed;
}

void releaseKeptModelFiles()
{
  keptFiles().clear();
}

std::map<int, std::string> detachIncludes(const SdfSourceFiles& sources, const GazeboPaths& paths,
                                          ParsedModelFiles& files, DetachedIncludes& detached)
{
  detached = DetachedIncludes();
  const std::string world_file = sources.world();
  const std::string& text = sources.text(world_file);
  const XmlScan& scan = sources.scan(world_file);
  const std::vector<std::vector<int>> children = childrenOf(scan);
  const std::size_t count = scan.elements.size();

  std::map<int, std::string> targets;  // <include> -> its SDF file ("" for another kind)
  for (const SdfSourceFiles::WorldInclude& include : sources.worldIncludes())
    targets[include.element] = include.target;
  detached.world_includes = targets.size();

  // Scoped names of the first world ("") and of the models under it through models only.
  std::vector<std::optional<std::string>> scoped(count);
  std::map<std::string, int> scope_count;
  int world = -1;  // the first <world>
  for (std::size_t e = 0; e < count; ++e)
  {
    const XmlElementSpan& element = scan.elements[e];
    const int parent = element.parent;
    if (element.name == "world" && world < 0 && parent >= 0 && scan.elements[std::size_t(parent)].name == "sdf")
    {
      world = int(e);
      scoped[e] = std::string();
    }
    else if (element.name == "model" && parent >= 0 && scoped[std::size_t(parent)])
    {
      const auto attrs = xmlAttributes(text, element);
      if (attrs && attrs->count("name") && !attrs->at("name").empty())
      {
        const std::string& outer = *scoped[std::size_t(parent)];
        scoped[e] = outer.empty() ? attrs->at("name") : outer + "::" + attrs->at("name");
        ++scope_count[*scoped[e]];
      }
    }
  }

  // Spans where a model's name is no reference to it: its own <include> and the <state>s.
  std::vector<std::pair<std::size_t, std::size_t>> states;
  for (const XmlElementSpan& element : scan.elements)
    if (element.name == "state")
      states.emplace_back(element.begin, element.end);
  const std::string STAND_IN = "map_builder_included_model";
  const bool stand_in_free = text.find(STAND_IN) == std::string::npos;

  struct Parent
  {
    DetachedIncludes::Group group;
    std::vector<int> elements;
    std::map<std::string, int> name_count;
    bool names_known = true;
  };
  std::map<int, Parent> parents;  // by element: the world and the models holding includes
  std::map<int, std::string> chosen;
  for (std::size_t p = 0; p < count; ++p)
  {
    if (!scoped[p])
      continue;
    const bool is_world = scan.elements[p].name == "world";
    const bool has_include = std::any_of(children[p].begin(), children[p].end(),
                                         [&scan](int c) { return scan.elements[std::size_t(c)].name == "include"; });
    if ((!has_include && !is_world) || (!is_world && scope_count[*scoped[p]] != 1))
      continue;

    // The parent's children: their names, and what each include is.
    struct Entry
    {
      int element = -1;
      bool include = false;
      bool model = false;      ///< sdformat makes a model of it
      bool candidate = false;  ///< an include the loader may place
      std::string name;        ///< "" when unknown
      std::optional<ignition::math::Pose3d> pose;
    };
    std::vector<Entry> entries;
    std::map<std::string, int> name_count;
    bool names_known = true;
    bool keeps_a_body = false;  // a link or a model sdformat reads stays in the parent
    for (int c : children[p])
    {
      const XmlElementSpan& element = scan.elements[std::size_t(c)];
      Entry entry;
      entry.element = c;
      if (element.name == "include")
      {
        entry.include = true;
        const auto target = targets.find(c);
        if (target == targets.end())
        {
          names_known = false;  // no URI: sdformat's own error
          entries.push_back(entry);
          continue;
        }
        const IncludeChildren own = readIncludeChildren(text, scan, children[std::size_t(c)]);
        IncludedFile file;
        if (!target->second.empty())
          file = readIncludedFile(sources.text(target->second), sources.scan(target->second));
        entry.model = target->second.empty() || file.has_model;  // a URDF becomes a model too
        entry.name = own.name >= 0 ? collapsedText(text, scan.elements[std::size_t(own.name)]) : file.model_name;
        names_known = names_known && !entry.name.empty();
        entry.candidate = own.plain && hasNoAttributes(text, element) && !target->second.empty() && file.model_only &&
                          !sources.needsMoreThanItself(target->second) && !entry.name.empty() &&
                          entry.name.find(' ') == std::string::npos;
        if (entry.candidate && own.pose >= 0)
        {
          entry.pose = readPose(collapsedText(text, scan.elements[std::size_t(own.pose)]));
          entry.candidate = entry.pose.has_value();
        }
      }
      else
      {
        entry.model = element.name == "model";
        keeps_a_body = keeps_a_body || element.name == "model" || element.name == "link";
        const auto attrs = xmlAttributes(text, element);
        if (attrs && attrs->count("name"))
          entry.name = attrs->at("name");
      }
      if (!entry.name.empty())
        ++name_count[entry.name];
      entries.push_back(entry);
    }

    DetachedIncludes::Group group;
    std::vector<int> group_elements;  // the element of each entry of group.order
    bool placed_any = false;
    for (const Entry& entry : entries)
    {
      if (entry.include && entry.candidate && names_known && name_count[entry.name] == 1 &&
          (is_world || keeps_a_body || stand_in_free))
      {
        const XmlElementSpan& element = scan.elements[std::size_t(entry.element)];
        std::vector<std::pair<std::size_t, std::size_t>> skip = states;
        skip.emplace_back(element.begin, element.end);
        const std::string& file = targets.at(entry.element);
        if (!namedElsewhere(text, entry.name, skip))
        {
          std::shared_ptr<const ParsedSdf> parsed = files.get(file, sources.text(file), paths);
          if (parsed)
          {
            group.order.push_back(int(detached.includes.size()));
            group_elements.push_back(entry.element);
            detached.includes.push_back(DetachedInclude{ file, entry.name, entry.pose, std::move(parsed) });
            chosen[entry.element] = "";
            placed_any = true;
            continue;
          }
        }
      }
      if (entry.model)
      {
        group.order.push_back(-1);
        group_elements.push_back(entry.element);
        ++group.sdformat_models;
      }
      keeps_a_body = keeps_a_body || entry.model;
    }
    parents[p] = Parent{ group, group_elements, name_count, names_known };
    if (!placed_any)
      continue;
    if (!is_world && !keeps_a_body && !isStatic(text, scan, children[p]))
    {
      // The first placed include of this model makes way for the stand-in link.
      for (const Entry& entry : entries)
        if (chosen.count(entry.element))
        {
          chosen[entry.element] = "<link name=\"" + STAND_IN + "\"/>";
          break;
        }
    }
  }

  // A world-level model that only wraps one placed include (with its <static> and <pose>) is
  // placed here too: sdformat then reads nothing of it.
  if (world >= 0 && parents.count(world))
  {
    Parent& top = parents.at(world);
    for (std::size_t k = 0; k < top.group.order.size(); ++k)
    {
      const int p = top.elements[k];
      if (top.group.order[k] >= 0 || !parents.count(p) || chosen.count(p))
        continue;
      const Parent& inner = parents.at(p);
      if (inner.group.order.size() != 1 || inner.group.order[0] < 0)
        continue;
      const std::optional<Wrapper> wrapper = readWrapper(text, scan, p, children[std::size_t(p)]);
      if (!wrapper || !top.names_known || top.name_count[wrapper->name] != 1)
        continue;
      const XmlElementSpan& element = scan.elements[std::size_t(p)];
      std::vector<std::pair<std::size_t, std::size_t>> skip = states;
      skip.emplace_back(element.begin, element.end);
      if (namedElsewhere(text, wrapper->name, skip))
        continue;
      const int placed = inner.group.order[0];
      detached.includes[std::size_t(placed)].wrapper = wrapper;
      chosen.erase(inner.elements[0]);
      chosen[p] = "";
      top.group.order[k] = placed;
      --top.group.sdformat_models;
      parents.erase(p);
    }
  }
  for (auto& [p, parent] : parents)
    if (std::any_of(parent.group.order.begin(), parent.group.order.end(), [](int entry) { return entry >= 0; }))
      detached.groups[*scoped[std::size_t(p)]] = std::move(parent.group);
  return chosen;
}

}  // namespace detail
}  // namespace map_builder::core
