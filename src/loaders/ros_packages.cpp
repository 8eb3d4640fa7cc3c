// The ROS packages on ROS_PACKAGE_PATH, found by rospack's rules (ros/rospack src/rospack.cpp).
// Not through librospack or roslib: the core stays free of ROS so that the ROS 2 node and the Python
// module, where neither exists, resolve package:// exactly as the ROS 1 node does.

#include "map_builder/loaders/ros_packages.h"

#include <sys/stat.h>
#include <tinyxml2.h>

#include <algorithm>
#include <filesystem>
#include <mutex>
#include <set>
#include <utility>

#include "loaders/internal/loaders_internal.h"
#include "loaders/internal/ros_packages.h"
#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
namespace fs = std::filesystem;

/// rospack's MAX_CRAWL_DEPTH: the search path's own folders are at depth 1.
constexpr int MAX_CRAWL_DEPTH = 1000;

/// rospack tests every marker file with is_regular_file(): a folder or a dangling link of that name is no marker.
bool isRegularFile(const fs::path& path)
{
  std::error_code error;
  return fs::is_regular_file(path, error);
}

/// `${prefix}` replaced by the package folder, then split at ':' (as rospack plugins expands it).
std::vector<std::string> expandExport(std::string value, const std::string& prefix)
{
  for (std::size_t at = value.find("${prefix}"); at != std::string::npos; at = value.find("${prefix}", at))
  {
    value.replace(at, 9, prefix);
    at += prefix.size();
  }
  return splitNonEmpty(value, ':');
}

/**
 * Reads the package in `dir` from its `manifest` (manifest.xml or package.xml): its name (package.xml's
 * <name>, else the folder's) and its gazebo_ros exports. Returns false for a metapackage, which rospack
 * does not count as a package.
 */
bool readPackage(const fs::path& dir, const char* manifest, RosPackage& package)
{
  package.dir = dir.string();
  package.name = dir.filename().string();
  const bool wet = std::string(manifest) == "package.xml";
  // rospack reads manifests with TinyXML-2 collapsing white space, so "<name> pkg </name>" names pkg.
  tinyxml2::XMLDocument document(true, tinyxml2::COLLAPSE_WHITESPACE);
  if (document.LoadFile((dir / manifest).c_str()) != tinyxml2::XML_SUCCESS)
    return true;
  // rospack takes the root element whatever its tag.
  const tinyxml2::XMLElement* root = document.RootElement();
  if (root == nullptr)
    return true;
  const tinyxml2::XMLElement* name = root->FirstChildElement("name");
  if (wet && name != nullptr && name->GetText() != nullptr && *name->GetText() != '\0')
    package.name = name->GetText();
  for (const tinyxml2::XMLElement* exports = root->FirstChildElement("export"); exports != nullptr;
       exports = exports->NextSiblingElement("export"))
  {
    if (wet && exports->FirstChildElement("metapackage") != nullptr)
      return false;
    for (const tinyxml2::XMLElement* entry = exports->FirstChildElement("gazebo_ros"); entry != nullptr;
         entry = entry->NextSiblingElement("gazebo_ros"))
    {
      if (const char* models = entry->Attribute("gazebo_model_path"))
        for (const std::string& path : expandExport(models, package.dir))
          addUnique(package.gazebo_model_paths, path);
      if (const char* media = entry->Attribute("gazebo_media_path"))
        for (const std::string& path : expandExport(media, package.dir))
          addUnique(package.gazebo_media_paths, path);
    }
  }
  return true;
}

/// rospack's crawl of one folder (Rosstackage::crawlDetail()): depth first, a package folder ends the descent.
void crawl(const fs::path& dir, int depth, std::set<std::pair<dev_t, ino_t>>& seen, std::vector<RosPackage>& found)
{
  struct stat info;
  if (depth > MAX_CRAWL_DEPTH || stat(dir.c_str(), &info) != 0 || !S_ISDIR(info.st_mode) ||
      !seen.insert({ info.st_dev, info.st_ino }).second)
    return;
  if (isRegularFile(dir / "CATKIN_IGNORE"))
    return;
  // rospack looks for its own manifest first: a folder with both is a rosbuild package.
  for (const char* manifest : { "manifest.xml", "package.xml" })
  {
    if (isRegularFile(dir / manifest))
    {
      RosPackage package;
      if (readPackage(dir, manifest, package))
        found.push_back(std::move(package));
      return;
    }
  }
  if (isRegularFile(dir / "rospack_nosubdirs"))
    return;
  std::vector<fs::path> children;
  std::error_code error;
  for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error))
  {
    const std::string name = it->path().filename().string();
    if (!name.empty() && name[0] != '.')
      children.push_back(it->path());
  }
  std::sort(children.begin(), children.end());
  for (const fs::path& child : children)
    crawl(child, depth + 1, seen, found);
}

}  // namespace

std::shared_ptr<const RosPackages> rosPackages(const std::string& ros_package_path, bool recrawl)
{
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const RosPackages>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto cached = cache.find(ros_package_path);
  if (cached != cache.end() && !recrawl)
    return cached->second;

  std::vector<RosPackage> found;
  std::set<std::pair<dev_t, ino_t>> seen;
  for (const std::string& root : splitNonEmpty(ros_package_path, ':'))
    crawl(root, 1, seen, found);
  auto packages = std::make_shared<RosPackages>();
  for (RosPackage& package : found)
  {
    auto inserted = packages->by_name.emplace(package.name, std::move(package));
    if (inserted.second)
      packages->in_order.push_back(&inserted.first->second);
  }
  cache[ros_package_path] = packages;
  return packages;
}

}  // namespace detail

std::string findRosPackage(const std::string& name)
{
  const std::string ros_package_path = detail::environmentVariable("ROS_PACKAGE_PATH");
  // rospack's findWithRecrawl(): a name the cached crawl lacks may be a package made since.
  for (const bool recrawl : { false, true })
  {
    const std::shared_ptr<const detail::RosPackages> packages = detail::rosPackages(ros_package_path, recrawl);
    const auto found = packages->by_name.find(name);
    if (found != packages->by_name.end())
      return found->second.dir;
  }
  return "";
}

}  // namespace map_builder::core
