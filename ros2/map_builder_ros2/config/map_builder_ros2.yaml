# map_builder's ROS 2 node: every parameter with its default (doc/contract.md section 7; the same
# names, types and defaults as the ROS 1 package's config/map_builder.yaml, which a test compares).
#   python -m map_builder_ros2_node.node --ros-args --params-file config/map_builder_ros2.yaml
#   ros2 run map_builder_ros2 map_builder_ros2 --ros-args --params-file <this file>
# A node renamed (-r __node:=NAME) or in a namespace (-r __ns:=/NS) needs NAME, /NS/map_builder_ros2
# or "/**" in place of map_builder_ros2 below.
map_builder_ros2:
  ros__parameters:
    # Environment model: VRML97 (.wrl), a Gazebo world (.world, .sdf), URDF or any mesh assimp
    # reads; absolute, relative, file:// or package:// (through the ament index).
    # Empty: the package's models/EnvSampleWithBumpAndObstacle.wrl.
    map_model: ""
    # Pose of the model in frame_id: [x, y, z, roll, pitch, yaw] in metres and radians. rcl refuses
    # a list that mixes integers and doubles: write every value with a decimal point.
    model_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    # Uniform scale applied before the pose (0.001 for a millimetre STL).
    model_scale: 1.0
    # A scene composed of several files instead of map_model (then leave map_model, model_pose and
    # model_scale unset). ROS 2 parameters hold no list of mappings, so each entry is a string: a
    # file name, or a YAML mapping {file, pose, scale}, e.g.
    # map_models: ["package://my_sim/worlds/shop.world",
    #              "{file: shelf.stl, pose: [2.0, 1.0, 0.0, 0.0, 0.0, 1.5708], scale: 0.001}"]
    map_models: []
    # SDF worlds: models left out of the map (names or glob patterns, e.g. ["robot", "person_*"]).
    exclude_models: []
    # SDF worlds: map each link's "collision" or "visual" geometry.
    geometry_source: "collision"
    # SDF worlds: refuse a world with a fault Gazebo tolerates (a mesh it cannot find or read, an
    # sdformat error that concerns no geometry) instead of mapping the rest with a warning.
    strict_world: false
    # Model name stored in the archive; empty: the stem of map_model (or of the first map_models file).
    scene_name: ""
    # Archive directory (map_output writes there), or one .map file to reuse when its grid matches.
    probability_data_file: "MapData/"
    # With a directory: reuse the newest archive whose model and grid match the set_grid request.
    reuse_latest_archive: false
    # Frame of every published map (the stamps follow use_sim_time).
    frame_id: "map"
    # Also occupy cells enclosed by closed surfaces (solids become solid).
    fill_interior: false
    # 2D map: ignore geometry lower than this above origin_z [m] (drops a floor whose top is at origin_z).
    ground_clearance: 0.0
    # 2D map: ignore geometry higher than this above origin_z [m]; 0 means no limit.
    projection_max_height: 0.0
    # Largest grid (NX * NY * (HI + LO)) a set_grid may request.
    max_cells: 500000000
    # Larger grids are built tile by tile, never held whole: the same 2D map and OctoMaps, but no
    # grid_3d, no map_output and no interior fill for them (2^28 cells: about 512 MiB held dense).
    max_dense_cells: 268435456
    # Publish occupied_cells_vis_array for rviz.
    publish_markers: true
    # Most cubes in occupied_cells_vis_array: beyond it, OctoMap leaves merge into coarser cubes.
    max_marker_cubes: 500000
    # Worker threads for voxelisation; 0 means one per core.
    threads: 0
    # Keep loaded models in the load cache and load a world again from it while every file it read
    # is unchanged (doc/costs.md, "The load cache"); false reads every file on every start.
    load_cache: true
    # The cache's folder; empty: $XDG_CACHE_HOME/map_builder/load_cache, else
    # $ROS_HOME/map_builder/load_cache, else ~/.cache/map_builder/load_cache.
    load_cache_dir: ""
    # The cache's size in MiB; beyond it the least recently used entries are removed.
    load_cache_max_mb: 1024
    # Run the model parsers in a worker process, so that a file that crashes or hangs them, or makes
    # them allocate without end, is a clear error and never takes the node down (doc/robustness.md).
    load_in_worker: true
    # The worker's address space in MiB (its libraries alone take about 150).
    load_memory_limit_mb: 4096
    # The longest a load may take, in seconds (wall clock; CPU time: this times the cores).
    load_time_limit: 120.0
    # The largest model the worker may hand back, in MiB (72 bytes a triangle).
    load_output_limit_mb: 2048
    # Build this grid right after start-up (same fields as set_grid). Unset by default, e.g.:
    # initial_grid: {origin_x: -0.1, origin_y: -0.1, origin_z: 0.02, grid_size: 0.05,
    #                grid_number_x: 164, grid_number_y: 124, grid_number_z_hi: 24, grid_number_z_lo: 3}
    # or the grid fit_grid answers: {fit: true, grid_size: 0.05, margin: 0.5}
