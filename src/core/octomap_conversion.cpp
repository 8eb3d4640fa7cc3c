#include "map_builder/core/octomap_conversion.h"

#include "map_builder/core/errors.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

namespace map_builder::core
{
namespace
{
// The tree is assembled top-down from a pyramid of key-aligned blocks instead of one updateNode()
// per cell: level L holds one state per 2^L-key cube, so a uniform cube becomes one pruned leaf
// without its cells ever becoming nodes. The result is node for node what per-cell updateNode(),
// updateInnerOccupancy() and prune() give (test_octomap_conversion.cpp checks that).
constexpr unsigned TREE_DEPTH = 16;

// Block states. A state without MIXED or ABSENT is a cube fully covered by cells of one value
// (0 free, 1 occupied), i.e. a pruned leaf.
constexpr std::uint8_t OCCUPIED = 1;  // some cell below is occupied (inner nodes hold the max)
constexpr std::uint8_t MIXED = 2;     // mixed values or partly outside the grid: an inner node
constexpr std::uint8_t ABSENT = 4;    // no cell below (key gaps of a grid off the lattice)

/// One pyramid level: per axis the first block coordinate (key >> level) and the block count, and
/// one state per block, x fastest.
struct Level
{
  int lo[3] = { 0, 0, 0 };
  int n[3] = { 0, 0, 0 };
  const std::uint8_t* states = nullptr;  // level 0 may alias the grid's cells
  std::vector<std::uint8_t> storage;

