#pragma once

#include "map_builder/core/dense_grid.h"
#include "map_builder/core/octomap_conversion.h"
#include "map_builder/core/projection_2d.h"
#include "map_builder/core/triangle_mesh.h"
#include "map_builder/core/voxelizer.h"

#include <cstddef>
#include <cstdint>
#include <cstring>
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

namespace detail
{
/// The high bit of each byte of `bytes` that is not zero (byte-wise: the bytes keep their memory order).
inline std::uint64_t nonZeroBytes(std::uint64_t bytes)
{
  constexpr std::uint64_t LOW7 = 0x7F7F7F7F7F7F7F7FULL;
  return (((bytes & LOW7) + LOW7) | bytes) & ~LOW7;
}

inline std::uint64_t load8(const std::uint8_t* bytes)
{
  std::uint64_t word;
  std::memcpy(&word, bytes, sizeof(word));
  return word;
}

/**
 * The scan behind forEachVisibleOccupiedCell(): calls visit(i, j, k, visible) in index order for
 * runs of up to 8 cells of row (j, k) starting at cell i, where byte b of `visible` (in memory
 * order) is non-zero when cell i + b is an occupied cell not buried by six occupied neighbours.
 */
template <typename Visit>
void forEachVisibleWord(const DenseGrid& grid, Visit&& visit)
{
  const GridSpec& spec = grid.spec();
  const int nx = spec.nx(), ny = spec.ny(), nz = spec.nz();
  if (grid.cells().size() != spec.cellCount())
    return;
  const std::uint8_t* cells = grid.cells().data();
  const std::ptrdiff_t stride_y = nx, stride_z = std::ptrdiff_t(nx) * ny;
  std::uint64_t one_cell = 0;  // byte 0 set
  std::memset(&one_cell, 0x80, 1);
  for (int k = 0; k < nz; ++k)
  {
    for (int j = 0; j < ny; ++j)
    {
      const std::uint8_t* row = cells + stride_z * k + stride_y * j;
      const bool inner_row = j > 0 && j + 1 < ny && k > 0 && k + 1 < nz;
      int i = 0;
      while (i < nx)
      {
        if (i + 8 <= nx)
        {
          const std::uint64_t occupied = nonZeroBytes(load8(row + i));
          if (occupied == 0 || !inner_row)
          {
            if (occupied)
              visit(i, j, k, occupied);  // on a face of the grid every occupied cell shows
            i += 8;
            continue;
          }
          if (i > 0 && i + 9 <= nx)
          {
            // Each neighbour word lines up byte for byte with the cells'.
            const std::uint64_t buried =
                nonZeroBytes(load8(row + i - 1)) & nonZeroBytes(load8(row + i + 1)) &
                nonZeroBytes(load8(row + i - stride_y)) & nonZeroBytes(load8(row + i + stride_y)) &
                nonZeroBytes(load8(row + i - stride_z)) & nonZeroBytes(load8(row + i + stride_z));
            const std::uint64_t visible = occupied & ~buried;
            if (visible)
              visit(i, j, k, visible);
            i += 8;
            continue;
          }
        }
        // The ends of the rows.
        const bool buried = inner_row && i > 0 && i + 1 < nx && row[i - 1] && row[i + 1] && row[i - stride_y] &&
                            row[i + stride_y] && row[i - stride_z] && row[i + stride_z];
        if (row[i] && !buried)
          visit(i, j, k, one_cell);
        ++i;
      }
    }
  }
}
}  // namespace detail

/**
 * Calls f(i, j, k) for every occupied cell a CUBE_LIST marker of the grid shows, in index order
 * (SPEC section 1): every occupied cell except those whose six face neighbours are all occupied
 * (cells on the grid's faces always show). Eight cells are tested at a time, so on a mostly empty
 * grid this costs little more than the calls. Size the marker's arrays first with
 * countVisibleOccupiedCells().
 * @returns the number of calls.
 */
template <typename F>
std::uint64_t forEachVisibleOccupiedCell(const DenseGrid& grid, F&& f)
{
  std::uint64_t calls = 0;
  detail::forEachVisibleWord(grid, [&](int i, int j, int k, std::uint64_t visible) {
    std::uint8_t bytes[8];
    std::memcpy(bytes, &visible, sizeof(bytes));
    for (int b = 0; b < 8; ++b)
    {
      if (bytes[b])
      {
        f(i + b, j, k);
        ++calls;
      }
    }
  });
  return calls;
}

/// The number of calls forEachVisibleOccupiedCell() makes, counted eight cells at a time.
std::uint64_t countVisibleOccupiedCells(const DenseGrid& grid);

}  // namespace map_builder::core