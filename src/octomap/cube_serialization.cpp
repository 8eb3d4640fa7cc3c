// serializeCube(): the subtree of one key cube, reduced and written tile by tile. Per key-aligned
// tile of 64^3 keys, levels 2..6 are reduced from the mask plane's rows and kept in Morton order
// (G. M. Morton, "A computer oriented geodetic data base and a new technique in file sequencing",
// IBM, 1966): the children of block m are blocks 8m..8m+7 of the level below, so the tile's nodes
// are written depth first in one sequential pass over a few small arrays. A cube tree joins the
// tiles under the cube. The tiles are counted first, so the streams are allocated once at their
// exact size, and each inner tile then writes its own part of them, on any thread.

#include "map_builder/util/parallel_for.h"
#include "octomap/internal/cube_tree.h"
#include "octomap/internal/mask_plane.h"
#include "octomap/internal/node_states.h"
#include "octomap/internal/node_writer.h"
#include "octomap/internal/octomap_blocks.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <functional>
#include <vector>

namespace map_builder::core
{
namespace detail
{
namespace
{
/// Tiles are cubes of 2^TILE_LEVEL keys a side (or the serialised cube itself when smaller).
constexpr unsigned TILE_LEVEL = 6;

/// Bits 0-4 of `bits` moved to bits 0, 3, 6, 9 and 12: one axis of a Morton index.
constexpr unsigned spreadMorton(unsigned bits)
{
  return (bits & 1) | (bits & 2) << 2 | (bits & 4) << 4 | (bits & 8) << 6 | (bits & 16) << 8;
}

/// spreadMorton() of every coordinate of a tile's blocks, looked up once per block.
struct MortonTable
{
  unsigned axis[32];
  constexpr MortonTable() : axis()
  {
    for (unsigned b = 0; b < 32; ++b)
      axis[b] = spreadMorton(b);
  }
};
constexpr MortonTable MORTON;

/// Inverse of the Morton interleave for the level-2 blocks of a tile: x, y and z of index m in
/// bits 0-3, 4-7 and 8-11.
struct MortonDecodeTable
{
  std::uint16_t xyz[4096];
  constexpr MortonDecodeTable() : xyz()
  {
    for (unsigned m = 0; m < 4096; ++m)
    {
      unsigned x = 0, y = 0, z = 0;
      for (unsigned bit = 0; bit < 4; ++bit)
      {
        x |= ((m >> (3 * bit)) & 1) << bit;
        y |= ((m >> (3 * bit + 1)) & 1) << bit;
        z |= ((m >> (3 * bit + 2)) & 1) << bit;
      }
      xyz[m] = std::uint16_t(x | y << 4 | z << 8);
    }
  }
};
constexpr MortonDecodeTable MORTON_DECODE;

/**
 * One tile (a key cube of level L, 2 <= L <= TILE_LEVEL), rebuilt for each tile from the mask
 * plane; one per thread. Level 1 is read from the plane's rows as they lie (x fastest) and reduced
 * row by row into level 2; levels 2..L are kept in Morton order, so the children of block m are
 * blocks 8m..8m+7 of the level below and a depth-first walk reads them in sequence.
 */
class TileBuilder
{
public:
  explicit TileBuilder(unsigned level) : level_(level), blocks1_(1 << (level - 1))
  {
    for (auto& row : rows_)
      row.resize(std::size_t(blocks1_));
  }

  /// Bytes of the levels 2..level of one tile, as build() stores them and write() reads them.
  static std::size_t storageBytes(unsigned level)
  {
    std::size_t bytes = 0;
    for (unsigned l = 2; l <= level; ++l)
      bytes += std::size_t(1) << (3 * (level - l));
    return bytes;
  }

