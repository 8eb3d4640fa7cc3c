#include "map_builder/core/octomap_conversion.h"

#include "map_builder/core/errors.h"

#include "voxelizer_internal.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <bitset>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace map_builder::core
{
namespace
{
// The tree is described by a pyramid of key-aligned blocks instead of one updateNode() per cell:
// level L holds one state per 2^L-key cube, so a uniform cube becomes one pruned leaf without its
// cells ever becoming nodes. toOcTree() turns the pyramid into nodes top-down; serializeOctomap()
// writes the streams OctoMap would write for those nodes, without creating any. Both give node for
// node what per-cell updateNode(), updateInnerOccupancy() and prune() give
// (test_octomap_conversion.cpp checks that).
constexpr unsigned TREE_DEPTH = 16;

// Block states. A state without MIXED or ABSENT is a cube fully covered by cells of one value
// (0 free, 1 occupied), i.e. a pruned leaf. ABSENT never combines with another bit.
constexpr std::uint8_t OCCUPIED = 1;  // some cell below is occupied (inner nodes hold the max)
constexpr std::uint8_t MIXED = 2;     // mixed values or partly outside the grid: an inner node
constexpr std::uint8_t ABSENT = 4;    // no cell below (key gaps of a grid off the lattice)

/// Parent levels of at least this many blocks are built on several threads.
constexpr std::size_t PARALLEL_LEVEL_BLOCKS = std::size_t(1) << 16;
/// Trees of at least this many nodes get their two payloads written concurrently.
constexpr std::uint64_t PARALLEL_PAYLOAD_NODES = 50000;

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

/// Bit c set for each OctoMap child c (bit 0 from x, bit 1 from y, bit 2 from z) of a block whose
/// children lie inside the level below on the given sides: per axis bit 0 for the low child, bit 1
/// for the high one.
inline std::uint8_t childPresence(unsigned x_sides, unsigned y_sides, unsigned z_sides)
{
  static constexpr std::uint8_t X[4] = { 0x00, 0x55, 0xAA, 0xFF }, Y[4] = { 0x00, 0x33, 0xCC, 0xFF },
                                Z[4] = { 0x00, 0x0F, 0xF0, 0xFF };
  return std::uint8_t(X[x_sides] & Y[y_sides] & Z[z_sides]);
}

/// The sides (childPresence()) of a block whose first child along an axis is `first` in a level
/// of `count` blocks along it (both relative to the level's start).
inline unsigned childSides(int first, int count)
{
  return unsigned(unsigned(first) < unsigned(count)) | unsigned(unsigned(first + 1) < unsigned(count)) << 1;
}

/// A level-1 block's state from its cells: only eight alike cells make a leaf.
inline std::uint8_t cellsState(std::uint8_t present, std::uint8_t mask)
{
  return present == 0xFF && (mask == 0 || mask == 0xFF) ? std::uint8_t(mask & 1) : std::uint8_t(MIXED | (mask != 0));
}

/// The pyramid of a grid and the size of the tree it describes, counted while it is built so that
/// the payloads are allocated once, at their exact size.
struct Pyramid
{
  std::vector<Level> levels;  // 0 .. TREE_DEPTH; TREE_DEPTH is the root
  bool raw_level0 = false;    // level 0 aliases the grid: any non-zero byte is occupied
  /// With raw_level0: per level-1 block, bit c set when its cell c is occupied. The walks read
  /// these instead of the grid, whose cells they would visit in scattered depth-first order.
  std::vector<std::uint8_t> cell_masks;
  std::uint64_t node_count = 1;   // the root, plus every present child of an inner block
  std::uint64_t inner_count = 0;  // inner blocks (the root is always one: no grid fills it)
  double resolution = 0.0;
  float occupied_log = 0.0f;
  float free_log = 0.0f;

  std::uint8_t rootState() const { return levels[TREE_DEPTH].states[0]; }

  /// Which children of block (bx, by, bz) at `level` >= 1 lie inside the level below (childPresence()).
  std::uint8_t presence(unsigned level, int bx, int by, int bz) const
  {
    const Level& below = levels[level - 1];
    return childPresence(childSides(2 * bx - below.lo[0], below.n[0]), childSides(2 * by - below.lo[1], below.n[1]),
                         childSides(2 * bz - below.lo[2], below.n[2]));
  }

  /// With raw_level0: the occupied cells (bits) of level-1 block (bx, by, bz).
  std::uint8_t cellMask(int bx, int by, int bz) const { return cell_masks[levels[1].index(bx, by, bz)]; }

  /// The states of the eight children of inner block (bx, by, bz) at `level` >= 1, in OctoMap's
  /// child order; ABSENT outside the level below.
  void children(unsigned level, int bx, int by, int bz, std::uint8_t (&out)[8]) const
  {
    if (level == 1 && raw_level0)
    {
      const std::uint8_t present = presence(1, bx, by, bz), mask = cellMask(bx, by, bz);
      for (unsigned c = 0; c < 8; ++c)
      {
        out[c] = ((present >> c) & 1) ? std::uint8_t((mask >> c) & 1) : ABSENT;
      }
      return;
    }
    const Level& below = levels[level - 1];
    const int x = 2 * bx - below.lo[0], y = 2 * by - below.lo[1], z = 2 * bz - below.lo[2];
    const bool in_x[2] = { unsigned(x) < unsigned(below.n[0]), unsigned(x + 1) < unsigned(below.n[0]) };
    const bool in_y[2] = { unsigned(y) < unsigned(below.n[1]), unsigned(y + 1) < unsigned(below.n[1]) };
    const bool in_z[2] = { unsigned(z) < unsigned(below.n[2]), unsigned(z + 1) < unsigned(below.n[2]) };
    const std::ptrdiff_t sy = below.n[0], sz = std::ptrdiff_t(below.n[0]) * below.n[1];
    const std::ptrdiff_t base = x + sy * y + sz * z;  // negative when the first child is outside
    for (unsigned c = 0; c < 8; ++c)
    {
      const unsigned dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
      out[c] = in_x[dx] && in_y[dy] && in_z[dz] ? below.states[base + std::ptrdiff_t(dx) + sy * dy + sz * dz] : ABSENT;
    }
  }
};

/// coordToKey of every cell centre along one axis; the centre's coordinate on an axis depends on
/// that axis' index only.
template <typename Coordinate>
std::vector<int> axisKeys(const octomap::OcTree& tree, int count, const char* caller, const char* axis,
                          Coordinate coordinate)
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
      msg << caller << ": cell centre " << axis << " = " << value << " m (cell " << c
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

/// The first parent block and the block count per axis of the level above `child`.
Level parentShape(const Level& child)
{
  Level parent;
  for (int a = 0; a < 3; ++a)
  {
    parent.lo[a] = child.lo[a] >> 1;
    parent.n[a] = ((child.lo[a] + child.n[a] - 1) >> 1) - parent.lo[a] + 1;
  }
  parent.storage.resize(std::size_t(parent.n[0]) * parent.n[1] * parent.n[2]);
  parent.states = parent.storage.data();
  return parent;
}

/// Sums per-slab counts into the pyramid's (a fixed order, so the totals never depend on threads).
void addCounts(const std::vector<std::uint64_t>& nodes, const std::vector<std::uint64_t>& inner,
               std::uint64_t& node_count, std::uint64_t& inner_count)
{
  for (std::size_t s = 0; s < nodes.size(); ++s)
  {
    node_count += nodes[s];
    inner_count += inner[s];
  }
}

/**
 * Builds level L+1 from a level of states (L >= 1, or a remapped level 0) and counts the tree
 * nodes it adds: an inner parent is one inner node, and each of its present children one node.
 * Each parent row is reduced in two passes (the up to four child rows column by column, then
 * column pairs) that the compiler vectorises.
 */
Level buildParent(const Level& child, int threads, std::uint64_t& node_count, std::uint64_t& inner_count)
{
  Level parent = parentShape(child);
  const std::size_t parent_row = std::size_t(parent.n[0]);
  const int child_hi[3] = { child.lo[0] + child.n[0] - 1, child.lo[1] + child.n[1] - 1, child.lo[2] + child.n[2] - 1 };
  const int n0 = child.n[0];
  // Child column of the first child of parent column p: 2 p - odd.
  const int odd = child.lo[0] & 1;

  const int slabs = parent.n[2];
  std::vector<std::uint64_t> slab_nodes(slabs, 0), slab_inner(slabs, 0);
  const bool parallel = parent.storage.size() >= PARALLEL_LEVEL_BLOCKS;
  detail::parallelFor(slabs, parallel ? threads : 1, [&](int slab) {
    const int pz = parent.lo[2] + slab;
    // Per child column: OR and AND of the states in the parent row's child rows, and how many are
    // present; padded by one neutral column on each side so that the pair pass needs no edge cases.
    std::vector<std::uint8_t> any_col(n0 + 2, 0), all_col(n0 + 2, 0xFF), present_col(n0 + 2, 0);
    std::uint8_t* __restrict any_c = any_col.data() + 1;
    std::uint8_t* __restrict all_c = all_col.data() + 1;
    std::uint8_t* __restrict present_c = present_col.data() + 1;
    std::uint64_t nodes = 0, inner = 0;
    const int z0 = std::max(2 * pz, child.lo[2]), z1 = std::min(2 * pz + 1, child_hi[2]);
    for (int py = parent.lo[1]; py < parent.lo[1] + parent.n[1]; ++py)
    {
      const int y0 = std::max(2 * py, child.lo[1]), y1 = std::min(2 * py + 1, child_hi[1]);
      int rows = 0;
      for (int z = z0; z <= z1; ++z)
      {
        for (int y = y0; y <= y1; ++y, ++rows)
        {
          // Locals, not captures: byte stores may alias anything reached through the closure, which
          // would keep the compiler from vectorising.
          const std::uint8_t* __restrict row = child.states + child.index(child.lo[0], y, z);
          const int width = n0;
          if (rows == 0)
          {
            for (int x = 0; x < width; ++x)
            {
              any_c[x] = row[x];
              all_c[x] = row[x];
              present_c[x] = row[x] != ABSENT;
            }
          }
          else
          {
            for (int x = 0; x < width; ++x)
            {
              any_c[x] |= row[x];
              all_c[x] &= row[x];
              present_c[x] += row[x] != ABSENT;
            }
          }
        }
      }
      std::uint8_t* __restrict out = parent.storage.data() + parent_row * (std::size_t(py - parent.lo[1]) +
                                                                             std::size_t(parent.n[1]) * slab);
      const bool full_rows = rows == 4;
      for (int p = 0; p < parent.n[0]; ++p)
      {
        const int c0 = 2 * p - odd, c1 = c0 + 1;  // child columns, -1 or n0 being padding
        const std::uint8_t any = any_c[c0] | any_c[c1], all = all_c[c0] & all_c[c1];
        // Eight alike leaves make a uniform cube a pruned leaf, and all-absent children an absent block;
        // anything else is an inner node holding its children's maximum.
        const bool eight = full_rows && c0 >= 0 && c1 < n0;
        const bool uniform = any == all && !(all & MIXED) && (eight || all == ABSENT);
        out[p] = uniform ? all : std::uint8_t(MIXED | (any & OCCUPIED));
        inner += !uniform;
        nodes += uniform ? 0 : std::uint64_t(present_c[c0] + present_c[c1]);
      }
    }
    slab_nodes[slab] = nodes;
    slab_inner[slab] = inner;
  });
  addCounts(slab_nodes, slab_inner, node_count, inner_count);
  return parent;
}

/**
 * Level 1 from the grid itself (contiguous keys: level 0 is the cell array, any non-zero byte
 * occupied, nothing absent), with each block's cell mask (Pyramid::cell_masks). Every cell is read
 * once here, so this is the pass whose speed matters: 16 cells of each of the four child rows at a
 * time with SSE2 where the blocks lie inside the grid, one block at a time at the grid's faces.
 */
Level buildLevel1(const Level& cells, int threads, Pyramid& pyramid)
{
  Level parent = parentShape(cells);
  pyramid.cell_masks.resize(parent.storage.size());
  const std::size_t parent_row = std::size_t(parent.n[0]);
  const int n0 = cells.n[0];
  const int odd = cells.lo[0] & 1;  // child column of parent column p's first child: 2 p - odd

  const int slabs = parent.n[2];
  std::vector<std::uint64_t> slab_nodes(slabs, 0), slab_inner(slabs, 0);
  const bool parallel = parent.storage.size() >= PARALLEL_LEVEL_BLOCKS;
  detail::parallelFor(slabs, parallel ? threads : 1, [&](int slab) {
    const int pz = parent.lo[2] + slab;
    std::uint64_t nodes = 0, inner = 0;
    for (int py = parent.lo[1]; py < parent.lo[1] + parent.n[1]; ++py)
    {
      // Child row r = dy + 2 dz holds the cells of children 2 r (low x) and 2 r + 1 (high x).
      const std::uint8_t* rows[4];
      bool all_rows = true;
      for (int r = 0; r < 4; ++r)
      {
        const int y = 2 * py + (r & 1), z = 2 * pz + (r >> 1);
        const bool inside = cells.contains(cells.lo[0], y, z);
        rows[r] = inside ? cells.states + cells.index(cells.lo[0], y, z) : nullptr;
        all_rows = all_rows && inside;
      }
      const std::size_t offset = parent_row * (std::size_t(py - parent.lo[1]) + std::size_t(parent.n[1]) * slab);
      std::uint8_t* __restrict states = parent.storage.data() + offset;
      std::uint8_t* __restrict masks = pyramid.cell_masks.data() + offset;

      const auto oneBlock = [&](int p) {
        std::uint8_t mask = 0, present = 0;
        for (int r = 0; r < 4; ++r)
        {
          for (int dx = 0; dx < 2 && rows[r]; ++dx)
          {
            const int column = 2 * p - odd + dx;
            if (unsigned(column) < unsigned(n0))
            {
              present |= std::uint8_t(1u << (2 * r + dx));
              mask |= std::uint8_t(unsigned(rows[r][column] != 0) << (2 * r + dx));
            }
          }
        }
        states[p] = cellsState(present, mask);
        masks[p] = mask;
        const bool inner_block = (states[p] & MIXED) != 0;
        inner += inner_block;
        nodes += inner_block ? std::uint64_t(std::bitset<8>(present).count()) : 0;
      };

      int p = 0;
      if (odd)
      {
        oneBlock(p++);  // its low-x children lie before the grid
      }
#if defined(__SSE2__)
      if (all_rows)
      {
        const __m128i one = _mm_set1_epi8(1), low_byte = _mm_set1_epi16(0x00FF), zero = _mm_setzero_si128();
        const __m128i three = _mm_set1_epi16(3), one16 = _mm_set1_epi16(1);
        for (; 2 * p - odd + 16 <= n0; p += 8)
        {
          // Per 16-bit lane, one block: low byte the low-x cell, high byte the high-x cell.
          __m128i mask = zero;
          for (int r = 0; r < 4; ++r)
          {
            const __m128i* cells16 = reinterpret_cast<const __m128i*>(rows[r] + 2 * p - odd);
            const __m128i v = _mm_min_epu8(_mm_loadu_si128(cells16), one);
            const __m128i pair = _mm_or_si128(_mm_and_si128(v, low_byte), _mm_slli_epi16(_mm_srli_epi16(v, 8), 1));
            mask = _mm_or_si128(mask, _mm_slli_epi16(pair, 2 * r));
          }
          const __m128i none = _mm_cmpeq_epi16(mask, zero), all = _mm_cmpeq_epi16(mask, low_byte);
          // 0 free leaf, 1 occupied leaf, MIXED | OCCUPIED otherwise.
          const __m128i state =
              _mm_or_si128(_mm_andnot_si128(_mm_or_si128(none, all), three), _mm_and_si128(all, one16));
          const __m128i state_bytes = _mm_packus_epi16(state, state);
          _mm_storel_epi64(reinterpret_cast<__m128i*>(states + p), state_bytes);
          _mm_storel_epi64(reinterpret_cast<__m128i*>(masks + p), _mm_packus_epi16(mask, mask));
          const __m128i inner_bytes = _mm_srli_epi16(_mm_and_si128(state_bytes, _mm_set1_epi8(MIXED)), 1);
          const std::uint64_t inner_blocks = std::uint64_t(_mm_cvtsi128_si32(_mm_sad_epu8(inner_bytes, zero)));
          inner += inner_blocks;
          nodes += 8 * inner_blocks;
        }
      }
#endif
      for (; p < parent.n[0]; ++p)
      {
        oneBlock(p);
      }
    }
    slab_nodes[slab] = nodes;
    slab_inner[slab] = inner;
  });
  addCounts(slab_nodes, slab_inner, pyramid.node_count, pyramid.inner_count);
  return parent;
}

/// Validates the grid and builds its pyramid. `caller` names the function in error messages.
Pyramid buildPyramid(const DenseGrid& grid, const char* caller, int threads)
{
  const GridSpec& spec = grid.spec();
  spec.validate(spec.cellCount());
  if (grid.cells().size() != spec.cellCount())
  {
    throw GridSpecError(std::string(caller) + ": the grid holds " + std::to_string(grid.cells().size()) +
                        " cells but its spec (" + spec.toString() + ") needs " + std::to_string(spec.cellCount()));
  }

  Pyramid pyramid;
  const octomap::OcTree lattice(spec.grid_size);
  pyramid.resolution = lattice.getResolution();
  pyramid.occupied_log = lattice.getClampingThresMaxLog();
  pyramid.free_log = lattice.getClampingThresMinLog();
  const std::vector<int> keys[3] = {
    axisKeys(lattice, spec.nx(), caller, "x", [&](int i) { return cellCenter(spec, i, 0, 0).x(); }),
    axisKeys(lattice, spec.ny(), caller, "y", [&](int j) { return cellCenter(spec, 0, j, 0).y(); }),
    axisKeys(lattice, spec.nz(), caller, "z", [&](int k) { return cellCenter(spec, 0, 0, k).z(); }),
  };

  // Key (i,j,k) = key0 + (i,j,k) whenever coordToKey of the centres is contiguous per axis: always on
  // the lattice (centres sit half a key from key borders, far beyond rounding) and for shifts not
  // within rounding of g/2. Level 0 then is the grid's own byte array.
  std::vector<Level>& levels = pyramid.levels;
  levels.reserve(TREE_DEPTH + 1);
  levels.emplace_back();
  pyramid.raw_level0 = isContiguous(keys[0]) && isContiguous(keys[1]) && isContiguous(keys[2]);
  if (pyramid.raw_level0)
  {
    for (int a = 0; a < 3; ++a)
    {
      levels[0].lo[a] = keys[a][0];
      levels[0].n[a] = int(keys[a].size());
    }
    levels[0].states = grid.cells().data();
    levels.push_back(buildLevel1(levels[0], threads, pyramid));
  }
  else
  {
    remapLevel0(grid, keys, levels[0]);
    levels.push_back(buildParent(levels[0], threads, pyramid.node_count, pyramid.inner_count));
  }
  while (levels.size() <= TREE_DEPTH)
  {
    levels.push_back(buildParent(levels.back(), threads, pyramid.node_count, pyramid.inner_count));
  }
  return pyramid;
}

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

struct Assembly
{
  octomap::OcTree& tree;
  const Pyramid& pyramid;

  void addChildren(octomap::OcTreeNode* node, unsigned level, int bx, int by, int bz) const
  {
    std::uint8_t states[8];
    pyramid.children(level, bx, by, bz, states);
    for (unsigned c = 0; c < 8; ++c)
    {
      if (states[c] == ABSENT)
      {
        continue;
      }
      octomap::OcTreeNode* child = tree.createNodeChild(node, c);
      child->setLogOdds((states[c] & OCCUPIED) ? pyramid.occupied_log : pyramid.free_log);
      if (states[c] & MIXED)
      {
        addChildren(child, level - 1, 2 * bx + int(c & 1), 2 * by + int((c >> 1) & 1), 2 * bz + int(c >> 2));
      }
    }
  }
};

/// writeBinaryNode()'s 2-bit child code per state: 01 free leaf, 10 occupied leaf (bit 2i+1), 11 inner,
/// 00 unknown.
constexpr std::uint8_t BINARY_CODE[ABSENT + 1] = { 1, 2, 3, 3, 0 };

/// Bits 0-3 of `bits` moved to bits 0, 2, 4 and 6.
constexpr std::uint8_t spreadNibble(unsigned bits)
{
  return std::uint8_t((bits & 1) | (bits & 2) << 1 | (bits & 4) << 2 | (bits & 8) << 3);
}

constexpr std::size_t FULL_NODE_BYTES = sizeof(float) + 1;

/**
 * Writes the streams of the pyramid's tree, depth first, into whichever of `binary` and `full` is
 * given: OccupancyOcTreeBase::writeBinaryNode()'s two bytes of 2-bit child codes per inner node
 * (children 0-3, then 4-7), and OcTreeBaseImpl::writeNodesRecurs()'s float log-odds and child bit
 * mask per node. Both follow the same order, so one walk can write both. With a raw level 0 the
 * blocks over cells are read from the cell masks alone, and handled by their level-2 parent.
 */
class PayloadWriter
{
public:
  PayloadWriter(const Pyramid& pyramid, std::int8_t* binary, std::int8_t* full)
    : pyramid_(pyramid), binary_(binary), full_(full)
  {
    std::memcpy(occupied_value_, &pyramid.occupied_log, sizeof(float));
    std::memcpy(free_value_, &pyramid.free_log, sizeof(float));
    if (full_ && pyramid.raw_level0)
    {
      eight_leaves_.resize(256 * 8 * FULL_NODE_BYTES);
      std::int8_t* leaf = eight_leaves_.data();
      for (unsigned mask = 0; mask < 256; ++mask)
      {
        for (unsigned c = 0; c < 8; ++c, leaf += FULL_NODE_BYTES)
        {
          std::memcpy(leaf, ((mask >> c) & 1) ? occupied_value_ : free_value_, sizeof(float));
          leaf[sizeof(float)] = 0;
        }
      }
    }
  }

  /// Writes the whole tree; returns the ends of the two streams written.
  std::pair<std::int8_t*, std::int8_t*> write()
  {
    // prune() never collapses the root, so it is expanded whatever its state.
    node(TREE_DEPTH, 0, 0, 0, pyramid_.rootState());
    return { binary_, full_ };
  }

private:
  void record(std::uint8_t state, std::uint8_t child_mask)
  {
    std::memcpy(full_, (state & OCCUPIED) ? occupied_value_ : free_value_, sizeof(float));
    full_[sizeof(float)] = std::int8_t(child_mask);
    full_ += FULL_NODE_BYTES;
  }

  /// The node's own bytes: its child codes (binary) and its record (full).
  void inner(std::uint8_t state, const std::uint8_t (&s)[8])
  {
    if (binary_)
    {
      for (int half = 0; half < 2; ++half)
      {
        const std::uint8_t* q = s + 4 * half;
        binary_[half] =
            std::int8_t(BINARY_CODE[q[0]] | BINARY_CODE[q[1]] << 2 | BINARY_CODE[q[2]] << 4 | BINARY_CODE[q[3]] << 6);
      }
      binary_ += 2;
    }
    if (full_)
    {
      std::uint8_t child_mask = 0;
      for (unsigned c = 0; c < 8; ++c)
      {
        child_mask |= std::uint8_t(s[c] != ABSENT) << c;
      }
      record(state, child_mask);
    }
  }

  /// An inner level-1 block over cells: its present cells and the occupied ones among them.
  void cellsNode(std::uint8_t state, std::uint8_t present, std::uint8_t mask)
  {
    if (binary_)
    {
      // Code 01 + occupied for a present cell, 00 for a missing one; the 2-bit fields cannot carry.
      binary_[0] = std::int8_t(spreadNibble(present & 0xF) + spreadNibble(mask & 0xF));
      binary_[1] = std::int8_t(spreadNibble(present >> 4) + spreadNibble(mask >> 4));
      binary_ += 2;
    }
    if (full_)
    {
      record(state, present);
      if (present == 0xFF)
      {
        std::memcpy(full_, eight_leaves_.data() + std::size_t(mask) * 8 * FULL_NODE_BYTES, 8 * FULL_NODE_BYTES);
        full_ += 8 * FULL_NODE_BYTES;
        return;
      }
      for (unsigned c = 0; c < 8; ++c)
      {
        if ((present >> c) & 1)
        {
          record(std::uint8_t((mask >> c) & 1), 0);
        }
      }
    }
  }

  /// An inner level-2 block over a raw level 0: its children's states from their cell masks.
  void level2Node(int bx, int by, int bz, std::uint8_t state)
  {
    const Level& level1 = pyramid_.levels[1];
    const Level& cells = pyramid_.levels[0];
    const int x = 2 * bx - level1.lo[0], y = 2 * by - level1.lo[1], z = 2 * bz - level1.lo[2];
    const bool in_x[2] = { unsigned(x) < unsigned(level1.n[0]), unsigned(x + 1) < unsigned(level1.n[0]) };
    const bool in_y[2] = { unsigned(y) < unsigned(level1.n[1]), unsigned(y + 1) < unsigned(level1.n[1]) };
    const bool in_z[2] = { unsigned(z) < unsigned(level1.n[2]), unsigned(z + 1) < unsigned(level1.n[2]) };
    unsigned sides_x[2], sides_y[2], sides_z[2];
    for (int d = 0; d < 2; ++d)
    {
      sides_x[d] = childSides(2 * (2 * bx + d) - cells.lo[0], cells.n[0]);
      sides_y[d] = childSides(2 * (2 * by + d) - cells.lo[1], cells.n[1]);
      sides_z[d] = childSides(2 * (2 * bz + d) - cells.lo[2], cells.n[2]);
    }
    const std::ptrdiff_t sy = level1.n[0], sz = std::ptrdiff_t(level1.n[0]) * level1.n[1];
    const std::ptrdiff_t base = x + sy * y + sz * z;
    std::uint8_t s[8], present[8], mask[8];
    for (unsigned c = 0; c < 8; ++c)
    {
      const unsigned dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
      if (in_x[dx] && in_y[dy] && in_z[dz])
      {
        present[c] = childPresence(sides_x[dx], sides_y[dy], sides_z[dz]);
        mask[c] = pyramid_.cell_masks[std::size_t(base + std::ptrdiff_t(dx) + sy * dy + sz * dz)];
        s[c] = cellsState(present[c], mask[c]);
      }
      else
      {
        s[c] = ABSENT;
      }
    }
    inner(state, s);
    for (unsigned c = 0; c < 8; ++c)
    {
      if (s[c] & MIXED)
      {
        cellsNode(s[c], present[c], mask[c]);
      }
      else if (s[c] != ABSENT && full_)
      {
        record(s[c], 0);
      }
    }
  }

  /// Asks for the cell masks below level-3 block (bx, by, bz) (4 x 4 rows of 4 bytes) ahead of its
  /// level-2 children: depth first, their rows lie far apart, and each would otherwise be a cache miss.
  void prefetchCellMasks(int bx, int by, int bz) const
  {
    const Level& level1 = pyramid_.levels[1];
    const int x = std::max(4 * bx, level1.lo[0]);
    for (int z = std::max(4 * bz, level1.lo[2]); z < std::min(4 * bz + 4, level1.lo[2] + level1.n[2]); ++z)
    {
      for (int y = std::max(4 * by, level1.lo[1]); y < std::min(4 * by + 4, level1.lo[1] + level1.n[1]); ++y)
      {
        __builtin_prefetch(pyramid_.cell_masks.data() + level1.index(x, y, z));
      }
    }
  }

  void node(unsigned level, int bx, int by, int bz, std::uint8_t state)
  {
    if (level == 2 && pyramid_.raw_level0)
    {
      level2Node(bx, by, bz, state);
      return;
    }
    if (level == 3 && pyramid_.raw_level0)
    {
      prefetchCellMasks(bx, by, bz);
    }
    std::uint8_t s[8];
    pyramid_.children(level, bx, by, bz, s);
    inner(state, s);
    for (unsigned c = 0; c < 8; ++c)
    {
      if (s[c] & MIXED)
      {
        node(level - 1, 2 * bx + int(c & 1), 2 * by + int((c >> 1) & 1), 2 * bz + int(c >> 2), s[c]);
      }
      else if (s[c] != ABSENT && full_)
      {
        record(s[c], 0);
      }
    }
  }

  const Pyramid& pyramid_;
  std::int8_t* binary_;  // nullptr: not written
  std::int8_t* full_;    // nullptr: not written
  std::int8_t occupied_value_[sizeof(float)];
  std::int8_t free_value_[sizeof(float)];
  /// The eight leaf records below a level-1 block inside the grid, per cell mask.
  std::vector<std::int8_t> eight_leaves_;
};

}  // namespace

std::unique_ptr<octomap::OcTree> toOcTree(const DenseGrid& grid)
{
  const Pyramid pyramid = buildPyramid(grid, "toOcTree", 1);
  OcTreeAssembler assembler(grid.spec().grid_size);
  const Assembly assembly{ assembler, pyramid };
  octomap::OcTreeNode* root = assembler.createRoot();
  root->setLogOdds((pyramid.rootState() & OCCUPIED) ? pyramid.occupied_log : pyramid.free_log);
  // prune() never collapses the root, so it is expanded whatever its state.
  assembly.addChildren(root, TREE_DEPTH, 0, 0, 0);

  // Hand the nodes to a plain OcTree so that callers get exactly that type.
  auto tree = std::make_unique<octomap::OcTree>(grid.spec().grid_size);
  tree->swapContent(assembler);
  return tree;
}

OctomapPayload serializeOctomap(const DenseGrid& grid, bool binary, bool full, int threads)
{
  threads = detail::resolveThreads(threads);
  const Pyramid pyramid = buildPyramid(grid, "serializeOctomap", threads);
  OctomapPayload payload;
  payload.resolution = pyramid.resolution;
  payload.node_count = pyramid.node_count;

  // The root is always expanded (prune() never collapses it, and no grid fills its cube), so it is
  // among the inner blocks counted.
  if (binary)
  {
    payload.binary.resize(2 * pyramid.inner_count);
  }
  if (full)
  {
    payload.full.resize(FULL_NODE_BYTES * pyramid.node_count);
  }
  std::int8_t* const binary_data = binary ? payload.binary.data() : nullptr;
  std::int8_t* const full_data = full ? payload.full.data() : nullptr;
  if (binary && full && threads > 1 && pyramid.node_count >= PARALLEL_PAYLOAD_NODES)
  {
    // Two walks side by side beat one walk writing both: each mostly waits on its own cache misses.
    // The writers allocate in their constructors, so nothing can throw on the worker thread.
    PayloadWriter binary_writer(pyramid, binary_data, nullptr), full_writer(pyramid, nullptr, full_data);
    std::thread worker([&binary_writer]() { binary_writer.write(); });
    full_writer.write();
    worker.join();
  }
  else if (binary || full)
  {
    PayloadWriter(pyramid, binary_data, full_data).write();
  }
  return payload;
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
