#pragma once

// Private to src/loaders (and its tests): where Gazebo 11, started by gazebo_ros, finds what a world
// names. Read gazebo-classic gazebo/common/SystemPaths.cc (FindFileURI, FindFile: the model paths,
// GAZEBO_RESOURCE_PATH with its "models", "media/models" and "Media/models" suffixes) and
// gazebo_ros src/gazebo_ros_paths_plugin.cpp (the `gazebo_ros` exports of the packages it appends
// to those paths). The search order is written once, in GazeboPaths, and in doc/gazebo_worlds.md ("Where files are
// found").
//
// One decision differs on purpose: Gazebo also looks in its working directory (under roslaunch
// that is ~/.ros), so what it finds would depend on where it was started; map_builder never does,
// and relative URIs are looked up next to the SDF file that names them instead (as sdformat does).

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "loaders/internal/ros_packages.h"

namespace map_builder::core
{
namespace detail
{
/**
 * The folder holding Gazebo's two most-included models, written by map_builder for machines
 * without Gazebo's model database: `sun` (a directional light: no geometry) and `ground_plane`
 * (model "ground_plane", link "link", a <plane> collision and visual of normal (0, 0, 1) and size
 * 100 x 100 m at z = 0, as Gazebo's). Created once per process in the temporary directory and
 * removed at exit; "" if it cannot be created.
 */
const std::string& standInModelDir();

/**
 * The folders a GazeboPaths searches, as it found them: what the load cache keeps so that it can make
 * a load's lookups again without reading the environment or crawling ROS_PACKAGE_PATH.
 */
struct GazeboFolders
{
  std::string world_dir;
  std::vector<std::string> model_dirs;
  std::vector<std::string> resource_dirs;
  /// Every package on ROS_PACKAGE_PATH: name and folder, by name.
  std::vector<std::pair<std::string, std::string>> packages;
  std::vector<std::string> fuel_cache_dirs;

  bool operator==(const GazeboFolders& other) const
  {
    return world_dir == other.world_dir && model_dirs == other.model_dirs && resource_dirs == other.resource_dirs &&
           packages == other.packages && fuel_cache_dirs == other.fuel_cache_dirs;
  }
};

/**
 * Where Gazebo looks, read from the environment when constructed:
 *
 * model:// (and package:// after its package), in this order —
 *  1. ~/.gazebo/models (Gazebo's model database, first in Gazebo's own list),
 *  2. /usr/share/gazebo* /models (what Gazebo's setup.sh, sourced by gazebo_ros, puts first),
 *  3. GAZEBO_MODEL_PATH,
 *  4. the gazebo_model_path exports of the packages on ROS_PACKAGE_PATH,
 *  5. SDF_PATH, then the world file's folder (map_builder's additions),
 *  6. the built-in stand-ins for sun and ground_plane (standInModelDir()),
 *  7. a ROS package of that name (model://NAME/rest as <package NAME>/rest).
 *
 * file:// and plain relative URIs: the folder of the SDF file naming it, the world's folder, then
 * every resource folder R — /usr/share/gazebo*, GAZEBO_RESOURCE_PATH, the gazebo_media_path
 * exports — as R/x, R/models/x, R/media/models/x, R/Media/models/x. Absolute paths as they are,
 * then below each model folder (as Gazebo's FindFile). Never the working directory.
 *
 * http:// and https:// Fuel URIs (a model, a world or a file of either): in the Fuel cache
 * folders of fuelCacheRoots() (fuel_cache.h), as gz-fuel-tools finds them; nothing is downloaded.
 *
 * Every resolve() is recorded for the load cache (load_inputs.h), with the folders searched and,
 * for a file found, its content; so are the package.xml files whose gazebo_ros exports add folders.
 */
class GazeboPaths
{
public:
  /// `world_dir`: the folder of the world file ("" for a world name lookup).
  explicit GazeboPaths(const std::string& world_dir);
  /// The folders `folders` lists, as an earlier GazeboPaths found them (folders()).
  explicit GazeboPaths(const GazeboFolders& folders);

  /// Folders of steps 1 to 6 above, in order, each once.
  const std::vector<std::string>& modelDirs() const { return model_dirs_; }
  /// The resource folders, in order.
  const std::vector<std::string>& resourceDirs() const { return resource_dirs_; }
  /// The packages on ROS_PACKAGE_PATH.
  const RosPackages& packages() const { return *packages_; }
  /// The Fuel cache folders, in search order (fuelCacheRoots()).
  const std::vector<std::filesystem::path>& fuelCacheDirs() const { return fuel_cache_dirs_; }
  /// Every folder above, for GazeboPaths(const GazeboFolders&).
  const std::shared_ptr<const GazeboFolders>& folders() const { return folders_; }

  /**
   * Resolves a mesh or include URI to an existing path: `model://NAME/rest` (also written
   * `model:///NAME/rest`), `package://PKG/rest`, `file://` and plain paths, and Fuel URIs (a
   * model or world URI to its cached version folder), as above. `file_dir`
   * is the folder of the SDF file that names the URI. Returns "" when nothing exists; `searched`
   * then says where it looked (and names a file that differs only in letter case, which Gazebo
   * does not find either).
   */
  std::string resolve(const std::string& uri, const std::string& file_dir, std::string& searched) const;

  /// A relative file name (e.g. `worlds/empty.world`) in the resource folders, as gzserver finds
  /// the world it is given; "" if none holds it. `searched` lists the folders.
  std::string findResource(const std::string& name, std::string& searched) const;

private:
  std::string lookUp(const std::string& uri, const std::string& file_dir, std::string& searched) const;
  void snapshotFolders();

  std::string world_dir_;
  std::vector<std::string> model_dirs_;
  std::vector<std::string> resource_dirs_;
  std::shared_ptr<const RosPackages> packages_;
  std::vector<std::filesystem::path> fuel_cache_dirs_;
  std::shared_ptr<const GazeboFolders> folders_;
};

}  // namespace detail
}  // namespace map_builder::core
