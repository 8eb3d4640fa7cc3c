// map_builder_saver DIR BASENAME [TIMEOUT_S]: waits for the latched `map` and `octomap_binary`
// topics and writes DIR/BASENAME.pgm + .yaml (as map_saver does) and DIR/BASENAME.bt (as
// octomap_saver does). Exits 0 when every file is written, 1 otherwise.
#include <nav_msgs/OccupancyGrid.h>
#include <octomap_msgs/Octomap.h>
#include <octomap_msgs/conversions.h>
#include <ros/ros.h>

#include <iostream>
#include <memory>

#include "map_builder/io/map_files.h"
#include "map_builder/ros/msg_conversions.h"
#include "map_builder/util/errors.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "map_builder_saver", ros::init_options::AnonymousName);
  if (argc < 3)
  {
    std::cerr << "usage: map_builder_saver DIR BASENAME [TIMEOUT_S]\n";
    return 2;
  }
  const std::string base = std::string(argv[1]) + "/" + argv[2];
  const double timeout_s = argc > 3 ? std::stod(argv[3]) : 60.0;

  ros::NodeHandle nh;
  nav_msgs::OccupancyGridConstPtr map;
  octomap_msgs::OctomapConstPtr octomap;
  ros::Subscriber map_sub =
      nh.subscribe<nav_msgs::OccupancyGrid>("map", 1, [&](const nav_msgs::OccupancyGridConstPtr& msg) { map = msg; });
  ros::Subscriber octomap_sub = nh.subscribe<octomap_msgs::Octomap>(
      "octomap_binary", 1, [&](const octomap_msgs::OctomapConstPtr& msg) { octomap = msg; });
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while ((!map || !octomap) && ros::ok() && ros::WallTime::now() < deadline)
  {
    ros::spinOnce();
    ros::WallDuration(0.02).sleep();
  }
  if (!map || !octomap)
  {
    std::cerr << "map_builder_saver: no " << (map ? "octomap_binary" : "map") << " message within " << timeout_s
              << " s on " << nh.resolveName(map ? "octomap_binary" : "map") << "\n";
    return 1;
  }
  try
  {
    map_builder::core::GridSpec spec;
    spec.origin_x = map->info.origin.position.x;
    spec.origin_y = map->info.origin.position.y;
    spec.grid_size = map->info.resolution;
    spec.grid_number_x = std::int16_t(map->info.width);
    spec.grid_number_y = std::int16_t(map->info.height);
    spec.grid_number_z_hi = 1;
    std::vector<std::uint8_t> cells(map->data.size());
    for (std::size_t i = 0; i < cells.size(); ++i)
      cells[i] = map->data[i] > 50 ? 1 : 0;
    for (const std::string& file : map_builder::core::writeMapServerFiles(base, spec, cells))
      std::cout << file << "\n";
    std::unique_ptr<octomap::AbstractOcTree> tree(octomap_msgs::msgToMap(*octomap));
    auto* octree = dynamic_cast<octomap::OcTree*>(tree.get());
    if (!octree)
      throw map_builder::core::MapBuilderError("octomap_binary did not hold an OcTree (id " + octomap->id + ")");
    map_builder::core::writeOctomapFile(base + ".bt", *octree, true);
    std::cout << base << ".bt\n";
  }
  catch (const std::exception& e)
  {
    std::cerr << "map_builder_saver: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
