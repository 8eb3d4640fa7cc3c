#include "map_builder/core/occupied_cubes.h"

#include "map_builder/core/errors.h"

#include <string>

namespace map_builder::core
{
namespace
{
/// Per level and z: the occupied leaves, and the inner nodes with an occupied leaf below.
struct CubeCounts
{
  std::vector<std::uint64_t> leaves[OCTREE_ROOT_LEVEL + 1];
  std::vector<std::uint64_t> inners[OCTREE_ROOT_LEVEL + 1];

  CubeCounts()
  {
    for (unsigned level = 0; level <= OCTREE_ROOT_LEVEL; ++level)
    {
      leaves[level].assign(std::size_t(65536) >> level, 0);
      inners[level].assign(std::size_t(65536) >> level, 0);
    }
  }
  void inner(unsigned, int, int, int, const ChildCode (&)[8]) {}
  void leaf(unsigned level, int, int, int z, bool occupied)
  {
    if (occupied)
      ++leaves[level][std::size_t(z)];
  }
  void innerDone(unsigned level, int, int, int z, bool occupied)
  {
    if (occupied)
      ++inners[level][std::size_t(z)];
  }
};

std::uint64_t sum(const std::vector<std::uint64_t>& counts)
{
  std::uint64_t total = 0;
  for (const std::uint64_t n : counts)
    total += n;
  return total;
}
}  // namespace

OccupiedCubes::OccupiedCubes(const OctomapPayload& payload, std::uint64_t max_cubes)
  : binary_(&payload.binary), resolution_(payload.resolution)
{
  if (max_cubes == 0)
    throw MapBuilderError("max_marker_cubes = 0: at least one cube must be allowed");
  CubeCounts counts;
  walkBinaryStream(payload.binary, counts);

  std::uint64_t leaves_at_or_above[OCTREE_ROOT_LEVEL + 2] = {};
  for (unsigned level = OCTREE_ROOT_LEVEL + 1; level-- > 0;)
    leaves_at_or_above[level] = leaves_at_or_above[level + 1] + sum(counts.leaves[level]);
  leaf_count_ = leaves_at_or_above[0];
  // Merging at a higher level never adds cubes: each occupied node replaces at least one.
  for (min_level_ = 0; min_level_ < OCTREE_ROOT_LEVEL; ++min_level_)
  {
    count_ = leaves_at_or_above[min_level_] + sum(counts.inners[min_level_]);
    if (count_ <= max_cubes)
      break;
  }
  if (min_level_ == OCTREE_ROOT_LEVEL)
    count_ = leaves_at_or_above[OCTREE_ROOT_LEVEL] + sum(counts.inners[OCTREE_ROOT_LEVEL]);

  for (unsigned level = min_level_; level <= OCTREE_ROOT_LEVEL; ++level)
  {
    for (std::size_t z = 0; z < counts.leaves[level].size(); ++z)
    {
      const std::uint64_t n = counts.leaves[level][z] + (level == min_level_ ? counts.inners[level][z] : 0);
      if (n)
        slabs_.push_back({ level, int(z), n });
    }
  }
}

}  // namespace map_builder::core
