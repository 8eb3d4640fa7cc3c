#include "map_builder/ros/ros_params.h"

#include <unistd.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <climits>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <utility>

#include "map_builder/loaders/model_loader.h"
#include "map_builder/loaders/ros_packages.h"
#include "map_builder/util/errors.h"

namespace map_builder
{
namespace
{
std::string describe(XmlRpc::XmlRpcValue& value)
{
  std::ostringstream out;
  value.write(out);
  return out.str();
}

[[noreturn]] void wrongType(const std::string& name, XmlRpc::XmlRpcValue& value, const std::string& expected)
{
  throw core::ParameterError("invalid parameter ~" + name + " = " + describe(value) + ": expected " + expected);
}

bool isNumber(const XmlRpc::XmlRpcValue& value)
{
  return value.getType() == XmlRpc::XmlRpcValue::TypeDouble || value.getType() == XmlRpc::XmlRpcValue::TypeInt;
}

double asDouble(XmlRpc::XmlRpcValue& value)
{
  return value.getType() == XmlRpc::XmlRpcValue::TypeInt ? double(int(value)) : double(value);
}

// Each reader leaves `field` (the struct default) untouched when the parameter is not set, and
// throws instead of falling back when it is set to something unusable.
void read(const ros::NodeHandle& nh, const std::string& name, double& field)
{
  XmlRpc::XmlRpcValue value;
  if (!nh.getParam(name, value))
    return;
  if (!isNumber(value))
    wrongType(name, value, "a number");
  field = asDouble(value);
}

void read(const ros::NodeHandle& nh, const std::string& name, bool& field)
{
  XmlRpc::XmlRpcValue value;
  if (!nh.getParam(name, value))
    return;
  if (value.getType() != XmlRpc::XmlRpcValue::TypeBoolean)
    wrongType(name, value, "true or false");
  field = bool(value);
}

void read(const ros::NodeHandle& nh, const std::string& name, std::string& field)
{
  XmlRpc::XmlRpcValue value;
  if (!nh.getParam(name, value))
    return;
  if (value.getType() != XmlRpc::XmlRpcValue::TypeString)
    wrongType(name, value, "a string");
  field = std::string(value);
}

// Integers also accept a double with an integral value: XmlRpc integers have 32 bits, so a larger
// count arrives as a double (YAML "3.0e+9", a launch file's value="3.0e9").
long long readInteger(const ros::NodeHandle& nh, const std::string& name, long long fallback, long long min_value,
                      long long max_value)
{
  XmlRpc::XmlRpcValue value;
  if (!nh.getParam(name, value))
    return fallback;
  if (value.getType() == XmlRpc::XmlRpcValue::TypeString)
  {
    // YAML 1.1 (rosparam) reads an exponent without its sign, "3.0e9", as text.
    const std::string text = value;
    char* end = nullptr;
    std::strtod(text.c_str(), &end);
    if (!text.empty() && end && *end == '\0')
      wrongType(name, value,
                "an integer (YAML reads a number whose exponent has no sign as text: write 3.0e+9, not 3.0e9)");
  }
  if (!isNumber(value))
    wrongType(name, value, "an integer");
  const double number = asDouble(value);
  if (!std::isfinite(number) || std::floor(number) != number || number < double(min_value) ||
      number > double(max_value))
    wrongType(name, value, "an integer from " + std::to_string(min_value) + " to " + std::to_string(max_value));
  return (long long)number;
}

void readPose(const ros::NodeHandle& nh, core::ModelPlacement& placement)
{
  XmlRpc::XmlRpcValue value;
  if (!nh.getParam("model_pose", value))
    return;
  if (value.getType() != XmlRpc::XmlRpcValue::TypeArray || value.size() != 6)
    wrongType("model_pose", value, "a list of 6 numbers [x, y, z, roll, pitch, yaw]");
  for (int i = 0; i < 6; ++i)
  {
    if (!isNumber(value[i]))
      wrongType("model_pose", value, "a list of 6 numbers [x, y, z, roll, pitch, yaw]");
    placement.pose[i] = asDouble(value[i]);
  }
}

/// `map_models`: a list whose entries are a file name or a dict {file, pose: [6 numbers], scale}.
void readMapModels(const ros::NodeHandle& nh, core::MapBuilderConfig& config)
{
  XmlRpc::XmlRpcValue value;
  if (!nh.getParam("map_models", value))
    return;
  const std::string expected = "a list of {file: ..., pose: [x, y, z, roll, pitch, yaw], scale: s} entries";
  if (value.getType() != XmlRpc::XmlRpcValue::TypeArray)
    wrongType("map_models", value, expected);
  for (int e = 0; e < value.size(); ++e)
  {
    const std::string name = "map_models[" + std::to_string(e) + "]";
    XmlRpc::XmlRpcValue& item = value[e];
    core::SceneEntry entry;
    if (item.getType() == XmlRpc::XmlRpcValue::TypeString)
    {
      entry.file = std::string(item);
      config.map_models.push_back(entry);
      continue;
    }
    if (item.getType() != XmlRpc::XmlRpcValue::TypeStruct)
      wrongType(name, item, "a file name or a dictionary {file, pose, scale}");
    for (auto it = item.begin(); it != item.end(); ++it)
      if (it->first != "file" && it->first != "pose" && it->first != "scale")
        wrongType(name, item, "only the keys file, pose and scale (not '" + it->first + "')");
    if (!item.hasMember("file") || item["file"].getType() != XmlRpc::XmlRpcValue::TypeString)
      wrongType(name, item, "a string in field file");
    entry.file = std::string(item["file"]);
    if (item.hasMember("pose"))
    {
      XmlRpc::XmlRpcValue& pose = item["pose"];
      if (pose.getType() != XmlRpc::XmlRpcValue::TypeArray || pose.size() != 6)
        wrongType(name + ".pose", pose, "a list of 6 numbers [x, y, z, roll, pitch, yaw]");
      for (int i = 0; i < 6; ++i)
      {
        if (!isNumber(pose[i]))
          wrongType(name + ".pose", pose, "a list of 6 numbers [x, y, z, roll, pitch, yaw]");
        entry.placement.pose[i] = asDouble(pose[i]);
      }
    }
    if (item.hasMember("scale"))
    {
      if (!isNumber(item["scale"]))
        wrongType(name + ".scale", item["scale"], "a number");
      entry.placement.scale = asDouble(item["scale"]);
    }
    config.map_models.push_back(entry);
  }
}

void readStringList(const ros::NodeHandle& nh, const std::string& name, std::vector<std::string>& field)
{
  XmlRpc::XmlRpcValue value;
  if (!nh.getParam(name, value))
    return;
  if (value.getType() != XmlRpc::XmlRpcValue::TypeArray)
    wrongType(name, value, "a list of strings");
  field.clear();
  for (int i = 0; i < value.size(); ++i)
  {
    if (value[i].getType() != XmlRpc::XmlRpcValue::TypeString)
      wrongType(name, value, "a list of strings");
    field.push_back(std::string(value[i]));
  }
}

/// `initial_grid: {fit: true, grid_size: g, margin: m, z_min: .., z_max: .., origin_z: ..}` (only grid_size required).
void readInitialFit(XmlRpc::XmlRpcValue& value, core::MapBuilderConfig& config)
{
  const std::string expected = "with fit: true, only the fields grid_size, margin, z_min, z_max and origin_z";
  for (auto it = value.begin(); it != value.end(); ++it)
    if (it->first != "fit" && it->first != "grid_size" && it->first != "margin" && it->first != "z_min" &&
        it->first != "z_max" && it->first != "origin_z")
      wrongType("initial_grid", value, expected + " (not '" + it->first + "')");
  if (!value.hasMember("grid_size") || !isNumber(value["grid_size"]))
    wrongType("initial_grid", value, "a number in field grid_size");
  core::GridFitRequest& fit = config.initial_fit;
  fit.grid_size = asDouble(value["grid_size"]);
  if (value.hasMember("margin"))
  {
    if (!isNumber(value["margin"]))
      wrongType("initial_grid", value, "a number in field margin");
    fit.margin_m = asDouble(value["margin"]);
  }
  std::pair<const char*, std::optional<double>*> optional_fields[] = { { "z_min", &fit.z_min },
                                                                       { "z_max", &fit.z_max },
                                                                       { "origin_z", &fit.origin_z } };
  for (auto& field : optional_fields)
  {
    if (!value.hasMember(field.first))
      continue;
    if (!isNumber(value[field.first]))
      wrongType("initial_grid", value, std::string("a number in field ") + field.first);
    *field.second = asDouble(value[field.first]);
  }
  config.has_initial_grid = true;
  config.initial_grid_fit = true;
}

void readInitialGrid(const ros::NodeHandle& nh, core::MapBuilderConfig& config)
{
  XmlRpc::XmlRpcValue value;
  if (!nh.getParam("initial_grid", value))
    return;
  if (value.getType() != XmlRpc::XmlRpcValue::TypeStruct)
    wrongType("initial_grid", value, "a dictionary of the eight set_grid fields, or {fit: true, grid_size: ...}");
  if (value.hasMember("fit"))
  {
    if (value["fit"].getType() != XmlRpc::XmlRpcValue::TypeBoolean)
      wrongType("initial_grid", value, "true or false in field fit");
    if (bool(value["fit"]))
    {
      readInitialFit(value, config);
      return;
    }
  }
  const char* doubles[] = { "origin_x", "origin_y", "origin_z", "grid_size" };
  double* double_fields[] = { &config.initial_grid.origin_x, &config.initial_grid.origin_y,
                              &config.initial_grid.origin_z, &config.initial_grid.grid_size };
  for (int i = 0; i < 4; ++i)
  {
    if (!value.hasMember(doubles[i]) || !isNumber(value[doubles[i]]))
      wrongType("initial_grid", value, std::string("a number in field ") + doubles[i]);
    *double_fields[i] = asDouble(value[doubles[i]]);
  }
  const char* counts[] = { "grid_number_x", "grid_number_y", "grid_number_z_hi", "grid_number_z_lo" };
  std::int16_t* count_fields[] = { &config.initial_grid.grid_number_x, &config.initial_grid.grid_number_y,
                                   &config.initial_grid.grid_number_z_hi, &config.initial_grid.grid_number_z_lo };
  for (int i = 0; i < 4; ++i)
  {
    if (!value.hasMember(counts[i]) || value[counts[i]].getType() != XmlRpc::XmlRpcValue::TypeInt ||
        int(value[counts[i]]) < SHRT_MIN || int(value[counts[i]]) > SHRT_MAX)
      wrongType("initial_grid", value, std::string("an int16 in field ") + counts[i]);
    *count_fields[i] = std::int16_t(int(value[counts[i]]));
  }
  config.has_initial_grid = true;
}
}  // namespace

core::MapBuilderConfig loadConfig(const ros::NodeHandle& private_nh)
{
  core::MapBuilderConfig config;
  read(private_nh, "map_model", config.map_model);
  readPose(private_nh, config.placement);
  read(private_nh, "model_scale", config.placement.scale);
  readMapModels(private_nh, config);
  readStringList(private_nh, "exclude_models", config.model_options.exclude_models);
  std::string geometry_source = core::toString(config.model_options.geometry_source);
  read(private_nh, "geometry_source", geometry_source);
  if (geometry_source != "collision" && geometry_source != "visual")
    throw core::ParameterError("invalid parameter ~geometry_source = " + geometry_source +
                               ": expected \"collision\" or \"visual\"");
  config.model_options.geometry_source = core::parseGeometrySource(geometry_source);
  read(private_nh, "strict_world", config.model_options.strict_world);
  read(private_nh, "scene_name", config.scene_name);
  read(private_nh, "probability_data_file", config.probability_data_file);
  read(private_nh, "reuse_latest_archive", config.reuse_latest_archive);
  read(private_nh, "frame_id", config.frame_id);
  read(private_nh, "fill_interior", config.fill_interior);
  read(private_nh, "ground_clearance", config.ground_clearance);
  read(private_nh, "projection_max_height", config.projection_max_height);
  config.max_cells = std::uint64_t(readInteger(private_nh, "max_cells", (long long)config.max_cells, 1, 1LL << 40));
  config.max_dense_cells =
      std::uint64_t(readInteger(private_nh, "max_dense_cells", (long long)config.max_dense_cells, 1, 1LL << 40));
  read(private_nh, "publish_markers", config.publish_markers);
  config.max_marker_cubes =
      std::uint64_t(readInteger(private_nh, "max_marker_cubes", (long long)config.max_marker_cubes, 1, 1LL << 40));
  config.threads = int(readInteger(private_nh, "threads", config.threads, 0, 1024));
  read(private_nh, "load_cache", config.load_cache.enabled);
  read(private_nh, "load_cache_dir", config.load_cache.directory);
  config.load_cache.max_mb =
      readInteger(private_nh, "load_cache_max_mb", config.load_cache.max_mb, 1, core::MAX_LOAD_CACHE_MAX_MB);
  read(private_nh, "load_in_worker", config.load_worker.enabled);
  config.load_worker.memory_limit_mb =
      readInteger(private_nh, "load_memory_limit_mb", config.load_worker.memory_limit_mb, 256, core::MAX_LOAD_LIMIT_MB);
  read(private_nh, "load_time_limit", config.load_worker.time_limit_s);
  config.load_worker.output_limit_mb =
      readInteger(private_nh, "load_output_limit_mb", config.load_worker.output_limit_mb, 1, core::MAX_LOAD_LIMIT_MB);
  readInitialGrid(private_nh, config);
  config.validate();
  return config;
}

std::vector<core::SceneEntry> resolveSceneEntries(const core::MapBuilderConfig& config)
{
  std::vector<core::SceneEntry> entries = config.sceneEntries();
  for (std::size_t e = 0; e < entries.size(); ++e)
  {
    try
    {
      entries[e].file = resolveModelPath(entries[e].file);
    }
    catch (const core::ParameterError& error)
    {
      if (config.map_models.empty())
        throw;
      throw core::ParameterError("map_models[" + std::to_string(e) + "]: " + error.what());
    }
  }
  return entries;
}

std::string absolutePath(const std::string& path)
{
  if (path.empty() || path[0] == '/')
    return path;
  char buffer[PATH_MAX];
  if (!getcwd(buffer, sizeof(buffer)))
    return path;
  return std::string(buffer) + "/" + path;
}

std::string resolveModelPath(const std::string& map_model)
{
  if (map_model.empty())
    return core::findRosPackage("map_builder") + "/models/" + core::DEFAULT_MODEL_FILE;
  const std::string scheme = "package://";
  if (map_model.compare(0, scheme.size(), scheme) == 0)
  {
    const std::string rest = map_model.substr(scheme.size());
    const std::size_t slash = rest.find('/');
    const std::string package = rest.substr(0, slash);
    // The core's resolver, not rospack's: package:// then means the same here as inside the worlds and
    // robots the core loads, and in the ROS 2 node and the Python module, which have no rospack.
    const std::string package_path = core::findRosPackage(package);
    if (package_path.empty())
      throw core::ParameterError("invalid parameter ~map_model = " + map_model + ": ROS package '" + package +
                                 "' not found on ROS_PACKAGE_PATH");
    return slash == std::string::npos ? package_path : package_path + rest.substr(slash);
  }
  // A relative name that does not exist here is looked up as gzserver looks up the world it is
  // given (worlds/empty.world through GAZEBO_RESOURCE_PATH and the gazebo_media_path exports).
  const std::string name = map_model.compare(0, 7, "file://") == 0 ? map_model.substr(7) : map_model;
  return absolutePath(core::resolveModelFileName(name));
}

}  // namespace map_builder