  bool contains(int x, int y, int z) const
  {
    return unsigned(x - lo[0]) < unsigned(n[0]) && unsigned(y - lo[1]) < unsigned(n[1]) &&
           unsigned(z - lo[2]) < unsigned(n[2]);
  }
  std::size_t index(int x, int y, int z) const
  {
    return std::size_t(x - lo[0]) + std::size_t(n[0]) * (std::size_t(y - lo[1]) + std::size_t(n[1]) * (z - lo[2]));
  }
};

// Exposes the root, which OcTree creates only inside updateNode(); everything else uses the
// public node API, which keeps tree_size and size_changed up to date.
class OcTreeAssembler : public octomap::OcTree
{
public:
  using octomap::OcTree::OcTree;
  octomap::OcTreeNode* createRoot()
  {
    root = new octomap::OcTreeNode();
    ++tree_size;
    size_changed = true;
    return root;
  }
};

/// coordToKey of every cell centre along one axis; the centre's coordinate on an axis depends on
/// that axis' index only.
template <typename Coordinate>
std::vector<int> axisKeys(const octomap::OcTree& tree, int count, const char* axis, Coordinate coordinate)
{
  std::vector<int> keys(count);
  for (int c = 0; c < count; ++c)
  {
    const double value = coordinate(c);
    octomap::key_type key;
    if (!tree.coordToKeyChecked(value, key))
    {
      std::ostringstream msg;
      msg.precision(17);
      msg << "toOcTree: cell centre " << axis << " = " << value << " m (cell " << c
          << ") lies outside OctoMap's key range for resolution " << tree.getResolution() << " m";
      throw GridSpecError(msg.str());
    }
    keys[c] = key;
  }
  return keys;
}

bool isContiguous(const std::vector<int>& keys)
{
  for (std::size_t c = 1; c < keys.size(); ++c)
  {
    if (keys[c] != keys[0] + int(c))
    {
      return false;
    }
  }
  return true;
}

/// Level 0 in key space for a grid whose origin lies (about) half a cell off the lattice: its centres
/// lie on OctoMap's leaf borders, and floor rounding sends some neighbours to one key and skips the
/// next. Skipped keys stay absent (unknown); a key shared by two cells is occupied if either is.
void remapLevel0(const DenseGrid& grid, const std::vector<int> (&keys)[3], Level& level)
{
  for (int a = 0; a < 3; ++a)
  {
    const auto range = std::minmax_element(keys[a].begin(), keys[a].end());
    level.lo[a] = *range.first;
    level.n[a] = *range.second - *range.first + 1;
  }
  level.storage.assign(std::size_t(level.n[0]) * level.n[1] * level.n[2], ABSENT);
  const GridSpec& spec = grid.spec();
  for (int k = 0; k < spec.nz(); ++k)
  {
    for (int j = 0; j < spec.ny(); ++j)
    {
      for (int i = 0; i < spec.nx(); ++i)
      {
        std::uint8_t& state = level.storage[level.index(keys[0][i], keys[1][j], keys[2][k])];
        state = grid.occupied(i, j, k) ? OCCUPIED : (state == ABSENT ? 0 : state);
      }
    }
  }
  level.states = level.storage.data();
}

/// Builds level L+1 from level L. `decode` maps a stored state to the encoding above (level 0
/// aliasing the grid stores any non-zero byte as occupied).
template <typename Decode>
Level buildParent(const Level& child, Decode decode)
{
  Level parent;
  for (int a = 0; a < 3; ++a)
  {
    parent.lo[a] = child.lo[a] >> 1;
    parent.n[a] = ((child.lo[a] + child.n[a] - 1) >> 1) - parent.lo[a] + 1;
  }
  parent.storage.resize(std::size_t(parent.n[0]) * parent.n[1] * parent.n[2]);
  std::uint8_t* out = parent.storage.data();
  const int child_hi[3] = { child.lo[0] + child.n[0] - 1, child.lo[1] + child.n[1] - 1, child.lo[2] + child.n[2] - 1 };
  for (int pz = parent.lo[2]; pz < parent.lo[2] + parent.n[2]; ++pz)
  {
    const int z0 = std::max(2 * pz, child.lo[2]), z1 = std::min(2 * pz + 1, child_hi[2]);
    for (int py = parent.lo[1]; py < parent.lo[1] + parent.n[1]; ++py)
    {
      const int y0 = std::max(2 * py, child.lo[1]), y1 = std::min(2 * py + 1, child_hi[1]);
      // The up to four child rows below this parent row.
      const std::uint8_t* rows[4];
      int row_count = 0;
      for (int z = z0; z <= z1; ++z)
      {
        for (int y = y0; y <= y1; ++y)
        {
          rows[row_count++] = child.states + child.index(child.lo[0], y, z);
        }
      }
      for (int px = parent.lo[0]; px < parent.lo[0] + parent.n[0]; ++px)
      {
        const int x0 = std::max(2 * px, child.lo[0]) - child.lo[0];
        const int x1 = std::min(2 * px + 1, child_hi[0]) - child.lo[0];
        std::uint8_t any = 0, all = 0xFF;
        for (int r = 0; r < row_count; ++r)
        {
          for (int x = x0; x <= x1; ++x)
          {
            const std::uint8_t s = decode(rows[r][x]);
            any |= s;
            all &= s;
          }
        }
        const bool eight = row_count == 4 && x1 > x0;
        // Eight alike children make a uniform cube a pruned leaf, and keep an all-absent or all-inner
        // state as it is; anything else is an inner node holding its children's maximum.
        const std::uint8_t state =
            any == all && (eight || all > OCCUPIED) ? all : std::uint8_t(MIXED | (any & OCCUPIED));
        *out++ = state;
      }
    }
  }
  parent.states = parent.storage.data();
  return parent;
}

struct Assembly
{
  octomap::OcTree& tree;
  const std::vector<Level>& levels;
  bool level0_raw;  // level 0 aliases the grid: any non-zero byte is occupied
  float occupied_log;
  float free_log;

