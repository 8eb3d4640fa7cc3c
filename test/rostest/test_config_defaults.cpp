// config/map_builder.yaml, loaded as the launch file loads it, must equal the compiled defaults,
// and name no parameter the node does not read.
#include <gtest/gtest.h>
#include <ros/ros.h>

#include <set>

#include "map_builder/map_builder_config.h"
#include "map_builder/ros/ros_params.h"
#include "map_builder/util/errors.h"

TEST(MapBuilderConfigFile, EqualsTheCompiledDefaults)
{
  ros::NodeHandle pnh("~");
  const map_builder::core::MapBuilderConfig loaded = map_builder::loadConfig(pnh);
  const map_builder::core::MapBuilderConfig defaults;
  EXPECT_EQ(loaded.map_model, defaults.map_model);
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(loaded.placement.pose[i], defaults.placement.pose[i]) << "model_pose[" << i << "]";
  EXPECT_EQ(loaded.placement.scale, defaults.placement.scale);
  EXPECT_TRUE(loaded.map_models.empty());
  EXPECT_EQ(loaded.model_options.exclude_models, defaults.model_options.exclude_models);
  EXPECT_EQ(loaded.model_options.geometry_source, defaults.model_options.geometry_source);
  EXPECT_EQ(loaded.model_options.strict_world, defaults.model_options.strict_world);
  EXPECT_FALSE(loaded.model_options.strict_world);
  EXPECT_EQ(loaded.scene_name, defaults.scene_name);
  EXPECT_EQ(loaded.probability_data_file, defaults.probability_data_file);
  EXPECT_EQ(loaded.reuse_latest_archive, defaults.reuse_latest_archive);
  EXPECT_EQ(loaded.frame_id, defaults.frame_id);
  EXPECT_EQ(loaded.fill_interior, defaults.fill_interior);
  EXPECT_EQ(loaded.ground_clearance, defaults.ground_clearance);
  EXPECT_EQ(loaded.projection_max_height, defaults.projection_max_height);
  EXPECT_EQ(loaded.max_cells, defaults.max_cells);
  EXPECT_EQ(loaded.max_dense_cells, defaults.max_dense_cells);
  EXPECT_EQ(loaded.publish_markers, defaults.publish_markers);
  EXPECT_EQ(loaded.max_marker_cubes, defaults.max_marker_cubes);
  EXPECT_EQ(loaded.threads, defaults.threads);
  EXPECT_EQ(loaded.has_initial_grid, defaults.has_initial_grid);
  EXPECT_EQ(loaded.load_cache.enabled, defaults.load_cache.enabled);
  EXPECT_TRUE(loaded.load_cache.enabled);
  EXPECT_EQ(loaded.load_cache.directory, defaults.load_cache.directory);
  EXPECT_EQ(loaded.load_cache.max_mb, defaults.load_cache.max_mb);
  EXPECT_TRUE(loaded.load_worker.enabled);
  EXPECT_EQ(loaded.load_worker.memory_limit_mb, defaults.load_worker.memory_limit_mb);
  EXPECT_EQ(loaded.load_worker.time_limit_s, defaults.load_worker.time_limit_s);
  EXPECT_EQ(loaded.load_worker.output_limit_mb, defaults.load_worker.output_limit_mb);

  // Every parameter of doc/contract.md section 7 but the optional initial_grid is listed in the file.
  const std::set<std::string> known = { "map_model",
                                        "model_pose",
                                        "model_scale",
                                        "map_models",
                                        "exclude_models",
                                        "geometry_source",
                                        "strict_world",
                                        "scene_name",
                                        "probability_data_file",
                                        "reuse_latest_archive",
                                        "frame_id",
                                        "fill_interior",
                                        "ground_clearance",
                                        "projection_max_height",
                                        "max_cells",
                                        "max_dense_cells",
                                        "publish_markers",
                                        "max_marker_cubes",
                                        "threads",
                                        "load_cache",
                                        "load_cache_dir",
                                        "load_cache_max_mb",
                                        "load_in_worker",
                                        "load_memory_limit_mb",
                                        "load_time_limit",
                                        "load_output_limit_mb" };
  for (const std::string& name : known)
    EXPECT_TRUE(pnh.hasParam(name)) << name << " is missing from config/map_builder.yaml";
  std::vector<std::string> all;
  ASSERT_TRUE(ros::param::getParamNames(all));
  const std::string prefix = pnh.getNamespace() + "/";
  for (const std::string& name : all)
    if (name.compare(0, prefix.size(), prefix) == 0)
    {
      const std::string local = name.substr(prefix.size());
      const std::string top = local.substr(0, local.find('/'));
      EXPECT_TRUE(known.count(top)) << "config/map_builder.yaml sets unknown parameter " << top;
    }
}

