#pragma once

// Private to src/io: the checks and the pixel rule the map file writers share (map_files.cpp).

#include <cstdint>
#include <string>
#include <vector>

#include "map_builder/geometry/grid_spec.h"
#include "map_builder/octomap/octomap_conversion.h"

namespace map_builder::core
{
namespace detail
{
/// @throws MapBuilderError naming `path` unless `map2d` holds one byte per cell of the grid's layer (at least 1 x 1).
void checkMap2d(const std::string& path, const GridSpec& spec, const std::vector<std::uint8_t>& map2d);

/// The map_saver pixel of a 2D map cell: 0 (black) occupied, 254 free; 205 (unknown) never occurs.
inline std::uint8_t mapPixel(std::uint8_t cell)
{
  return cell ? 0 : 254;
}

/**
 * @throws MapBuilderError naming `path` unless `payload` is one of a tree of payload.node_count
 * nodes: it always has its root, 2 bytes of binary data per inner node, 5 bytes of full data per
 * node. A full file (`binary` false) is written from the binary data when the full data was not made.
 */
void checkOctomapPayload(const std::string& path, const OctomapPayload& payload, bool binary);

}  // namespace detail
}  // namespace map_builder::core
