#pragma once
// map_builder_bench's memory floor of the set_grid path: the bytes the path must write (every buffer
// it fills that is then published or kept), each copied by memcpy into fresh pages in the same run.

#include <cstddef>
#include <string>
#include <vector>

#include "timing.h"

namespace map_builder::bench
{
struct PublishedBytes;  // build_paths.h

/// Buffers at least this large are copied on every thread (the path fills its large buffers on every
/// thread); smaller ones on one (the path writes them on one, and starting threads would cost more).
constexpr std::size_t FLOOR_SPLIT_MIN_BYTES = std::size_t(1) << 20;

/// One buffer the set_grid path fills and then publishes or keeps, and its memcpy's timed runs.
struct FloorBuffer
{
  std::string name;
  std::size_t bytes = 0;
  Timing copy;      ///< into fresh pages: the floor
  Timing copy_hot;  ///< into pages already resident, for comparison (what the page faults cost)
};

/// The memory floor of one case's set_grid path (doc/benchmark.md).
struct MemoryFloor
{
  std::vector<FloorBuffer> buffers;

  bool measured() const { return !buffers.empty() && buffers.front().copy.measured(); }
  double bytes() const;
  /// The sum of each buffer's median copy time: the time the path's bytes take to write, at memcpy's
  /// bandwidth into fresh pages.
  double seconds() const;
  /// bytes() / seconds(), bytes per second; 0 when not measured.
  double bandwidth() const;
  /// seconds() for the copies into resident pages.
  double hotSeconds() const;
};

/**
 * The buffers a set_grid writes and then publishes or keeps, from its output: the grid_3d, octomap_binary,
 * octomap_full and marker messages (each one buffer, the maps' own: roscpp sends them as they are), the
 * map, map_metadata and map_offset messages publish() serialises, and the 2D map twice more (the build's,
 * kept with the maps, and the OccupancyGrid struct's copy, kept for static_map). Scratch buffers freed by
 * the build (the OctoMap's occupancy masks, the marker cubes) are not counted.
 */
MemoryFloor floorBuffers(const PublishedBytes& published);

/**
 * One timed memcpy per buffer of `floor`, each from a resident source into a buffer just allocated
 * (fresh pages, from a trimmed heap, as timeRuns() starts every stage), on `threads` threads for
 * buffers of at least FLOOR_SPLIT_MIN_BYTES, then once more into the same, now resident, pages;
 * appends a run to each buffer's timings.
 */
void timeFloorCopies(MemoryFloor& floor, int threads);

}  // namespace map_builder::bench
