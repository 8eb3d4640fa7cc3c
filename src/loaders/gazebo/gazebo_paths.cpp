#include "loaders/gazebo/internal/gazebo_paths.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <utility>

#include "loaders/gazebo/internal/fuel_cache.h"
#include "loaders/gazebo/internal/sdf_loader.h"
#include "loaders/internal/load_inputs.h"
#include "loaders/internal/loaders_internal.h"
#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
namespace fs = std::filesystem;

bool pathExists(const fs::path& path)
{
  std::error_code error;
  return fs::exists(path, error);
}

bool isDirectory(const fs::path& path)
{
  std::error_code error;
  return fs::is_directory(path, error);
}

/// Gazebo's own install folders, /usr/share/gazebo-11 and the like (its setup.sh puts them first).
std::vector<std::string> gazeboShareDirs()
{
  std::vector<std::string> dirs;
  std::error_code error;
  for (fs::directory_iterator it("/usr/share", error), end; !error && it != end; it.increment(error))
  {
    const std::string name = it->path().filename().string();
    if (name.compare(0, 6, "gazebo") == 0 && name.find("ros") == std::string::npos && isDirectory(it->path()))
      dirs.push_back(it->path().string());
  }
  std::sort(dirs.begin(), dirs.end());
  return dirs;
}

/// A file in `dir` whose name equals `name` but for letter case, or "".
std::string caseVariant(const fs::path& dir, const std::string& name)
{
  std::error_code error;
  const std::string wanted = toLower(name);
  for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error))
  {
    const std::string candidate = it->path().filename().string();
    if (candidate != name && toLower(candidate) == wanted)
      return it->path().string();
  }
  return "";
}

/// For a path that does not exist: the same path with some elements in another letter case, or "".
std::string caseInsensitiveMatch(const fs::path& path)
{
  fs::path resolved = path.root_path();
  for (const fs::path& element : path.relative_path())
  {
    const std::string name = element.string();
    if (pathExists(resolved / name))
      resolved /= name;
    else
    {
      const std::string variant = caseVariant(resolved, name);
      if (variant.empty())
        return "";
      resolved = variant;
    }
  }
  return resolved.string();
}

}  // namespace

const std::string& standInModelDir()
{
  // Written by map_builder from Gazebo's description of the two models (gazebo_models' sun and
  // ground_plane): only what a map needs, the geometry and the names.
  struct StandIns
  {
    std::string dir;
    StandIns()
    {
      std::error_code error;
      std::string pattern = (fs::temp_directory_path(error) / "map_builder_gazebo_models_XXXXXX").string();
      if (error || mkdtemp(&pattern[0]) == nullptr)
        return;
      const std::string config =
          "<?xml version=\"1.0\"?>\n<model>\n  <name>NAME</name>\n  <version>1.0</version>\n"
          "  <sdf version=\"1.6\">model.sdf</sdf>\n  <description>map_builder's stand-in for "
          "Gazebo's model://NAME</description>\n</model>\n";
      auto configFor = [&config](const std::string& name)
      {
        std::string text = config;
        for (std::size_t at = text.find("NAME"); at != std::string::npos; at = text.find("NAME", at + name.size()))
          text.replace(at, 4, name);
        return text;
      };
      const std::string sun =
          "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">\n  <light type=\"directional\" name=\"sun\">\n"
          "    <cast_shadows>true</cast_shadows>\n    <pose>0 0 10 0 0 0</pose>\n"
          "    <diffuse>0.8 0.8 0.8 1</diffuse>\n    <specular>0.2 0.2 0.2 1</specular>\n"
          "    <direction>-0.5 0.1 -0.9</direction>\n  </light>\n</sdf>\n";
      const std::string plane = "<geometry><plane><normal>0 0 1</normal><size>100 100</size></plane></geometry>";
      const std::string ground =
          "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">\n  <model name=\"ground_plane\">\n"
          "    <static>true</static>\n    <link name=\"link\">\n"
          "      <collision name=\"collision\">" +
          plane + "</collision>\n      <visual name=\"visual\">" + plane +
          "</visual>\n    </link>\n  </model>\n</sdf>\n";
      const std::vector<std::pair<std::string, std::string>> files = {
        { "sun/model.config", configFor("sun") },
        { "sun/model.sdf", sun },
        { "ground_plane/model.config", configFor("ground_plane") },
        { "ground_plane/model.sdf", ground },
      };
      for (const auto& file : files)
      {
        const fs::path path = fs::path(pattern) / file.first;
        fs::create_directories(path.parent_path(), error);
        std::ofstream out(path, std::ios::binary);
        out << file.second;
        out.close();
        if (error || !out)
        {
          fs::remove_all(pattern, error);
          return;
        }
      }
      dir = pattern;
    }
    ~StandIns()
    {
      std::error_code ignored;
      if (!dir.empty())
        fs::remove_all(dir, ignored);
    }
  };
  static const StandIns stand_ins;
  return stand_ins.dir;
}

