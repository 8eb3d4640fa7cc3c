#include "map_builder/ros/map_builder_server.h"

#include <geometry_msgs/PointStamped.h>
#include <map_builder/Grid3D.h>
#include <nav_msgs/MapMetaData.h>
#include <unistd.h>
#include <visualization_msgs/MarkerArray.h>

#include <chrono>
#include <cmath>
#include <new>

#include "map_builder/build/map_building.h"
#include "map_builder/io/map_files.h"
#include "map_builder/io/probability_archive.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/ros/msg_conversions.h"
#include "map_builder/ros/ros_params.h"
#include "map_builder/ros/set_grid_messages.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/text.h"
#include "map_builder/util/timing.h"

namespace map_builder
{
namespace
{
std::string archivePathFrom(const core::MapBuilderConfig& config)
{
  return absolutePath(config.probability_data_file);
}

}  // namespace

MapBuilderServer::MapBuilderServer(ros::NodeHandle nh, ros::NodeHandle pnh)
  : nh_(nh)
  , pnh_(pnh)
  , config_(loadConfig(pnh))
  , scene_(resolveSceneEntries(config_))
  , archive_path_(archivePathFrom(config_))
  , archive_dir_(core::endsWith(archive_path_, ".map") ? core::directoryOf(archive_path_) : archive_path_)
  , archive_is_file_(core::endsWith(archive_path_, ".map"))
{
  for (const core::SceneEntry& entry : scene_)
    ROS_INFO_STREAM("map_builder: model " << entry.file);
  ROS_INFO_STREAM("map_builder: archive " << (archive_is_file_ ? "file " : "directory ") << archive_path_ << ", frame "
                                          << config_.frame_id);

  map_pub_ = nh_.advertise<nav_msgs::OccupancyGrid>("map", 1, true);
  map_metadata_pub_ = nh_.advertise<nav_msgs::MapMetaData>("map_metadata", 1, true);
  octomap_binary_pub_ = nh_.advertise<octomap_msgs::Octomap>("octomap_binary", 1, true);
  octomap_full_pub_ = nh_.advertise<octomap_msgs::Octomap>("octomap_full", 1, true);
  grid_3d_pub_ = nh_.advertise<Grid3D>("grid_3d", 1, true);
  map_offset_pub_ = nh_.advertise<geometry_msgs::PointStamped>("map_offset", 1, true);
  probability_pub_ = nh_.advertise<ProbabilityGrid>("probability_map", 1, true);
  if (config_.publish_markers)
    markers_pub_ = nh_.advertise<visualization_msgs::MarkerArray>("occupied_cells_vis_array", 1, true);

  static_map_srv_ = nh_.advertiseService("static_map", &MapBuilderServer::onStaticMap, this);
  octomap_srv_ = nh_.advertiseService("octomap_binary", &MapBuilderServer::onGetOctomap, this);

  // Build services get their own queue and thread: see the threading contract in the header.
  ros::AdvertiseServiceOptions set_grid_options = ros::AdvertiseServiceOptions::create<SetGrid>(
      "set_grid",
      [this](SetGrid::Request& request, SetGrid::Response& response) { return onSetGrid(request, response); },
      ros::VoidConstPtr(), &build_queue_);
  set_grid_srv_ = nh_.advertiseService(set_grid_options);
  ros::AdvertiseServiceOptions fit_grid_options = ros::AdvertiseServiceOptions::create<FitGrid>(
      "fit_grid",
      [this](FitGrid::Request& request, FitGrid::Response& response) { return onFitGrid(request, response); },
      ros::VoidConstPtr(), &build_queue_);
  fit_grid_srv_ = nh_.advertiseService(fit_grid_options);
  ros::AdvertiseServiceOptions map_output_options = ros::AdvertiseServiceOptions::create<MapOutput>(
      "map_output",
      [this](MapOutput::Request& request, MapOutput::Response& response) { return onMapOutput(request, response); },
      ros::VoidConstPtr(), &build_queue_);
  map_output_srv_ = nh_.advertiseService(map_output_options);
  ros::AdvertiseServiceOptions save_map_options = ros::AdvertiseServiceOptions::create<SaveMap>(
      "save_map",
      [this](SaveMap::Request& request, SaveMap::Response& response) { return onSaveMap(request, response); },
      ros::VoidConstPtr(), &build_queue_);
  save_map_srv_ = nh_.advertiseService(save_map_options);

  worker_ = std::thread(&MapBuilderServer::startUp, this);
  build_spinner_.reset(new ros::AsyncSpinner(1, &build_queue_));
  build_spinner_->start();
}

MapBuilderServer::~MapBuilderServer()
{
  build_spinner_->stop();
  if (worker_.joinable())
    worker_.join();
}

void MapBuilderServer::startUp()
{
  std::shared_ptr<const core::LoadedModel> model;
  std::string error;
  try
  {
    model = std::make_shared<const core::LoadedModel>(core::loadSceneInWorker(
        scene_, config_.model_options, config_.scene_name, config_.load_cache, config_.load_worker));
    core::releaseFreedMemory();
    ROS_INFO_STREAM("map_builder: loaded " << model->summary());
    ROS_INFO_STREAM("map_builder: " << model->timingSummary());
    for (const std::string& warning : model->warnings)
      ROS_WARN_STREAM("map_builder: " << warning);
    if (!model->warnings.empty())
      ROS_WARN_STREAM("map_builder: " << model->warnings.size()
                                      << " load warning(s) above; every set_grid answer lists them");
  }
  catch (const std::exception& e)
  {
    error = std::string("model not loaded: ") + e.what();
    ROS_ERROR_STREAM("map_builder: " << error << " (every set_grid will answer with this error)");
  }
  {
    std::lock_guard<std::mutex> lock(model_mutex_);
    model_ = model;
    model_error_ = error;
    model_done_ = true;
  }
  model_ready_.notify_all();

  if (model && config_.has_initial_grid)
  {
    std::lock_guard<std::mutex> lock(build_mutex_);
    SetGrid::Response response;
    core::GridSpec spec = config_.initial_grid;
    if (config_.initial_grid_fit)
    {
      try
      {
        const core::FittedGrid fit = fitToModel(config_.initial_fit);
        ROS_INFO_STREAM("map_builder: initial_grid " << fit.summary());
        spec = fit.spec;
      }
      catch (const std::exception& e)
      {
        ROS_ERROR_STREAM("map_builder: initial_grid failed: " << e.what());
        return;
      }
    }
    buildAndPublish(spec, response);
    if (response.success)
      ROS_INFO_STREAM("map_builder: initial_grid built: " << response.message);
    else
      ROS_ERROR_STREAM("map_builder: initial_grid failed: " << response.message);
  }
}

std::shared_ptr<const core::LoadedModel> MapBuilderServer::waitForModel()
{
  std::unique_lock<std::mutex> lock(model_mutex_);
  model_ready_.wait(lock, [this] { return model_done_; });
  if (!model_)
    throw core::ModelLoadError(model_error_);
  return model_;
}

std::shared_ptr<const MapBuilderServer::Published> MapBuilderServer::published() const
{
  std::lock_guard<std::mutex> lock(published_mutex_);
  return published_;
}

bool MapBuilderServer::onSetGrid(SetGrid::Request& request, SetGrid::Response& response)
{
  std::lock_guard<std::mutex> lock(build_mutex_);
  buildAndPublish(fromSetGridRequest(request), response);
  if (!response.success)
    ROS_WARN_STREAM("map_builder: set_grid refused: " << response.message);
  return true;
}

core::FittedGrid MapBuilderServer::fitToModel(const core::GridFitRequest& request)
{
  request.validate();  // before waiting for a model, so a bad request is answered at once
  return core::fitGrid(*waitForModel(), request, config_.ground_clearance, config_.max_cells);
}

bool MapBuilderServer::onFitGrid(FitGrid::Request& request, FitGrid::Response& response)
{
  std::lock_guard<std::mutex> lock(build_mutex_);
  response.success = false;
  try
  {
    const core::FittedGrid fit = fitToModel(fromFitGridRequest(request));
    response.grid = toMsg(fit.spec);
    response.cells = fit.spec.cellCount();
    response.message = fit.summary();
    if (request.build)
    {
      SetGrid::Response built;
      buildAndPublish(fit.spec, built);
      response.success = built.success;
      response.message += "; " + built.message;
      response.occupied_cells_3d = built.occupied_cells_3d;
      response.occupied_cells_2d = built.occupied_cells_2d;
      response.probability_reused = built.probability_reused;
      response.build_seconds = built.build_seconds;
    }
    else
    {
      response.success = true;
      ROS_INFO_STREAM("map_builder: " << response.message);
    }
  }
  catch (const std::exception& e)
  {
    response.message = e.what();
  }
  if (!response.success)
    ROS_WARN_STREAM("map_builder: fit_grid refused: " << response.message);
  return true;
}

void MapBuilderServer::buildAndPublish(const core::GridSpec& spec, SetGrid::Response& response)
{
  const auto start = std::chrono::steady_clock::now();
  response.success = false;
  try
  {
    // Everything that can fail happens before the first publish, so a refused or failed
    // request leaves the published maps as they were.
    spec.validate(config_.max_cells);
    std::shared_ptr<const core::LoadedModel> model = waitForModel();
    if (!core::isLatticeAligned(spec))
      ROS_WARN_STREAM("map_builder: origin is not a multiple of grid_size "
                      << spec.grid_size
                      << ": the OctoMap lattice is shifted from the grid by less than half a cell; grid_3d is exact");

    core::BuildOptions options;
    options.max_cells = config_.max_cells;
    options.max_dense_cells = config_.max_dense_cells;
    options.voxelize.fill_interior = config_.fill_interior;
    options.voxelize.threads = config_.threads;
    options.projection.ground_clearance_m = config_.ground_clearance;
    options.projection.max_height_m = config_.projection_max_height;
    core::checkBuild(spec, options);
    const bool tiled = core::buildsInTiles(spec, options.max_dense_cells);
    // Only long builds report progress, at most once a second.
    options.voxelize.progress = [start, tiled](double fraction)
    {
      if (std::chrono::steady_clock::now() - start > std::chrono::seconds(1))
        ROS_INFO_THROTTLE(1.0, "map_builder: %s, %.0f %% done", tiled ? "building tile by tile" : "voxelising",
                          100.0 * fraction);
    };
    if (tiled)
      ROS_INFO_STREAM("map_builder: " << spec.cellCount() << " cells, more than max_dense_cells = "
                                      << config_.max_dense_cells << ": building tile by tile");
    std_msgs::Header header;
    header.frame_id = config_.frame_id;
    header.stamp = ros::Time::now();
    // Infinite planes (SDF ground planes) become triangles clipped to this grid.
    core::TriangleMesh plane_storage;
    SetGridMessages messages = buildSetGridMessages(core::meshForGrid(*model, spec, plane_storage), spec, options,
                                                    header, config_.publish_markers, config_.max_marker_cubes);
    if (messages.marker_min_level > 0)
      ROS_INFO_STREAM("map_builder: occupied_cells_vis_array: "
                      << messages.marker_leaves << " occupied OctoMap leaves merged into " << messages.marker_cubes
                      << " cubes of at least " << spec.grid_size * double(1u << messages.marker_min_level)
                      << " m to fit max_marker_cubes = " << config_.max_marker_cubes);
    const core::BuiltMaps& maps = *messages.maps;
    auto next = std::make_shared<Published>();
    next->spec = spec;
    next->header = header;
    next->map = std::move(messages.map);
    next->maps = messages.maps;
    ProbabilityGrid probability;
    // No archive holds a tiled grid (map_output refuses them), and reading one would take 8 bytes a cell.
    const bool reused = !tiled && findReusableArchive(spec, core::sanitizeModelName(model->name), probability);
    if (reused)
      probability.header = header;

    // The large messages are already serialised: publish() sends their buffers as they are.
    map_pub_.publish(next->map);
    map_metadata_pub_.publish(next->map.info);
    octomap_binary_pub_.publish(messages.octomap_binary);
    octomap_full_pub_.publish(messages.octomap_full);
    // A grid built in tiles has no dense grid: grid_3d keeps its last message. The markers come
    // from the OctoMap, which every grid has.
    if (!tiled)
      grid_3d_pub_.publish(messages.grid_3d);
    map_offset_pub_.publish(messages.map_offset);
    if (config_.publish_markers)
      markers_pub_.publish(messages.markers);
    if (reused)
      probability_pub_.publish(probability);
    {
      std::lock_guard<std::mutex> lock(published_mutex_);
      published_ = next;
    }
    current_maps_ = messages.maps;

    response.success = true;
    response.occupied_cells_3d = maps.occupied_3d;
    response.occupied_cells_2d = maps.occupied_2d;
    response.probability_reused = reused;
    response.build_seconds = core::secondsSince(start);
    std::ostringstream message;
    message << "built " << spec.toString() << ": " << maps.occupied_3d << " of " << spec.cellCount()
            << " cells occupied, " << maps.occupied_2d << " of " << spec.layerCellCount() << " in 2D; voxelise "
            << maps.voxelize_seconds << " s, 2D " << maps.project_seconds << " s, octomap " << maps.octomap_seconds
            << " s, total " << response.build_seconds << " s" << (reused ? "; archived probabilities reused" : "");
    if (tiled)
      message << "; built tile by tile (" << spec.cellCount()
              << " cells, more than max_dense_cells = " << config_.max_dense_cells
              << "): grid_3d not published, no probabilities reused, map_output refused for this grid";
    ROS_INFO_STREAM("map_builder: " << message.str());
    // The load warnings say what the map lacks (a mesh Gazebo cannot load either, ...): every
    // answer carries them, so a client sees them without the node's log.
    if (!model->warnings.empty())
    {
      message << "; " << model->warnings.size() << " load warning(s): ";
      for (std::size_t w = 0; w < model->warnings.size(); ++w)
        message << (w ? " | " : "") << model->warnings[w];
    }
    response.message = message.str();
  }
  catch (const std::bad_alloc&)
  {
    response.message = "out of memory building " + spec.toString() + "; lower the cell count or raise the memory";
  }
  catch (const std::exception& e)
  {
    response.message = e.what();
  }
}

bool MapBuilderServer::findReusableArchive(const core::GridSpec& spec, const std::string& model_name,
                                           ProbabilityGrid& out)
{
  std::vector<std::string> candidates;
  if (archive_is_file_)
    candidates.push_back(archive_path_);
  else if (config_.reuse_latest_archive && access(archive_dir_.c_str(), F_OK) == 0)
  {
    try
    {
      candidates = core::listArchives(archive_dir_);
    }
    catch (const core::ArchiveError& e)
    {
      ROS_WARN_STREAM("map_builder: no archive reused: " << e.what());
      return false;
    }
  }

  bool found = false;
  double newest = -1.0;
  for (const std::string& path : candidates)
  {
    try
    {
      core::ProbabilityArchive archive = core::readArchive(path);
      std::string difference;
      if (archive.model_name != model_name)
        difference = "model name '" + archive.model_name + "' (this model is '" + model_name + "')";
      else if (!(archive.spec == spec))
      {
        const std::string field = archive.spec.firstDifference(spec);
        difference = field + " (archive grid " + archive.spec.toString() + ", requested " + spec.toString() + ")";
      }
      if (!difference.empty())
      {
        if (archive_is_file_)
          ROS_WARN_STREAM("map_builder: archive " << path << " not reused: it differs in " << difference);
        continue;
      }
      // Later files win ties: names sort by time, then by the _N suffix.
      const double time = archive.time.toUnixSeconds();
      if (time >= newest)
      {
        newest = time;
        out = toProbabilityGrid(archive, path, std_msgs::Header());
        found = true;
      }
    }
    catch (const core::ArchiveError& e)
    {
      ROS_WARN_STREAM("map_builder: archive not reused: " << e.what());
    }
  }
  if (!found && !archive_is_file_ && config_.reuse_latest_archive)
    ROS_WARN_STREAM("map_builder: no archive in " << archive_dir_ << " matches model '" << model_name << "' and grid "
                                                  << spec.toString());
  return found;
}

bool MapBuilderServer::onMapOutput(MapOutput::Request& request, MapOutput::Response& response)
{
  std::lock_guard<std::mutex> lock(build_mutex_);
  response.success = false;
  try
  {
    if (!current_maps_)
      throw core::ArchiveError("map_output refused: no grid has been built yet (call set_grid first)");
    const core::GridSpec& current_spec = current_maps_->gridSpec();
    if (current_maps_->tiled)
      throw core::ArchiveError("map_output refused: the current grid " + current_spec.toString() + " has " +
                               std::to_string(current_spec.cellCount()) +
                               " cells, more than max_dense_cells = " + std::to_string(config_.max_dense_cells) +
                               ", so it was built tile by tile and has no dense grid to archive probabilities for");
    if (request.num < 0 || std::size_t(request.num) != request.value.size())
      throw core::ArchiveError("map_output refused: num = " + std::to_string(request.num) + " but value has " +
                               std::to_string(request.value.size()) + " entries");
    if (request.value.size() != current_spec.cellCount())
      throw core::ArchiveError("map_output refused: value has " + std::to_string(request.value.size()) +
                               " entries but the current grid " + current_spec.toString() + " has " +
                               std::to_string(current_spec.cellCount()) + " cells");
    for (std::size_t i = 0; i < request.value.size(); ++i)
    {
      const float value = request.value[i];
      if (!std::isfinite(value) || value < 0.0f || value > 1.0f)
        throw core::ArchiveError("map_output refused: value[" + std::to_string(i) + "] = " + std::to_string(value) +
                                 " is not a probability in [0, 1]");
    }
    core::ProbabilityArchive archive;
    archive.model_name = core::sanitizeModelName(waitForModel()->name);
    archive.time = core::archiveTimeNow();
    archive.spec = current_spec;
    archive.probability.assign(request.value.begin(), request.value.end());
    response.archive_path = core::writeArchive(archive_dir_, archive);
    response.success = true;
    response.message = "archived " + std::to_string(archive.probability.size()) + " probabilities";
    ROS_INFO_STREAM("map_builder: " << response.message << " in " << response.archive_path);
  }
  catch (const std::bad_alloc&)
  {
    response.message = "map_output refused: out of memory";
  }
  catch (const std::exception& e)
  {
    response.message = e.what();
    ROS_WARN_STREAM("map_builder: " << response.message);
  }
  return true;
}

bool MapBuilderServer::onSaveMap(SaveMap::Request& request, SaveMap::Response& response)
{
  std::lock_guard<std::mutex> lock(build_mutex_);
  response.success = false;
  try
  {
    if (!current_maps_)
      throw core::MapBuilderError("save_map refused: no grid has been built yet (call set_grid first)");
    // map_saver's defaults: the working directory, and here the model's name.
    const std::string directory = request.directory.empty() ? absolutePath(".") : absolutePath(request.directory);
    const std::string basename =
        request.basename.empty() ? core::sanitizeModelName(waitForModel()->name) : request.basename;
    response.files = core::writeAllMapFiles(directory, basename, *current_maps_);
    response.success = true;
    response.message = "saved " + std::to_string(response.files.size()) + " files of " +
                       current_maps_->gridSpec().toString() + " to " + directory;
    ROS_INFO_STREAM("map_builder: " << response.message);
  }
  catch (const std::exception& e)
  {
    response.message = e.what();
    ROS_WARN_STREAM("map_builder: " << response.message);
  }
  return true;
}

bool MapBuilderServer::onStaticMap(nav_msgs::GetMap::Request&, nav_msgs::GetMap::Response& response)
{
  const std::shared_ptr<const Published> current = published();
  if (!current)
  {
    ROS_WARN_THROTTLE(5.0, "map_builder: static_map called before any set_grid succeeded");
    return false;
  }
  response.map = current->map;
  return true;
}

bool MapBuilderServer::onGetOctomap(octomap_msgs::GetOctomap::Request&, octomap_msgs::GetOctomap::Response& response)
{
  const std::shared_ptr<const Published> current = published();
  if (!current)
  {
    ROS_WARN_THROTTLE(5.0, "map_builder: octomap_binary called before any set_grid succeeded");
    return false;
  }
  response.map = toOctomapMsg(current->maps->octomap, true, current->header);
  return true;
}

}  // namespace map_builder
