#pragma once

#include <geometry_msgs/PointStamped.h>
#include <map_builder/FitGrid.h>
#include <map_builder/GridSpec.h>
#include <map_builder/ProbabilityGrid.h>
#include <map_builder/SetGrid.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/OccupancyGrid.h>
#include <octomap/OcTree.h>
#include <octomap_msgs/Octomap.h>

#include <cstdint>
#include <string>
#include <vector>

#include "map_builder/build/grid_fitting.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/io/probability_archive.h"
#include "map_builder/octomap/octomap_conversion.h"

namespace map_builder
{
/// The eight fields of a SetGrid request, in doc/contract.md section 1's struct (no validation).
core::GridSpec fromSetGridRequest(const SetGrid::Request& request);

/// A FitGrid request's fit (each has_<name> flag sets its optional value; no validation).
core::GridFitRequest fromFitGridRequest(const FitGrid::Request& request);

core::GridSpec fromMsg(const map_builder::GridSpec& msg);
map_builder::GridSpec toMsg(const core::GridSpec& spec);

/// Resolution g, NX x NY cells, origin (ox, oy, oz) with identity orientation: cell (i, j) of the
/// map is column i, row j of doc/contract.md section 1, so the OccupancyGrid's row-major data needs no flip.
nav_msgs::MapMetaData toMapMetaData(const core::GridSpec& spec, const ros::Time& load_time);

/// 100 where `map2d` is non-zero, 0 elsewhere (every cell inside the grid is known).
nav_msgs::OccupancyGrid toOccupancyGrid(const core::GridSpec& spec, const std::vector<std::uint8_t>& map2d,
                                        const std_msgs::Header& header);

/// The grid origin (origin_x, origin_y, origin_z), for localisation.
geometry_msgs::PointStamped toMapOffset(const core::GridSpec& spec, const std_msgs::Header& header);

/// octomap_msgs/Octomap from a serialised tree: binary (free/occupied bits, as octomap_server's
/// octomap_binary) or full (log-odds). @throws core::MapBuilderError if that payload was not made.
octomap_msgs::Octomap toOctomapMsg(const core::OctomapPayload& payload, bool binary, const std_msgs::Header& header);

/// An archive's probabilities (stored as float64) as the float32 message, with its time and path.
ProbabilityGrid toProbabilityGrid(const core::ProbabilityArchive& archive, const std::string& source_file,
                                  const std_msgs::Header& header);

}  // namespace map_builder