GazeboPaths::GazeboPaths(const std::string& world_dir)
  : world_dir_(world_dir)
  , packages_(rosPackages(environmentVariable("ROS_PACKAGE_PATH")))
  , fuel_cache_dirs_(fuelCacheRoots())
{
  const std::vector<std::string> share = gazeboShareDirs();
  const std::string home = environmentVariable("HOME");
  if (!home.empty())
    addUnique(model_dirs_, home + "/.gazebo/models");
  for (const std::string& dir : share)
    if (isDirectory(fs::path(dir) / "models"))
      addUnique(model_dirs_, dir + "/models");
  for (const std::string& dir : splitNonEmpty(environmentVariable("GAZEBO_MODEL_PATH"), ':'))
    addUnique(model_dirs_, dir);
  for (const RosPackage* package : packages_->in_order)
    for (const std::string& dir : package->gazebo_model_paths)
      addUnique(model_dirs_, dir);
  for (const std::string& dir : splitNonEmpty(environmentVariable("SDF_PATH"), ':'))
    addUnique(model_dirs_, dir);
  addUnique(model_dirs_, world_dir_);
  addUnique(model_dirs_, standInModelDir());

  for (const std::string& dir : share)
    addUnique(resource_dirs_, dir);
  for (const std::string& dir : splitNonEmpty(environmentVariable("GAZEBO_RESOURCE_PATH"), ':'))
    addUnique(resource_dirs_, dir);
  for (const RosPackage* package : packages_->in_order)
    for (const std::string& dir : package->gazebo_media_paths)
      addUnique(resource_dirs_, dir);
  // The exports above are folders of the search: the manifests that name them are read for it.
  for (const RosPackage* package : packages_->in_order)
    if (!package->gazebo_model_paths.empty() || !package->gazebo_media_paths.empty())
      recordFileRead(package->dir + "/package.xml");
  snapshotFolders();
}

GazeboPaths::GazeboPaths(const GazeboFolders& folders)
  : world_dir_(folders.world_dir), model_dirs_(folders.model_dirs), resource_dirs_(folders.resource_dirs)
{
  auto packages = std::make_shared<RosPackages>();
  for (const auto& [name, dir] : folders.packages)
  {
    RosPackage& package = packages->by_name[name];
    package.name = name;
    package.dir = dir;
  }
  for (const auto& entry : packages->by_name)
    packages->in_order.push_back(&entry.second);
  packages_ = packages;
  for (const std::string& dir : folders.fuel_cache_dirs)
    fuel_cache_dirs_.emplace_back(dir);
  snapshotFolders();
}

void GazeboPaths::snapshotFolders()
{
  auto folders = std::make_shared<GazeboFolders>();
  folders->world_dir = world_dir_;
  folders->model_dirs = model_dirs_;
  folders->resource_dirs = resource_dirs_;
  for (const auto& entry : packages_->by_name)
    folders->packages.emplace_back(entry.first, entry.second.dir);
  for (const fs::path& dir : fuel_cache_dirs_)
    folders->fuel_cache_dirs.push_back(dir.string());
  folders_ = folders;
}

std::string GazeboPaths::findResource(const std::string& name, std::string& searched) const
{
  searched.clear();
  for (const std::string& dir : resource_dirs_)
  {
    for (const char* suffix : { "", "models", "media/models", "Media/models" })
    {
      const fs::path candidate = fs::path(dir) / suffix / name;
      if (pathExists(candidate))
        return candidate.lexically_normal().string();
    }
    searched += (searched.empty() ? "" : ", ") + dir;
  }
  return "";
}

std::string GazeboPaths::resolve(const std::string& uri, const std::string& file_dir, std::string& searched) const
{
  const std::string found = lookUp(uri, file_dir, searched);
  recordResolution({ folders_, uri, file_dir, found, found.empty() ? searched : "" });
  // What the caller reads next: a file, or a model folder through its model.config (as sdformat and Gazebo do).
  if (!found.empty())
    recordFileRead(isDirectory(found) ? found + "/model.config" : found);
  return found;
}

