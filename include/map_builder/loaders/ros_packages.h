#pragma once

#include <string>

namespace map_builder::core
{
/**
 * The folder of the ROS package `name` on ROS_PACKAGE_PATH, found by the rules of rospack (what
 * `rospack find` and ros::package::getPath() answer), or "" when there is none. The one package
 * resolver of map_builder: the ROS layer's package:// model paths, and the package:// and model://
 * URIs of worlds and robots, all go through the same crawl (see detail::rosPackages() for the rules).
 * Like rospack, a name missing from the cached crawl makes it crawl again before answering "".
 */
std::string findRosPackage(const std::string& name);

}  // namespace map_builder::core
