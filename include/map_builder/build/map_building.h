#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "map_builder/build/projection_2d.h"
#include "map_builder/geometry/dense_grid.h"
#include "map_builder/geometry/triangle_mesh.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/voxel/voxelizer.h"

namespace map_builder::core
{
/// What one grid build produces: the maps every deployment (node, CLI, benchmark) publishes.
struct BuiltMaps
{
  /// Built tile by tile (more cells than BuildOptions::max_dense_cells): `grid` is then empty
  /// (no cells, default spec), and the 2D map and the OctoMap are all there is.
  bool tiled = false;
  GridSpec spec;  ///< the grid built (buildMaps() sets it either way)
  /// The grid built: `spec` of a tiled build, the dense grid's own spec otherwise.
  const GridSpec& gridSpec() const { return tiled ? spec : grid.spec(); }
  DenseGrid grid;                   ///< doc/contract.md section 2, surface or interior-filled
  std::vector<std::uint8_t> map2d;  ///< doc/contract.md section 3, NX*NY bytes, 1 occupied
  /// doc/contract.md section 4, serialised (no OcTree is built): `octomap.binary` / `octomap.full` are the
  /// `data` of the octomap_binary / octomap_full messages and the .bt / .ot payloads.
  OctomapPayload octomap;
  std::uint64_t occupied_3d = 0;
  std::uint64_t occupied_2d = 0;
  /// Wall time of each stage. The 2D projection may overlap the OctoMap's; in a tiled build every
  /// stage runs per tile, and each figure is that stage's time summed over the tiles, divided by the
  /// threads that built them.
  double voxelize_seconds = 0.0;
  double project_seconds = 0.0;
  double octomap_seconds = 0.0;  ///< serializeOctomap(), or the tiles' subtrees and their assembly
};

struct BuildOptions
{
  VoxelizeOptions voxelize;
  ProjectionOptions projection;
  std::uint64_t max_cells = DEFAULT_MAX_CELLS;
  /// Grids of more cells are built tile by tile (buildsInTiles()).
  std::uint64_t max_dense_cells = DEFAULT_MAX_DENSE_CELLS;
  /// Whether to make OctomapPayload::full (a tool that writes the .ot straight from the binary
  /// payload, expandFullStream(), does without it).
  bool octomap_full = true;
  /// Free bytes in front of each OctoMap payload, for its message's header (the grid's are
  /// `voxelize.headroom_bytes`).
  OctomapHeadroom octomap_headroom;
  /// Optional work on the finished 3D grid: each is called once, from one of the build's threads,
  /// while the OctoMap and the other consumers are made from the same read-only grid. Put the
  /// longest first. An exception one throws fails the build.
  std::vector<std::function<void(const DenseGrid&)>> grid_consumers;
  /// Optional work on the finished OctoMap payloads (e.g. building their messages and the markers),
  /// called once when the OctoMap and the grid consumers are done, while the 2D map is projected on
  /// another thread. An exception it throws fails the build.
  std::function<void(const OctomapPayload&)> octomap_consumer;
};

/// True when buildMaps() builds `spec` tile by tile: it has more cells than `max_dense_cells`.
bool buildsInTiles(const GridSpec& spec, std::uint64_t max_dense_cells);

/**
 * Checks what buildMaps() checks before any work: `spec` (doc/contract.md section 1, with
 * `options.max_cells`), and for a grid built in tiles that fill_interior is off (it needs the
 * connectivity of the whole grid at once).
 * @throws GridSpecError naming the field, its value and the reason.
 */
void checkBuild(const GridSpec& spec, const BuildOptions& options);

/**
 * checkBuild(), then voxelises with the fast voxeliser, serialises the OctoMap (serializeOctomap(),
 * both payloads) beside `options.grid_consumers`, then projects the 2D map beside
 * `options.octomap_consumer`; with more than one thread (`options.voxelize.threads`) each pair runs
 * side by side. A grid of more
 * than `options.max_dense_cells` cells is built tile by tile instead (buildMapsInTiles()): the
 * same 2D map and OctoMap, byte for byte, no dense grid, and the grid consumers are not called
 * (the OctoMap consumer is).
 * The maps never depend on the thread count.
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

/**
 * Gives the heap's free pages back to the system, once, after a model is loaded: a parser's
 * temporaries (assimp, Coin3D, sdformat) can peak at several times the triangles they leave, and
 * freed heap memory stays resident until trimmed, beside the grid that is built next. glibc only;
 * elsewhere nothing happens.
 */
void releaseFreedMemory();

}  // namespace map_builder::core