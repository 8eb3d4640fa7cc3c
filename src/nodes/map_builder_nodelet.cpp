#include <nodelet/nodelet.h>

#include <csignal>
#include <memory>
#include <pluginlib/class_list_macros.hpp>

#include "map_builder/build/map_building.h"
#include "map_builder/ros/map_builder_server.h"

namespace map_builder
{
/// The nodelet: builds MapBuilderServer on the manager's multi-threaded handles.
class MapBuilderNodelet : public nodelet::Nodelet
{
  void onInit() override
  {
    // A file-size limit must fail an archive write (EFBIG), not kill the whole manager.
    std::signal(SIGXFSZ, SIG_IGN);
    // Freed build buffers stay in the process for the next set_grid (see map_building.h).
    map_builder::core::keepFreedMemoryForReuse();
    try
    {
      server_.reset(new MapBuilderServer(getMTNodeHandle(), getMTPrivateNodeHandle()));
    }
    catch (const std::exception& e)
    {
      NODELET_ERROR_STREAM("map_builder not started: " << e.what());
    }
  }

  std::unique_ptr<MapBuilderServer> server_;
};

}  // namespace map_builder

PLUGINLIB_EXPORT_CLASS(map_builder::MapBuilderNodelet, nodelet::Nodelet)
