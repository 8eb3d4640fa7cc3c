#include "memory_floor.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>

#include "build_paths.h"
#include "map_builder/util/parallel_for.h"

namespace map_builder::bench
{
namespace mb = map_builder::core;

double MemoryFloor::bytes() const
{
  double total = 0.0;
  for (const FloorBuffer& buffer : buffers)
  {
    total += double(buffer.bytes);
  }
  return total;
}

double MemoryFloor::seconds() const
{
  double total = 0.0;
  for (const FloorBuffer& buffer : buffers)
  {
    total += buffer.copy.median();
  }
  return total;
}

double MemoryFloor::hotSeconds() const
{
  double total = 0.0;
  for (const FloorBuffer& buffer : buffers)
  {
    total += buffer.copy_hot.median();
  }
  return total;
}

double MemoryFloor::bandwidth() const
{
  const double s = seconds();
  return measured() && s > 0.0 ? bytes() / s : 0.0;
}

MemoryFloor floorBuffers(const PublishedBytes& published)
{
  const map_builder::SetGridMessages& m = published.messages;
  MemoryFloor floor;
  const auto add = [&](const char* name, std::size_t bytes)
  {
    if (bytes)
    {
      floor.buffers.push_back({ name, bytes, {}, {} });
    }
  };
  // Every message publish() sends (runSetGrid()), the in-place ones (grid_3d, the OctoMaps, the markers)
  // being their maps' own buffers, counted once; then the 2D maps the output keeps.
  add("grid_3d", m.grid_3d.bytes.num_bytes);
  add("octomap_full", m.octomap_full.bytes.num_bytes);
  add("octomap_binary", m.octomap_binary.bytes.num_bytes);
  add("markers", m.markers.bytes.num_bytes);
  add("map message", published.sent[0].num_bytes);
  add("map_metadata", published.sent[1].num_bytes);
  add("map_offset", published.sent[5].num_bytes);
  add("2D map (the build's)", m.maps->map2d.size());
  add("2D map (OccupancyGrid)", m.map.data.size());
  return floor;
}

void timeFloorCopies(MemoryFloor& floor, int threads)
{
  std::size_t largest = 0;
  for (const FloorBuffer& buffer : floor.buffers)
  {
    largest = std::max(largest, buffer.bytes);
  }
  // The source is resident (written before any copy), as the path's inputs are: only the destination's
  // pages are fresh.
  const std::unique_ptr<std::uint8_t[]> source(new std::uint8_t[largest]);
  for (std::size_t n = 0; n < largest; ++n)
  {
    source[n] = std::uint8_t(n * 131 + 7);
  }
  const int parts = mb::resolveThreads(threads);
  for (FloorBuffer& buffer : floor.buffers)
  {
    std::unique_ptr<std::uint8_t[]> destination;
    const std::size_t bytes = buffer.bytes;
    const auto copy = [&]()
    {
      if (bytes < FLOOR_SPLIT_MIN_BYTES || parts == 1)
      {
        std::memcpy(destination.get(), source.get(), bytes);
        return;
      }
      // Parts of whole pages, one per thread.
      const std::size_t part = (bytes / std::size_t(parts) + 4095) / 4096 * 4096;
      mb::parallelFor(parts, parts,
                      [&](int p)
                      {
                        const std::size_t begin = std::min(bytes, part * std::size_t(p));
                        const std::size_t end = std::min(bytes, begin + part);
                        std::memcpy(destination.get() + begin, source.get() + begin, end - begin);
                      });
    };
    const Timing fresh = timeRuns(
        1,
        [&]()
        {
          destination.reset(new std::uint8_t[bytes]);
          copy();
        },
        [&]() { destination.reset(); });
    buffer.copy.seconds.push_back(fresh.seconds.front());
    const Clock::time_point start = Clock::now();
    copy();
    buffer.copy_hot.seconds.push_back(secondsSince(start));
  }
}

}  // namespace map_builder::bench
