#pragma once

#include "map_builder/core/dense_grid.h"
#include "map_builder/core/projection_2d.h"
#include "map_builder/core/triangle_mesh.h"
#include "map_builder/core/voxelizer.h"

#include <octomap/OcTree.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace map_builder::core
{
/// What one grid build produces: the maps every deployment (node, CLI, benchmark) publishes.
struct BuiltMaps
{
  DenseGrid grid;                        ///< SPEC section 2, surface or interior-filled
  std::vector<std::uint8_t> map2d;       ///< SPEC section 3, NX*NY bytes, 1 occupied
  std::shared_ptr<octomap::OcTree> octree;  ///< SPEC section 4
  std::uint64_t occupied_3d = 0;
  std::uint64_t occupied_2d = 0;
  double voxelize_seconds = 0.0;
  double project_seconds = 0.0;
  double octomap_seconds = 0.0;
};

struct BuildOptions
{
  VoxelizeOptions voxelize;
  ProjectionOptions projection;
  std::uint64_t max_cells = DEFAULT_MAX_CELLS;
};

/**
 * Validates `spec` (SPEC section 1, with `options.max_cells`), then voxelises with the fast
 * voxeliser, projects the 2D map and builds the OctoMap.
 * @throws GridSpecError for an invalid spec, before any work is done.
 */
BuiltMaps buildMaps(const TriangleMesh& mesh, const GridSpec& spec, const BuildOptions& options);

}  // namespace map_builder::core