#include "map_builder/octomap/occupied_cubes.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "map_builder/util/errors.h"

namespace map_builder::core
{
namespace
{
/// Per level and z (from first[level]): the occupied leaves, and the inner nodes with an occupied
/// leaf below.
struct CubeCounts
{
  std::vector<std::uint64_t> leaves[OCTREE_ROOT_LEVEL + 1];
  std::vector<std::uint64_t> inners[OCTREE_ROOT_LEVEL + 1];
  int first[OCTREE_ROOT_LEVEL + 1];

  explicit CubeCounts(std::pair<int, int> z_keys)
  {
    for (unsigned level = 0; level <= OCTREE_ROOT_LEVEL; ++level)
    {
      first[level] = z_keys.first >> level;
      const std::size_t count = std::size_t((z_keys.second >> level) - first[level] + 1);
      leaves[level].assign(count, 0);
      inners[level].assign(count, 0);
    }
  }
  // The occupied leaves are counted from their parent's codes: children 0-3 lie at z 2z, 4-7 at 2z + 1.
  static constexpr bool VISITS_LEAVES = false;
  void inner(unsigned level, int, int, int z, std::uint16_t codes)
  {
    const std::uint16_t occupied = (codes >> 1) & ~codes & 0x5555;  // code 2: an occupied leaf
    if (occupied & 0x00FF)
      at(leaves[level - 1], 2 * z - first[level - 1]) += bitCount16(occupied & 0x00FF);
    if (occupied & 0xFF00)
      at(leaves[level - 1], 2 * z + 1 - first[level - 1]) += bitCount16(occupied & 0xFF00);
  }
  bool descend(unsigned) const { return true; }
  void leaf(unsigned, int, int, int, bool) {}
  void innerDone(unsigned level, int, int, int z, bool occupied)
  {
    if (occupied)
      ++at(inners[level], z - first[level]);
  }
  static std::uint64_t& at(std::vector<std::uint64_t>& counts, int z)
  {
    if (unsigned(z) >= counts.size())
      throw MapBuilderError("OctoMap binary stream: an occupied node outside the grid's layers");
    return counts[std::size_t(z)];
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

OccupiedCubes::OccupiedCubes(const OctomapPayload& payload, std::uint64_t max_cubes, std::pair<int, int> z_keys)
  : binary_(&payload.binary), z_keys_(z_keys), resolution_(payload.resolution)
{
  if (max_cubes == 0)
    throw MapBuilderError("max_marker_cubes = 0: at least one cube must be allowed");
  if (z_keys.first < 0 || z_keys.second >= (1 << OCTREE_ROOT_LEVEL) || z_keys.first > z_keys.second)
    throw MapBuilderError("OccupiedCubes: z keys [" + std::to_string(z_keys.first) + ", " +
                          std::to_string(z_keys.second) + "] are not a range of OctoMap keys");
  CubeCounts counts(z_keys);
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
        slabs_.push_back({ level, counts.first[level] + int(z), n });
    }
  }
}

std::pair<int, int> gridZKeys(const GridSpec& spec)
{
  return { octreeKey(spec.grid_size, cellCenter(spec, 0, 0, 0).z()),
           octreeKey(spec.grid_size, cellCenter(spec, 0, 0, spec.nz() - 1).z()) };
}

double slabHeightFraction(const OccupiedCubes::Slab& slab, std::pair<int, int> z_keys)
{
  // The z of a level-n block's centre in leaf key units (a leaf key k is k).
  const double centre = slab.level == 0 ? double(slab.z) : (double(slab.z) + 0.5) * double(1u << slab.level) - 0.5;
  const double low = z_keys.first, high = z_keys.second;
  return high > low ? std::clamp((centre - low) / (high - low), 0.0, 1.0) : 0.0;
}

std::array<float, 3> heightColor(double t)
{
  return { float(std::clamp(2.0 * t - 1.0, 0.0, 1.0)), float(1.0 - std::abs(2.0 * t - 1.0)),
           float(std::clamp(1.0 - 2.0 * t, 0.0, 1.0)) };
}

}  // namespace map_builder::core
