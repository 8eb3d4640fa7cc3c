#pragma once

// Private to src/loaders (and its tests): the packages on ROS_PACKAGE_PATH, crawled as rospack crawls.

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace map_builder::core
{
namespace detail
{
/// One package on ROS_PACKAGE_PATH, with the paths its manifest exports to gazebo_ros.
struct RosPackage
{
  std::string name;
  std::string dir;
  /// `<export><gazebo_ros gazebo_model_path="..."/>`, `${prefix}` replaced by `dir`, split at ':'.
  std::vector<std::string> gazebo_model_paths;
  /// `<export><gazebo_ros gazebo_media_path="..."/>`, likewise (they extend GAZEBO_RESOURCE_PATH).
  std::vector<std::string> gazebo_media_paths;
};

/// The packages below the folders of a ROS_PACKAGE_PATH value, by name.
struct RosPackages
{
  std::map<std::string, RosPackage> by_name;
  std::vector<const RosPackage*> in_order;  ///< crawl order: folders of the path in order, then depth first
};

/**
 * The packages on `ros_package_path` (':'-separated folders, in order), crawled as rospack 1.x
 * crawls them (ros/rospack src/rospack.cpp, Rosstackage::crawlDetail() and addStackage()), each
 * folder in turn:
 *  - a folder holding a regular file CATKIN_IGNORE is skipped, with everything below it;
 *  - a folder holding a regular file manifest.xml (rosbuild) is a package named after the folder,
 *    else one holding a regular file package.xml is a package named by its <name> (white space
 *    collapsed, as rospack's TinyXML-2 reads it); a package folder is not entered;
 *  - a metapackage (`<export><metapackage/>`) is no package to rospack (`rospack find` fails,
 *    `rosstack find` finds it): it is left out and not entered either;
 *  - a folder holding a regular file rospack_nosubdirs is not entered;
 *  - other folders are entered, their sub-folders whose names start with '.' skipped, to a depth of
 *    1000 folders as rospack's MAX_CRAWL_DEPTH; symbolic links to folders are followed;
 *  - the first package of a name wins (a folder earlier on the path before a later one).
 * Where rospack's answer would depend on chance or break, the crawl decides instead: sub-folders
 * are entered in name order (rospack takes the file system's listing order, which decides between
 * two packages of one name below one folder); a folder met twice through links is entered once
 * (rospack loops until its depth limit and then fails every lookup); a package.xml that cannot be
 * parsed or names no package gives a package named after its folder (rospack fails every lookup).
 * Each value of the path is crawled once and cached; `recrawl` crawls again and replaces the cache.
 */
std::shared_ptr<const RosPackages> rosPackages(const std::string& ros_package_path, bool recrawl = false);

}  // namespace detail
}  // namespace map_builder::core
