#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "map_builder/geometry/grid_spec.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/octomap/octree_stream.h"

namespace map_builder::core
{
/**
 * The cubes that show the occupied space of an OctoMap (`occupied_cells_vis_array`): its occupied
 * leaves at their own sizes, as octomap_server draws its tree, so the pruned tree's uniform blocks
 * (a floor, a wall) are few big cubes. When there are more than `max_cubes`, cubes are merged: the
 * smallest level L at which the count fits is chosen, and every occupied leaf smaller than a
 * level-L node is replaced by that node's cube (one per node). Every occupied cell's centre then
 * lies in exactly one cube; without merging the cubes cover occupied cells only, merged ones may
 * cover free space and space outside the grid too.
 *
 * Read from the binary payload alone (walkBinaryStream()), which must outlive this object.
 */
class OccupiedCubes
{
public:
  /// The cubes of one level whose centres share one z (block coordinate z at that level).
  struct Slab
  {
    unsigned level = 0;
    int z = 0;
    std::uint64_t count = 0;
  };

  /**
   * @param max_cubes the most cubes to show, >= 1.
   * @param z_keys the OctoMap z keys of the lowest and the highest cell layer (octreeKey()), which
   *        bound every cube's height; the whole key range by default.
   * @throws MapBuilderError for max_cubes == 0, a malformed binary payload, or a leaf outside z_keys.
   */
  OccupiedCubes(const OctomapPayload& payload, std::uint64_t max_cubes,
                std::pair<int, int> z_keys = { 0, (1 << OCTREE_ROOT_LEVEL) - 1 });

  std::uint64_t count() const { return count_; }
  /// The occupied leaves of the tree (the cube count before merging).
  std::uint64_t leafCount() const { return leaf_count_; }
  /// The smallest cube level: 0 without merging, else cubes are at least 2^minLevel() cells wide.
  unsigned minLevel() const { return min_level_; }
  bool merged() const { return min_level_ > 0; }
  double resolution() const { return resolution_; }
  /// The edge of a cube of `level` [m], as OcTree::getNodeSize(16 - level).
  double cubeSize(unsigned level) const { return resolution_ * double(1u << level); }
  /// Every slab holding a cube, by level, then z.
  const std::vector<Slab>& slabs() const { return slabs_; }
  /// The z block coordinates a cube of `level` can have: [first, first + count).
  int firstZ(unsigned level) const { return z_keys_.first >> level; }
  int zCount(unsigned level) const { return (z_keys_.second >> level) - (z_keys_.first >> level) + 1; }

  /// Calls f(level, x, y, z) for every cube (block coordinates at its level, octreeBlockCentre()),
  /// in stream order, walking the payload again.
  template <class F>
  void forEach(F&& f) const
  {
    Emitter<F> emitter{ min_level_, f };
    walkBinaryStream(*binary_, emitter);
  }

private:
  template <class F>
  struct Emitter
  {
    unsigned min_level;
    F& f;
    void inner(unsigned, int, int, int, std::uint16_t) {}
    static constexpr bool VISITS_LEAVES = true;
    /// Below the merging level only whether a leaf is occupied counts.
    bool descend(unsigned level) const { return level > min_level; }
    void leaf(unsigned level, int x, int y, int z, bool occupied)
    {
      if (occupied && level >= min_level)
        f(level, x, y, z);
    }
    void innerDone(unsigned level, int x, int y, int z, bool occupied)
    {
      if (occupied && level == min_level)
        f(level, x, y, z);
    }
  };

  const PayloadBytes* binary_;
  std::pair<int, int> z_keys_;
  double resolution_ = 0.0;
  std::uint64_t count_ = 0;
  std::uint64_t leaf_count_ = 0;
  unsigned min_level_ = 0;
  std::vector<Slab> slabs_;
};

/// The OctoMap z keys of the grid's lowest and highest cell layer (OccupiedCubes' z_keys for `spec`).
std::pair<int, int> gridZKeys(const GridSpec& spec);

/**
 * Where the centres of `slab`'s cubes lie between the lowest (0) and the highest (1) z key of
 * `z_keys`, clamped to [0, 1]; 0 when the range is one key. The parameter of the marker colours.
 */
double slabHeightFraction(const OccupiedCubes::Slab& slab, std::pair<int, int> z_keys);

/// The marker colour at height fraction t: blue at 0, green at 0.5, red at 1, as {r, g, b}.
std::array<float, 3> heightColor(double t);

}  // namespace map_builder::core