std::string GazeboPaths::lookUp(const std::string& uri, const std::string& file_dir, std::string& searched) const
{
  searched.clear();
  std::vector<fs::path> tried;
  auto first = [&tried](const std::vector<fs::path>& candidates) -> std::string
  {
    for (const fs::path& candidate : candidates)
    {
      if (pathExists(candidate))
        return candidate.lexically_normal().string();
      tried.push_back(candidate.lexically_normal());
    }
    return "";
  };
  auto join = [](const std::vector<std::string>& dirs)
  {
    std::string text;
    for (const std::string& dir : dirs)
      text += (text.empty() ? "" : ", ") + dir;
    return text.empty() ? std::string("(none)") : text;
  };
  // A name that differs only in letter case is the usual reason (a world written on a
  // case-insensitive file system); Gazebo does not find it either.
  auto caseHint = [&tried]() -> std::string
  {
    for (const fs::path& path : tried)
    {
      const std::string variant = caseInsensitiveMatch(path);
      if (!variant.empty())
        return " (" + variant + " exists, in another letter case)";
    }
    return "";
  };

  const std::size_t colon = uri.find("://");
  const std::string scheme = colon == std::string::npos ? "" : toLower(uri.substr(0, colon));
  std::string rest = colon == std::string::npos ? uri : uri.substr(colon + 3);
  std::string found;
  if (scheme == "model" || scheme == "package")
  {
    // model:///NAME/rest is model://NAME/rest: Gazebo appends the part after "://" to each folder.
    rest.erase(0, rest.find_first_not_of('/'));
    const std::size_t slash = rest.find('/');
    const std::string name = rest.substr(0, slash);
    const std::string inner = slash == std::string::npos ? "" : rest.substr(slash + 1);
    const auto package = packages_->by_name.find(name);
    const bool has_package = package != packages_->by_name.end();
    auto inPackage = [&]() { return has_package ? first({ fs::path(package->second.dir) / inner }) : std::string(); };
    if (scheme == "package")
      found = inPackage();
    if (found.empty())
    {
      std::vector<fs::path> candidates;
      for (const std::string& dir : model_dirs_)
        candidates.push_back(fs::path(dir) / rest);
      found = first(candidates);
    }
    if (found.empty() && scheme == "model")
      found = inPackage();
    if (found.empty())
      searched = "looked for " + detail::quoted(rest) + " in " + join(model_dirs_) +
                 (has_package ? " and in ROS package " + detail::quoted(name) + " (" + package->second.dir + ")"
                              : "; no ROS package " + detail::quoted(name) + " on ROS_PACKAGE_PATH") +
                 caseHint();
    return found;
  }
  if (scheme == "http" || scheme == "https")
  {
    // A Fuel model, world or file, from the Fuel cache as gz-fuel-tools reads it (fuel_cache.h).
    if (!parseFuelUri(uri))
    {
      searched = "an " + scheme +
                 ":// URI that names no Fuel model, world or file is not supported: nothing is "
                 "downloaded";
      return "";
    }
    const FuelResolution fuel = resolveFuelUri(uri, fuel_cache_dirs_);
    if (!fuel.found())
      searched = fuel.reason;
    return fuel.found() ? fuel.path.lexically_normal().string() : std::string();
  }
  if (!scheme.empty() && scheme != "file")
  {
    searched = "the " + detail::quoted(scheme + "://") + " scheme is not supported: nothing is downloaded";
    return "";
  }
  if (rest.empty())
  {
    searched = "the URI names no file";
    return "";
  }
  if (fs::path(rest).is_absolute())
  {
    std::vector<fs::path> candidates = { rest };
    for (const std::string& dir : model_dirs_)
      candidates.push_back(fs::path(dir) / fs::path(rest).relative_path());
    found = first(candidates);
    if (found.empty())
      searched = "looked for " + clipped(rest) + ", also below " + join(model_dirs_) + caseHint();
    return found;
  }
  std::vector<std::string> near;  // the naming file's folder and the world's, each once
  for (const std::string& dir : { file_dir, world_dir_ })
    if (!dir.empty() && std::find(near.begin(), near.end(), dir) == near.end())
      near.push_back(dir);
  std::vector<fs::path> candidates;
  for (const std::string& dir : near)
    candidates.push_back(fs::path(dir) / rest);
  for (const std::string& dir : resource_dirs_)
    for (const char* suffix : { "", "models", "media/models", "Media/models" })
      candidates.push_back(fs::path(dir) / suffix / rest);
  found = first(candidates);
  if (found.empty())
    searched = "looked for " + detail::quoted(rest) + " in " + join(near) + ", then in the resource folders " +
               join(resource_dirs_) + " (each also under models/, media/models/ and Media/models/)" + caseHint();
  return found;
}

std::string resolveSdfUri(const std::string& uri, const std::string& file_dir, const std::string& world_dir,
                          std::string& searched)
{
  return GazeboPaths(world_dir).resolve(uri, file_dir, searched);
}

}  // namespace detail
}  // namespace map_builder::core