TEST(MapBuilderConfigFile, InvalidParametersAreNamed)
{
  ros::NodeHandle nh("~invalid");
  nh.setParam("ground_clearance", -1.0);
  try
  {
    map_builder::loadConfig(nh);
    FAIL() << "a negative ground_clearance was accepted";
  }
  catch (const map_builder::core::ParameterError& e)
  {
    EXPECT_NE(std::string(e.what()).find("ground_clearance"), std::string::npos) << e.what();
  }
  nh.deleteParam("ground_clearance");
  nh.setParam("model_pose", std::vector<double>{ 1.0, 2.0 });
  EXPECT_THROW(map_builder::loadConfig(nh), map_builder::core::ParameterError);
  nh.deleteParam("model_pose");
  nh.setParam("threads", "many");
  EXPECT_THROW(map_builder::loadConfig(nh), map_builder::core::ParameterError);
  nh.deleteParam("threads");
  nh.setParam("geometry_source", "both");
  EXPECT_THROW(map_builder::loadConfig(nh), map_builder::core::ParameterError);
  nh.deleteParam("geometry_source");
  nh.setParam("max_marker_cubes", 0);
  try
  {
    map_builder::loadConfig(nh);
    FAIL() << "max_marker_cubes = 0 was accepted";
  }
  catch (const map_builder::core::ParameterError& e)
  {
    EXPECT_NE(std::string(e.what()).find("max_marker_cubes"), std::string::npos) << e.what();
  }
  nh.deleteParam("max_marker_cubes");
  nh.setParam("load_cache_max_mb", 0);
  try
  {
    map_builder::loadConfig(nh);
    FAIL() << "load_cache_max_mb = 0 was accepted";
  }
  catch (const map_builder::core::ParameterError& e)
  {
    EXPECT_NE(std::string(e.what()).find("~load_cache_max_mb"), std::string::npos) << e.what();
  }
  nh.deleteParam("load_cache_max_mb");
  nh.setParam("load_cache", "off");  // a string, not a bool
  EXPECT_THROW(map_builder::loadConfig(nh), map_builder::core::ParameterError);
  nh.deleteParam("load_cache");
  nh.setParam("load_cache_dir", 3);
  EXPECT_THROW(map_builder::loadConfig(nh), map_builder::core::ParameterError);
  nh.deleteParam("load_cache_dir");
  nh.setParam("load_memory_limit_mb", 100);
  try
  {
    map_builder::loadConfig(nh);
    ADD_FAILURE() << "load_memory_limit_mb = 100 was accepted";
  }
  catch (const map_builder::core::ParameterError& e)
  {
    EXPECT_NE(std::string(e.what()).find("~load_memory_limit_mb"), std::string::npos) << e.what();
  }
  nh.deleteParam("load_memory_limit_mb");
  nh.setParam("load_time_limit", 0.5);
  try
  {
    map_builder::loadConfig(nh);
    ADD_FAILURE() << "load_time_limit = 0.5 was accepted";
  }
  catch (const map_builder::core::ParameterError& e)
  {
    EXPECT_NE(std::string(e.what()).find("load_time_limit = 0.5"), std::string::npos) << e.what();
  }
  nh.deleteParam("load_time_limit");
  nh.setParam("load_in_worker", "no");  // a string, not a bool
  EXPECT_THROW(map_builder::loadConfig(nh), map_builder::core::ParameterError);
  nh.deleteParam("load_in_worker");
  nh.setParam("exclude_models", "robot");  // a string, not a list
  EXPECT_THROW(map_builder::loadConfig(nh), map_builder::core::ParameterError);
  nh.deleteParam("exclude_models");
  nh.setParam("strict_world", "yes");  // a string, not a bool
  try
  {
    map_builder::loadConfig(nh);
    ADD_FAILURE() << "strict_world: \"yes\" was accepted";
  }
  catch (const map_builder::core::ParameterError& e)
  {
    const std::string message = e.what();
    EXPECT_NE(message.find("~strict_world = "), std::string::npos) << message;
    EXPECT_NE(message.find("yes"), std::string::npos) << message;
    EXPECT_NE(message.find("expected true or false"), std::string::npos) << message;
  }
  nh.deleteParam("strict_world");
}

