#pragma once

#include "map_builder/core/dense_grid.h"
#include "map_builder/core/octomap_conversion.h"
#include "map_builder/core/projection_2d.h"
#include "map_builder/core/triangle_mesh.h"
#include "map_builder/core/voxelizer.h"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace map_builder::core
{
/// What one grid build produces: the maps every deployment (node, CLI, benchmark) publishes.
struct BuiltMaps
{
  DenseGrid grid;                        ///< SPEC section 2, surface or interior-filled
  std::vector<std::uint8_t> map2d;       ///< SPEC section 3, NX*NY bytes, 1 occupied
  /// SPEC section 4, serialised (no OcTree is built): `octomap.binary` / `octomap.full` are the
  /// `data` of the octomap_binary / octomap_full messages and the .bt / .ot payloads.
  OctomapPayload octomap;
  std::uint64_t occupied_3d = 0;
  std::uint64_t occupied_2d = 0;
  double voxelize_seconds = 0.0;
  double project_seconds = 0.0;  ///< wall time of the 2D projection (it may overlap the OctoMap's)
  double octomap_seconds = 0.0;  ///< wall time of serializeOctomap()
};

struct BuildOptions
{
  VoxelizeOptions voxelize;
  ProjectionOptions projection;
  std::uint64_t max_cells = DEFAULT_MAX_CELLS;
  /// Optional work on the finished 3D grid, e.g. building the grid_3d and the marker messages: each
  /// is called once, from one of the build's threads, while the OctoMap, the 2D map and the other
  /// consumers are made from the same read-only grid. Put the longest first. An exception one
  /// throws fails the build.
  std::vector<std::function<void(const DenseGrid&)>> grid_consumers;
  /// Optional work on the finished OctoMap payloads (e.g. building their messages), called once on
  /// the OctoMap's thread right after it, while the grid consumers may still run. An exception it
  /// throws fails the build.
  std::function<void(const OctomapPayload&)> octomap_consumer;
};

/**
 * Validates `spec` (SPEC section 1, with `options.max_cells`), then voxelises with the fast
 * voxeliser, and serialises the OctoMap (serializeOctomap(), both payloads), projects the 2D map
 * and calls `options.grid_consumers`; with more than one thread (`options.voxelize.threads`) these
 * run side by side. The maps never depend on the thread count.
 * @throws GridSpecError for an invalid spec, before any work is done.
 */
BuiltMaps buildMaps(const TriangleMesh& mesh, const GridSpec& spec, const BuildOptions& options);

/// The largest freed buffer keepFreedMemoryForReuse() makes the allocator keep (glibc's upper limit).
constexpr std::size_t REUSED_BUFFER_MAX_BYTES = std::size_t(32) << 20;

/**
 * Process-wide allocator policy for a map server, to call once at start-up (the node's main or
 * the nodelet's onInit, the benchmark's main): freed buffers of up to REUSED_BUFFER_MAX_BYTES, and
 * up to 256 MiB of free heap, stay in the process instead of going back to the system, so the next
 * set_grid reuses them rather than faulting in fresh pages (on the 2-core VMs a fresh page costs
 * 2-3 us, 0.75 ms per MB: a 10M-cell set_grid's 70 MB of grid, payloads and messages cost more than
 * its voxelisation). The resident size then stays near the largest build's peak; the peak itself
 * does not change. glibc only; elsewhere nothing happens.
 * @returns whether the policy was applied.
 */
bool keepFreedMemoryForReuse();

}  // namespace map_builder::core