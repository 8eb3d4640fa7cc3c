#pragma once

#include <ros/node_handle.h>

#include <string>
#include <vector>

#include "map_builder/map_builder_config.h"

namespace map_builder
{
/**
 * Reads every private parameter of doc/contract.md section 7, each with core::MapBuilderConfig's field as its
 * default, and validates the result.
 * @throws core::ParameterError naming the parameter, its value and the reason (wrong type included).
 */
core::MapBuilderConfig loadConfig(const ros::NodeHandle& private_nh);

/**
 * Resolves a model path: "package://pkg/rel" through core::findRosPackage() (rospack's rules on
 * ROS_PACKAGE_PATH), a relative path against the working directory, an empty one to this
 * package's default sample world.
 * @throws core::ParameterError when a package:// package is unknown.
 */
std::string resolveModelPath(const std::string& map_model);

/**
 * The scene to load (core::MapBuilderConfig::sceneEntries(): `map_models`, or `map_model` with its
 * pose and scale) with every file resolved by resolveModelPath(); pass it to core::loadScene().
 * @throws core::ParameterError when a package:// package is unknown (naming the map_models entry).
 */
std::vector<core::SceneEntry> resolveSceneEntries(const core::MapBuilderConfig& config);

/// A relative path made absolute against the working directory; absolute paths unchanged.
std::string absolutePath(const std::string& path);

}  // namespace map_builder