TEST(MapBuilderConfigFile, SceneParametersAreRead)
{
  ros::NodeHandle nh("~scene");
  XmlRpc::XmlRpcValue models;
  models[0] = std::string("a.world");
  models[1]["file"] = std::string("/abs/b.stl");
  models[1]["scale"] = 0.001;
  for (int i = 0; i < 6; ++i)
    models[1]["pose"][i] = double(i);
  nh.setParam("map_models", models);
  nh.setParam("exclude_models", std::vector<std::string>{ "robot", "actor_*" });
  nh.setParam("geometry_source", "visual");
  nh.setParam("scene_name", "yard");
  nh.setParam("strict_world", true);
  const map_builder::core::MapBuilderConfig config = map_builder::loadConfig(nh);
  ASSERT_EQ(config.map_models.size(), 2u);
  EXPECT_EQ(config.map_models[0].file, "a.world");
  EXPECT_EQ(config.map_models[0].placement.scale, 1.0);
  EXPECT_EQ(config.map_models[1].file, "/abs/b.stl");
  EXPECT_EQ(config.map_models[1].placement.scale, 0.001);
  EXPECT_EQ(config.map_models[1].placement.pose[5], 5.0);
  EXPECT_EQ(config.model_options.exclude_models, (std::vector<std::string>{ "robot", "actor_*" }));
  EXPECT_EQ(config.model_options.geometry_source, map_builder::core::GeometrySource::VISUAL);
  EXPECT_EQ(config.scene_name, "yard");
  EXPECT_TRUE(config.model_options.strict_world);
  const std::vector<map_builder::core::SceneEntry> entries = map_builder::resolveSceneEntries(config);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].file, map_builder::absolutePath("a.world"));
  EXPECT_EQ(entries[1].file, "/abs/b.stl");

  models[1]["colour"] = std::string("red");
  nh.setParam("map_models", models);
  EXPECT_THROW(map_builder::loadConfig(nh), map_builder::core::ParameterError);
  // map_model and map_models together are refused.
  models[1] = std::string("b.stl");
  nh.setParam("map_models", models);
  nh.setParam("map_model", "c.wrl");
  EXPECT_THROW(map_builder::loadConfig(nh), map_builder::core::ParameterError);
}

TEST(MapBuilderConfigFile, InitialGridFitIsRead)
{
  ros::NodeHandle nh("~fit");
  XmlRpc::XmlRpcValue fit;
  fit["fit"] = true;
  fit["grid_size"] = 0.05;
  fit["margin"] = 0.5;
  fit["z_max"] = 2;  // an int is a number too
  nh.setParam("initial_grid", fit);
  map_builder::core::MapBuilderConfig config = map_builder::loadConfig(nh);
  EXPECT_TRUE(config.has_initial_grid);
  EXPECT_TRUE(config.initial_grid_fit);
  EXPECT_EQ(config.initial_fit.grid_size, 0.05);
  EXPECT_EQ(config.initial_fit.margin_m, 0.5);
  EXPECT_FALSE(config.initial_fit.z_min);
  ASSERT_TRUE(config.initial_fit.z_max);
  EXPECT_EQ(*config.initial_fit.z_max, 2.0);
  EXPECT_FALSE(config.initial_fit.origin_z);

  // Each refusal names initial_grid and what is wrong.
  const std::vector<std::pair<std::string, std::string>> bad = { { "grid_number_x", "not 'grid_number_x'" },
                                                                 { "grid_size", "a number in field grid_size" },
                                                                 { "margin", "margin = -1" },
                                                                 { "fit", "true or false in field fit" } };
  for (const auto& [field, named] : bad)
  {
    XmlRpc::XmlRpcValue wrong = fit;
    if (field == "grid_number_x")
      wrong["grid_number_x"] = 10;
    else if (field == "grid_size")
      wrong["grid_size"] = std::string("fine");
    else if (field == "margin")
      wrong["margin"] = -1.0;
    else
      wrong["fit"] = std::string("yes");
    nh.setParam("initial_grid", wrong);
    try
    {
      map_builder::loadConfig(nh);
      ADD_FAILURE() << field << " was accepted";
    }
    catch (const map_builder::core::ParameterError& e)
    {
      EXPECT_NE(std::string(e.what()).find("initial_grid"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(named), std::string::npos) << e.what();
    }
  }
  // fit: false means the eight set_grid fields.
  fit["fit"] = false;
  nh.setParam("initial_grid", fit);
  EXPECT_THROW(map_builder::loadConfig(nh), map_builder::core::ParameterError);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_config_defaults");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