  void addChildren(octomap::OcTreeNode* node, unsigned level, int bx, int by, int bz) const
  {
    const Level& below = levels[level - 1];
    for (unsigned c = 0; c < 8; ++c)
    {
      // OctoMap's child index: bit 0 from x, bit 1 from y, bit 2 from z.
      const int x = 2 * bx + int(c & 1), y = 2 * by + int((c >> 1) & 1), z = 2 * bz + int(c >> 2);
      if (!below.contains(x, y, z))
      {
        continue;
      }
      std::uint8_t state = below.states[below.index(x, y, z)];
      if (level == 1 && level0_raw)
      {
        state = state != 0 ? OCCUPIED : 0;
      }
      if (state & ABSENT)
      {
        continue;
      }
      octomap::OcTreeNode* child = tree.createNodeChild(node, c);
      child->setLogOdds((state & OCCUPIED) ? occupied_log : free_log);
      if (state & MIXED)
      {
        addChildren(child, level - 1, x, y, z);
      }
    }
  }
};

}  // namespace

std::unique_ptr<octomap::OcTree> toOcTree(const DenseGrid& grid)
{
  const GridSpec& spec = grid.spec();
  spec.validate(spec.cellCount());
  if (grid.cells().size() != spec.cellCount())
  {
    throw GridSpecError("toOcTree: the grid holds " + std::to_string(grid.cells().size()) + " cells but its spec (" +
                        spec.toString() + ") needs " + std::to_string(spec.cellCount()));
  }

  OcTreeAssembler assembler(spec.grid_size);
  const std::vector<int> keys[3] = {
    axisKeys(assembler, spec.nx(), "x", [&](int i) { return cellCenter(spec, i, 0, 0).x(); }),
    axisKeys(assembler, spec.ny(), "y", [&](int j) { return cellCenter(spec, 0, j, 0).y(); }),
    axisKeys(assembler, spec.nz(), "z", [&](int k) { return cellCenter(spec, 0, 0, k).z(); }),
  };

  // Key (i,j,k) = key0 + (i,j,k) whenever coordToKey of the centres is contiguous per axis: always on
  // the lattice (centres sit half a key from key borders, far beyond rounding) and for shifts not
  // within rounding of g/2. Level 0 then is the grid's own byte array.
  std::vector<Level> levels(1);
  levels.reserve(TREE_DEPTH + 1);
  const bool contiguous = isContiguous(keys[0]) && isContiguous(keys[1]) && isContiguous(keys[2]);
  if (contiguous)
  {
    for (int a = 0; a < 3; ++a)
    {
      levels[0].lo[a] = keys[a][0];
      levels[0].n[a] = int(keys[a].size());
    }
    levels[0].states = grid.cells().data();
  }
  else
  {
    remapLevel0(grid, keys, levels[0]);
  }
  const auto identity = [](std::uint8_t state) { return state; };
  const auto cell_value = [](std::uint8_t cell) { return std::uint8_t(cell != 0 ? OCCUPIED : 0); };
  levels.push_back(contiguous ? buildParent(levels[0], cell_value) : buildParent(levels[0], identity));
  while (levels.size() <= TREE_DEPTH)
  {
    levels.push_back(buildParent(levels.back(), identity));
  }

  const Assembly assembly{ assembler, levels, contiguous, assembler.getClampingThresMaxLog(),
                           assembler.getClampingThresMinLog() };
  octomap::OcTreeNode* root = assembler.createRoot();
  root->setLogOdds((levels[TREE_DEPTH].states[0] & OCCUPIED) ? assembly.occupied_log : assembly.free_log);
  // prune() never collapses the root, so it is expanded whatever its state.
  assembly.addChildren(root, TREE_DEPTH, 0, 0, 0);

  // Hand the nodes to a plain OcTree so that callers get exactly that type.
  auto tree = std::make_unique<octomap::OcTree>(spec.grid_size);
  tree->swapContent(assembler);
  return tree;
}

bool isLatticeAligned(const GridSpec& spec)
{
  const double g = spec.grid_size;
  if (!(g > 0.0) || !std::isfinite(g))
  {
    return false;
  }
  for (const double origin : { spec.origin_x, spec.origin_y, spec.origin_z })
  {
    const double cells = origin / g;
    if (!std::isfinite(cells) || std::abs(cells - std::round(cells)) > 1e-9)
    {
      return false;
    }
  }
  return true;
}

}  // namespace map_builder::core