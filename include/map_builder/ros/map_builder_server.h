#pragma once

#include <map_builder/FitGrid.h>
#include <map_builder/MapOutput.h>
#include <map_builder/ProbabilityGrid.h>
#include <map_builder/SaveMap.h>
#include <map_builder/SetGrid.h>
#include <nav_msgs/GetMap.h>
#include <nav_msgs/OccupancyGrid.h>
#include <octomap_msgs/GetOctomap.h>
#include <octomap_msgs/Octomap.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "map_builder/build/map_building.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/loaders/scene.h"
#include "map_builder/map_builder_config.h"

namespace map_builder
{
/**
 * All ROS state of map_builder: parameters, services, latched topics. The nodelet and the node
 * both run exactly this class (the node loads the nodelet).
 *
 * Threading contract:
 * - `set_grid`, `fit_grid`, `map_output` and `save_map` run one at a time on their own callback queue and
 *   spinner thread (build_queue_), so a long build never blocks `static_map` or `octomap_binary`,
 *   which run on the node handle's queue. A second `set_grid` waits for the first to finish.
 * - The model is loaded on worker_ at start-up (never in the constructor's thread, so onInit
 *   returns at once); build callbacks wait for it through waitForModel().
 * - What the read-only services answer with is an immutable snapshot (Published), swapped under
 *   published_mutex_ only after a build has fully succeeded and been published; readers copy the
 *   pointer through published() and never hold the lock while serialising.
 */
class MapBuilderServer
{
public:
  /// @param nh namespace of services and topics; @param pnh private parameters.
  /// @throws core::ParameterError for an invalid parameter (nothing is advertised then).
  MapBuilderServer(ros::NodeHandle nh, ros::NodeHandle pnh);
  ~MapBuilderServer();

  MapBuilderServer(const MapBuilderServer&) = delete;
  MapBuilderServer& operator=(const MapBuilderServer&) = delete;

private:
  /// The maps of the last successful set_grid, as served by the read-only services.
  struct Published
  {
    core::GridSpec spec;
    std_msgs::Header header;  ///< of the published messages
    nav_msgs::OccupancyGrid map;
    std::shared_ptr<const core::BuiltMaps> maps;  ///< the OctoMap payloads are served from here
  };

  bool onSetGrid(SetGrid::Request& request, SetGrid::Response& response);
  bool onFitGrid(FitGrid::Request& request, FitGrid::Response& response);
  bool onMapOutput(MapOutput::Request& request, MapOutput::Response& response);
  bool onSaveMap(SaveMap::Request& request, SaveMap::Response& response);
  bool onStaticMap(nav_msgs::GetMap::Request& request, nav_msgs::GetMap::Response& response);
  bool onGetOctomap(octomap_msgs::GetOctomap::Request& request, octomap_msgs::GetOctomap::Response& response);

  /// Worker: loads the model, then builds `initial_grid` if configured.
  void startUp();
  /// The loaded model; throws the load error if loading failed. Blocks while loading.
  std::shared_ptr<const core::LoadedModel> waitForModel();
  /// The grid `request` fits to the loaded model (waits for it). @throws its load error or the fit's.
  core::FittedGrid fitToModel(const core::GridFitRequest& request);
  /// Builds and publishes every map for `spec`; fills the response. Caller holds build_mutex_.
  void buildAndPublish(const core::GridSpec& spec, SetGrid::Response& response);
  /// The archived probabilities to publish for `spec`, if the archive settings and files give one.
  bool findReusableArchive(const core::GridSpec& spec, const std::string& model_name, ProbabilityGrid& out);

  std::shared_ptr<const Published> published() const;

  ros::NodeHandle nh_;
  ros::NodeHandle pnh_;
  const core::MapBuilderConfig config_;
  const std::vector<core::SceneEntry> scene_;  ///< map_model or map_models, paths resolved
  const std::string archive_path_;             ///< resolved probability_data_file
  const std::string archive_dir_;              ///< where map_output writes
  const bool archive_is_file_;                 ///< probability_data_file names a .map file

  ros::Publisher map_pub_, map_metadata_pub_, octomap_binary_pub_, octomap_full_pub_, grid_3d_pub_, map_offset_pub_,
      probability_pub_, markers_pub_;
  ros::ServiceServer static_map_srv_, octomap_srv_;

  // Build side: only touched under build_mutex_ (callbacks of build_queue_, and startUp()).
  std::mutex build_mutex_;
  std::shared_ptr<const core::BuiltMaps> current_maps_;  ///< of the last successful set_grid
  ros::CallbackQueue build_queue_;
  std::unique_ptr<ros::AsyncSpinner> build_spinner_;
  ros::ServiceServer set_grid_srv_, fit_grid_srv_, map_output_srv_, save_map_srv_;

  // Model slot, filled once by the worker.
  std::mutex model_mutex_;
  std::condition_variable model_ready_;
  bool model_done_ = false;
  std::shared_ptr<const core::LoadedModel> model_;
  std::string model_error_;

  mutable std::mutex published_mutex_;
  std::shared_ptr<const Published> published_;

  std::thread worker_;
};

}  // namespace map_builder