  /// Builds the tile at tile coordinates `tile` of `plane` into `storage` (storageBytes()) and
  /// counts the nodes of its subtree.
  SubtreeCounts build(const MaskPlane& plane, const std::array<int, 3>& tile, std::uint8_t* storage)
  {
    bind(plane, tile, storage);
    int begin2[3], end2[3];  // the tile's level-2 blocks that have children inside the plane
    bool whole = true, inside_x = true;
    for (int a = 0; a < 3; ++a)
    {
      const int begin1 = std::max(first1_[a], plane.lo[a]) - first1_[a];
      const int end1 = std::min(first1_[a] + blocks1_, plane.lo[a] + plane.n[a]) - first1_[a];
      begin2[a] = begin1 >> 1;
      end2[a] = (end1 + 1) >> 1;
      whole = whole && begin1 == 0 && end1 == blocks1_;
      if (a == 0)
        inside_x = begin1 == 0 && end1 == blocks1_;
    }
    std::uint8_t* level2 = levels_[2];
    if (!whole)
      std::memset(level2, ABSENT, std::size_t(1) << (3 * (level_ - 2)));
    std::uint64_t nodes = 0, inner = 0;
    const bool whole_x = inside_x && fullyPresentAlongX(plane);
    for (int z = begin2[2]; z < end2[2]; ++z)
    {
      for (int y = begin2[1]; y < end2[1]; ++y)
      {
        const unsigned yz_morton = MORTON.axis[y] << 1 | MORTON.axis[z] << 2;
        // Most of a grid is free space: four rows of all-free (or all-occupied) blocks whose cells are
        // all present make a row of level-2 leaves, with no level-1 state to work out.
        const int uniform = whole_x ? uniformRows(first1_[1] + 2 * y, first1_[2] + 2 * z) : -1;
        if (uniform >= 0)
        {
          for (int x = 0; x < blocks1_ / 2; ++x)
            level2[MORTON.axis[x] | yz_morton] = std::uint8_t(uniform);
          continue;
        }
        for (int r = 0; r < 4; ++r)
          levelOneRow(first1_[1] + 2 * y + (r & 1), first1_[2] + 2 * z + (r >> 1), rows_[r].data(), nodes, inner);
        for (int x = begin2[0]; x < end2[0]; ++x)
        {
          const std::uint64_t v = childrenOfLevel2(x);
          const std::uint8_t state = parentState(v);
          level2[MORTON.axis[x] | yz_morton] = state;
          if (state & MIXED)
          {
            ++inner;
            nodes += presentChildren(v);
          }
        }
      }
    }
    for (unsigned l = 3; l <= level_; ++l)
    {
      const std::uint8_t* children = levels_[l - 1];
      std::uint8_t* parents = levels_[l];
      const std::size_t count = std::size_t(1) << (3 * (level_ - l));
      for (std::size_t m = 0; m < count; ++m)
      {
        const std::uint64_t v = loadStates(children + 8 * m);
        const std::uint8_t state = parentState(v);
        parents[m] = state;
        if (state & MIXED)
        {
          ++inner;
          nodes += presentChildren(v);
        }
      }
    }
    SubtreeCounts counts;
    counts.state = levels_[level_][0];
    if (counts.state & MIXED)
    {
      counts.nodes = 1 + nodes;
      counts.inner = inner;
    }
    return counts;
  }

  /// Writes the subtree of the tile that build() stored in `storage` (nothing unless it is inner).
  void write(const MaskPlane& plane, const std::array<int, 3>& tile, std::uint8_t* storage, NodeWriter& out)
  {
    bind(plane, tile, storage);
    const std::uint8_t state = levels_[level_][0];
    if (!(state & MIXED))
      return;
    if (level_ == 2)
      level2Node(0, state, out);
    else
      node(level_, 0, state, out);
  }

private:
  void bind(const MaskPlane& plane, const std::array<int, 3>& tile, std::uint8_t* storage)
  {
    plane_ = &plane;
    for (int a = 0; a < 3; ++a)
      first1_[a] = tile[a] * blocks1_;
    for (unsigned l = 2; l <= level_; ++l)
    {
      levels_[l] = storage;
      storage += std::size_t(1) << (3 * (level_ - l));
    }
  }

