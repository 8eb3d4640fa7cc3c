#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "map_builder/build/grid_fitting.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/loaders/load_cache.h"
#include "map_builder/loaders/load_worker.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/loaders/scene.h"

namespace map_builder::core
{
/**
 * Every setting of doc/contract.md section 7 with its default. The defaults live here only: the ROS
 * parameter loader, the command-line tool and config/map_builder.yaml (checked by a test) all
 * take them from this struct.
 */
struct MapBuilderConfig
{
  /// Environment model; empty means the package's models/EnvSampleWithBumpAndObstacle.wrl.
  std::string map_model;
  ModelPlacement placement;  ///< `model_pose` and `model_scale`
  /// Composed scene (`map_models`): when non-empty it is loaded instead of map_model, and
  /// map_model, model_pose and model_scale must keep their defaults. Files as given (unresolved).
  std::vector<SceneEntry> map_models;
  ModelLoadOptions model_options;  ///< `exclude_models` and `geometry_source`
  LoadCacheSettings load_cache;    ///< `load_cache`, `load_cache_dir` and `load_cache_max_mb`
  /// `load_in_worker`, `load_memory_limit_mb`, `load_time_limit` and `load_output_limit_mb`
  LoadWorkerSettings load_worker;
  /// The archive's model name (`scene_name`); empty means the first file's stem.
  std::string scene_name;
  std::string probability_data_file = "MapData/";
  bool reuse_latest_archive = false;
  std::string frame_id = "map";
  bool fill_interior = false;
  double ground_clearance = 0.0;       ///< [m] above origin_z
  double projection_max_height = 0.0;  ///< [m] above origin_z; 0 = none
  std::uint64_t max_cells = DEFAULT_MAX_CELLS;
  std::uint64_t max_dense_cells = DEFAULT_MAX_DENSE_CELLS;  ///< larger grids are built tile by tile
  bool publish_markers = true;
  /// Most cubes in `occupied_cells_vis_array`: more occupied OctoMap leaves are merged into coarser
  /// cubes (OccupiedCubes). rviz draws this many cubes smoothly on an ordinary GPU (12 MB of points).
  std::uint64_t max_marker_cubes = 500000;
  int threads = 0;  ///< 0 = all cores
  bool has_initial_grid = false;
  GridSpec initial_grid;
  /// `initial_grid: {fit: true, grid_size: ..., margin: ...}`: fit initial_fit after loading instead.
  bool initial_grid_fit = false;
  GridFitRequest initial_fit;

  /// Checks every value's range. @throws ParameterError naming the parameter, value and reason.
  void validate() const;

  /**
   * The scene to load: `map_models`, or else `map_model` with `model_pose` and `model_scale` as one
   * entry. File names are as configured: the caller resolves package://, relative and empty ones.
   */
  std::vector<SceneEntry> sceneEntries() const;
};

/// The default model's file name inside the package's models/ folder.
constexpr const char* DEFAULT_MODEL_FILE = "EnvSampleWithBumpAndObstacle.wrl";

}  // namespace map_builder::core