  /// Whether every x key of the tile holds cells (the tile lying inside the plane along x).
  bool fullyPresentAlongX(const MaskPlane& plane) const
  {
    const std::uint8_t* presence = plane.x_presence.data() + (first1_[0] - plane.lo[0]);
    for (int x = 0; x < blocks1_; ++x)
      if (presence[x] != 0xFF)
        return false;
    return true;
  }

  /// For the four level-1 rows below the tile's row of level-2 blocks from (by, bz), the tile being
  /// inside the plane and present along x: 0 when every key of theirs holds cells and none is
  /// occupied, 1 when every one is, else -1.
  int uniformRows(int by, int bz) const
  {
    const MaskPlane& plane = *plane_;
    unsigned any = 0, all = 0xFF;
    for (int r = 0; r < 4; ++r)
    {
      const int y = by + (r & 1) - plane.lo[1], z = bz + (r >> 1) - plane.lo[2];
      if (unsigned(y) >= unsigned(plane.n[1]) || unsigned(z) >= unsigned(plane.n[2]) ||
          childPresence(3, plane.sides[1][std::size_t(y)], plane.sides[2][std::size_t(z)]) != 0xFF)
        return -1;
      const std::uint8_t* masks = plane.masks.get() + plane.index(first1_[0], by + (r & 1), bz + (r >> 1));
      int x = 0;
#if defined(__SSE2__)
      __m128i or_v = _mm_setzero_si128(), and_v = _mm_set1_epi8(-1);
      for (; x + 16 <= blocks1_; x += 16)
      {
        const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(masks + x));
        or_v = _mm_or_si128(or_v, v);
        and_v = _mm_and_si128(and_v, v);
      }
      any |= _mm_movemask_epi8(_mm_cmpeq_epi8(or_v, _mm_setzero_si128())) != 0xFFFF ? 0xFFu : 0u;
      all &= _mm_movemask_epi8(_mm_cmpeq_epi8(and_v, _mm_set1_epi8(-1))) == 0xFFFF ? 0xFFu : 0u;
#endif
      for (; x < blocks1_; ++x)
      {
        any |= masks[x];
        all &= masks[x];
      }
      if (any != 0 && all != 0xFF)
        return -1;
    }
    return any == 0 ? 0 : OCCUPIED;
  }

  /// The level-1 states of the tile's row of blocks (by, bz) into `out` (ABSENT outside the plane),
  /// adding the inner ones and their children to the counts.
  void levelOneRow(int by, int bz, std::uint8_t* __restrict out, std::uint64_t& nodes, std::uint64_t& inner) const
  {
    const MaskPlane& plane = *plane_;
    const int y = by - plane.lo[1], z = bz - plane.lo[2];
    if (unsigned(y) >= unsigned(plane.n[1]) || unsigned(z) >= unsigned(plane.n[2]))
    {
      std::memset(out, ABSENT, std::size_t(blocks1_));
      return;
    }
    const int x0 = std::max(first1_[0], plane.lo[0]), x1 = std::min(first1_[0] + blocks1_, plane.lo[0] + plane.n[0]);
    std::memset(out, ABSENT, std::size_t(x0 - first1_[0]));
    std::memset(out + (x1 - first1_[0]), ABSENT, std::size_t(first1_[0] + blocks1_ - x1));
    const std::uint8_t y_sides = plane.sides[1][std::size_t(y)], z_sides = plane.sides[2][std::size_t(z)];
    const std::uint8_t yz = childPresence(3, y_sides, z_sides);
    const unsigned yz_count = unsigned(SIDE_COUNT[y_sides] * SIDE_COUNT[z_sides]);
    const std::uint8_t* __restrict masks = plane.masks.get() + plane.index(x0, by, bz);
    const std::uint8_t* __restrict x_presence = plane.x_presence.data() + (x0 - plane.lo[0]);
    const std::uint8_t* __restrict x_count = plane.x_count.data() + (x0 - plane.lo[0]);
    std::uint8_t* __restrict row = out + (x0 - first1_[0]);
    const int width = x1 - x0;
    unsigned row_inner = 0, row_children = 0;
    int x = 0;
#if defined(__SSE2__)
    const __m128i zero = _mm_setzero_si128(), one = _mm_set1_epi8(1), all = _mm_set1_epi8(-1);
    const __m128i yz_v = _mm_set1_epi8(char(yz)), mixed = _mm_set1_epi8(MIXED), absent = _mm_set1_epi8(ABSENT);
    __m128i inner_sum = zero, children_sum = zero;
    for (; x + 16 <= width; x += 16)
    {
      const __m128i here = _mm_and_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(x_presence + x)), yz_v);
      const __m128i cells = _mm_loadu_si128(reinterpret_cast<const __m128i*>(masks + x));
      const __m128i no_cells = _mm_cmpeq_epi8(cells, zero);
      const __m128i leaf = _mm_and_si128(_mm_cmpeq_epi8(here, all), _mm_or_si128(no_cells, _mm_cmpeq_epi8(cells, all)));
      const __m128i inner_state = _mm_or_si128(mixed, _mm_andnot_si128(no_cells, one));
      __m128i state = _mm_or_si128(_mm_and_si128(leaf, _mm_and_si128(cells, one)), _mm_andnot_si128(leaf, inner_state));
      const __m128i none = _mm_cmpeq_epi8(here, zero);
      state = _mm_or_si128(_mm_and_si128(none, absent), _mm_andnot_si128(none, state));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(row + x), state);
      const __m128i is_inner = _mm_andnot_si128(_mm_or_si128(leaf, none), one);
      inner_sum = _mm_add_epi64(inner_sum, _mm_sad_epu8(is_inner, zero));
      const __m128i count =
          _mm_and_si128(_mm_cmpeq_epi8(is_inner, one), _mm_loadu_si128(reinterpret_cast<const __m128i*>(x_count + x)));
      children_sum = _mm_add_epi64(children_sum, _mm_sad_epu8(count, zero));
    }
    row_inner += unsigned(_mm_cvtsi128_si32(inner_sum) + _mm_cvtsi128_si32(_mm_unpackhi_epi64(inner_sum, inner_sum)));
    row_children +=
        unsigned(_mm_cvtsi128_si32(children_sum) + _mm_cvtsi128_si32(_mm_unpackhi_epi64(children_sum, children_sum)));
#endif
    for (; x < width; ++x)
    {
      // cellsState(), in byte operations the compiler vectorises.
      const std::uint8_t here = std::uint8_t(x_presence[x] & yz), cells = masks[x];
      const bool leaf = here == 0xFF && (cells == 0 || cells == 0xFF);
      const std::uint8_t inner_state = std::uint8_t(MIXED | (cells != 0));
      const std::uint8_t state = here == 0 ? ABSENT : leaf ? std::uint8_t(cells & 1) : inner_state;
      row[x] = state;
      const std::uint8_t is_inner = std::uint8_t((state >> 1) & 1);  // MIXED
      row_inner += is_inner;
      row_children += unsigned(is_inner * x_count[x]);
    }
    inner += row_inner;
    nodes += std::uint64_t(row_children) * yz_count;
  }

  /// The states of level-2 block x's children from the four level-1 rows, one per byte, in child order.
  std::uint64_t childrenOfLevel2(int x) const
  {
    std::uint64_t v = 0;
    for (int r = 0; r < 4; ++r)
    {
      const std::uint8_t* row = rows_[r].data() + 2 * x;
      v |= (std::uint64_t(row[0]) | std::uint64_t(row[1]) << 8) << (16 * r);
    }
    return v;
  }

  void node(unsigned level, std::size_t m, std::uint8_t state, NodeWriter& out) const
  {
    const std::uint8_t* children = levels_[level - 1] + 8 * m;
    out.inner(state, loadStates(children));
    for (unsigned c = 0; c < 8; ++c)
    {
      const std::uint8_t s = children[c];
      if (!(s & MIXED))
      {
        if (s != ABSENT)
          out.leaf(s);
      }
      else if (level == 3)
        level2Node(8 * m + c, s, out);
      else
        node(level - 1, 8 * m + c, s, out);
    }
  }

  /// An inner level-2 block: its level-1 children, read from the plane, and their cells.
  void level2Node(std::size_t m, std::uint8_t state, NodeWriter& out) const
  {
    const MaskPlane& plane = *plane_;
    const unsigned xyz = MORTON_DECODE.xyz[m];
    const int bx = first1_[0] + 2 * int(xyz & 15) - plane.lo[0];
    const int by = first1_[1] + 2 * int((xyz >> 4) & 15) - plane.lo[1];
    const int bz = first1_[2] + 2 * int(xyz >> 8) - plane.lo[2];
    std::uint8_t present[8], mask[8];
    if (bx >= 0 && by >= 0 && bz >= 0 && bx + 1 < plane.n[0] && by + 1 < plane.n[1] && bz + 1 < plane.n[2])
    {
      // All eight children inside the plane: two masks from each of four rows.
      const std::uint8_t x_sides[2] = { plane.sides[0][std::size_t(bx)], plane.sides[0][std::size_t(bx) + 1] };
      for (unsigned r = 0; r < 4; ++r)
      {
        const int y = by + int(r & 1), z = bz + int(r >> 1);
        const std::uint8_t yz = childPresence(3, plane.sides[1][std::size_t(y)], plane.sides[2][std::size_t(z)]);
        const std::uint8_t* row = plane.masks.get() + std::size_t(bx) +
                                  std::size_t(plane.n[0]) * (std::size_t(y) + std::size_t(plane.n[1]) * std::size_t(z));
        for (unsigned d = 0; d < 2; ++d)
        {
          present[2 * r + d] = std::uint8_t(childPresence(x_sides[d], 3, 3) & yz);
          mask[2 * r + d] = row[d];
        }
      }
    }
    else
    {
      for (unsigned c = 0; c < 8; ++c)
      {
        const int x = bx + int(c & 1), y = by + int((c >> 1) & 1), z = bz + int(c >> 2);
        const bool inside = unsigned(x) < unsigned(plane.n[0]) && unsigned(y) < unsigned(plane.n[1]) &&
                            unsigned(z) < unsigned(plane.n[2]);
        present[c] = inside ? childPresence(plane.sides[0][std::size_t(x)], plane.sides[1][std::size_t(y)],
                                            plane.sides[2][std::size_t(z)])
                            : 0;
        const std::size_t at =
            std::size_t(x) + std::size_t(plane.n[0]) * (std::size_t(y) + std::size_t(plane.n[1]) * std::size_t(z));
        mask[c] = inside ? plane.masks[at] : 0;
      }
    }
    std::uint64_t v = 0;
    for (unsigned c = 0; c < 8; ++c)
      v |= std::uint64_t(cellsState(present[c], mask[c])) << (8 * c);
    out.inner(state, v);
    for (unsigned c = 0; c < 8; ++c)
    {
      const std::uint8_t s = std::uint8_t(v >> (8 * c));
      if (s & MIXED)
        out.cells(s, present[c], mask[c]);
      else if (s != ABSENT)
        out.leaf(s);
    }
  }

  unsigned level_;
  int blocks1_;  // level-1 blocks per axis
  const MaskPlane* plane_ = nullptr;
  int first1_[3] = { 0, 0, 0 };                // the tile's first level-1 block
  std::vector<std::uint8_t> rows_[4];          // the level-1 states of the four rows below one row of level-2 blocks
  std::uint8_t* levels_[TILE_LEVEL + 1] = {};  // levels 2..level_, Morton order, in the tile's storage
};

/// Where a stream ends up after `count` units of `size` bytes (nullptr stays nullptr).
std::int8_t* advanced(std::int8_t* stream, std::uint64_t count, std::size_t size)
{
  return stream ? stream + count * size : nullptr;
}
}  // namespace

SubtreeCounts serializeCube(const KeyLattice& lattice, const CellBlock& cells, unsigned level,
                            const std::array<int, 3>& cube, const SubtreeAllocator& allocate, int threads)
{
  SubtreeCounts subtree;
  int key_lo[3], key_hi[3];
  std::uint64_t box_cells = 1;
  for (int a = 0; a < 3; ++a)
  {
    key_lo[a] = std::max(cube[a] << level, lattice.axis[a].firstKey());
    key_hi[a] = std::min(((cube[a] + 1) << level) - 1, lattice.axis[a].lastKey());
    if (key_lo[a] > key_hi[a] || lattice.axis[a].cellCount() == 0)
      return subtree;
    box_cells *= std::uint64_t(key_hi[a] - key_lo[a] + 1);
  }
  threads = box_cells >= PARALLEL_MIN_CELLS ? resolveThreads(threads) : 1;
  const MaskPlane plane = buildMaskPlane(lattice, cells, key_lo, key_hi, threads);
  const std::vector<std::int8_t> eight_leaves = NodeWriter::eightLeaves(lattice);

  const unsigned tile_level = std::min(level, TILE_LEVEL);
  if (tile_level == level)
  {
    TileBuilder tile(tile_level);
    std::vector<std::uint8_t> storage(TileBuilder::storageBytes(tile_level));
    SubtreeCounts counts = tile.build(plane, cube, storage.data());
    counts.occupied_cells = plane.occupied_cells;
    if (counts.state & MIXED)
    {
      const auto place = allocate(counts);
      NodeWriter out(lattice, eight_leaves, place.first, place.second);
      tile.write(plane, cube, storage.data(), out);
    }
    return counts;
  }

  std::array<int, 3> tile_lo, tile_hi;
  for (int a = 0; a < 3; ++a)
  {
    tile_lo[a] = key_lo[a] >> tile_level;
    tile_hi[a] = key_hi[a] >> tile_level;
  }
  CubeTree top(tile_level, level, tile_lo, tile_hi);
  const int tiles = int(top.childCount());
  // The tiles' levels 2..6 are kept between counting and writing (5 KiB a tile, 1/56 of a byte a
  // cell); the level-1 masks stay in the plane.
  const std::size_t tile_bytes = TileBuilder::storageBytes(tile_level);
  std::vector<std::uint8_t> storage(tile_bytes * std::size_t(tiles));
  // Each worker keeps one TileBuilder and takes the next tile; the tiles' results do not depend on
  // which worker builds them.
  const int workers = std::min(threads, tiles);
  const auto forEachTile = [&](const std::function<void(TileBuilder&, int)>& body)
  {
    std::atomic<int> next(0);
    parallelFor(workers, workers,
                [&](int)
                {
                  TileBuilder builder(tile_level);
                  for (int t; (t = next++) < tiles;)
                    body(builder, t);
                });
  };
  forEachTile(
      [&](TileBuilder& builder, int t)
      {
        top.setChild(std::size_t(t),
                     builder.build(plane, top.childCube(std::size_t(t)), storage.data() + tile_bytes * std::size_t(t)));
      });
  SubtreeCounts counts = top.build();
  counts.occupied_cells = plane.occupied_cells;
  if (!(counts.state & MIXED))
    return counts;
  const auto place = allocate(counts);

  // The nodes above the tiles, and where each inner tile's bytes go.
  std::vector<std::int8_t*> tile_binary(std::size_t(tiles), nullptr), tile_full(std::size_t(tiles), nullptr);
  NodeWriter out(lattice, eight_leaves, place.first, place.second);
  top.write(out,
            [&](std::size_t t, NodeWriter& at)
            {
              tile_binary[t] = at.binary();
              tile_full[t] = at.full();
              at.binary() = advanced(at.binary(), top.child(t).inner, 2);
              at.full() = advanced(at.full(), top.child(t).nodes, FULL_NODE_BYTES);
            });
  forEachTile(
      [&](TileBuilder& builder, int t)
      {
        if (!(top.child(std::size_t(t)).state & MIXED))
          return;
        NodeWriter tile_out(lattice, eight_leaves, tile_binary[std::size_t(t)], tile_full[std::size_t(t)]);
        builder.write(plane, top.childCube(std::size_t(t)), storage.data() + tile_bytes * std::size_t(t), tile_out);
      });
  return counts;
}

}  // namespace detail
}  // namespace map_builder::core
