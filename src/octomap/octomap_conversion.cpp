#include "map_builder/octomap/octomap_conversion.h"

#include "map_builder/util/errors.h"
#include "map_builder/util/parallel_for.h"

#include "octomap/internal/octomap_blocks.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) || defined(__i386__)
#include <tmmintrin.h>
#define MAP_BUILDER_SSSE3_GATHER 1
#endif

#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <istream>
#include <memory>
#include <new>
#include <sstream>
#include <streambuf>
#include <string>
#include <vector>

// The tree is never built node by node. The cells are read once, row by row, into one occupancy
// bit mask per 2^3 key block (level 1, the mask plane). Per key-aligned tile of 64^3 keys, levels
// 2..6 are reduced from the plane's rows and kept in Morton order (the children of block m are
// blocks 8m..8m+7 of the level below), and the tile's nodes are written depth first straight from
// them and the plane: the writes of a tile are sequential and its reads stay in a few small
// arrays. A small tree of the tiles' states joins them under the root. The node counts are known
// before anything is written, so each stream is allocated once at its exact size and every tile
// writes its own part of it, on any thread. The result is node for node what per-cell
// updateNode(), updateInnerOccupancy() and prune() give (test_octomap_conversion.cpp checks that).
//
// Keys need not be consecutive: half a cell off the lattice two cells can share a key and the
// next key stays empty; the cells of each key are ORed, an empty key is absent (unknown).

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the child-state arithmetic reads 8 states as one word");

namespace map_builder::core
{
namespace detail
{
namespace
{
/// Tiles are cubes of 2^TILE_LEVEL keys a side (or the serialised cube itself when smaller).
constexpr unsigned TILE_LEVEL = 6;
/// Grids of fewer cells are serialised on one thread: starting one costs more than it saves.
constexpr std::uint64_t PARALLEL_MIN_CELLS = std::uint64_t(1) << 18;

constexpr std::uint64_t BYTE_ONES = 0x0101010101010101ULL;

/// Bit 0 of each byte of `bits` (the others zero), gathered into bits 0..7 (byte i to bit i).
inline unsigned gatherByteBits(std::uint64_t bits)
{
  return unsigned((bits * 0x0102040810204080ULL) >> 56);
}

inline std::uint64_t loadStates(const std::uint8_t* states)
{
  std::uint64_t v;
  std::memcpy(&v, states, sizeof(v));
  return v;
}

/// The state of a parent from its eight children's states `v` (one per byte, child order):
/// absent if all are, a leaf if all are that leaf, else inner, occupied if any child is.
inline std::uint8_t parentState(std::uint64_t v)
{
  if (v == ABSENT * BYTE_ONES)
    return ABSENT;
  if (v == 0)
    return 0;
  if (v == BYTE_ONES)
    return OCCUPIED;
  return std::uint8_t(MIXED | ((v & BYTE_ONES) != 0 ? OCCUPIED : 0));
}

/// How many of the eight children `v` are present (not ABSENT, the only state with bit 2).
inline unsigned presentChildren(std::uint64_t v)
{
  return 8u - unsigned((((v >> 2) & BYTE_ONES) * BYTE_ONES) >> 56);  // the sum of the 0/1 bytes
}

/// Bit c set for each OctoMap child c (bit 0 from x, bit 1 from y, bit 2 from z) of a block whose
/// children lie inside the grid on the given sides: per axis bit 0 for the low child, bit 1 for the
/// high one.
inline std::uint8_t childPresence(unsigned x_sides, unsigned y_sides, unsigned z_sides)
{
  static constexpr std::uint8_t X[4] = { 0x00, 0x55, 0xAA, 0xFF }, Y[4] = { 0x00, 0x33, 0xCC, 0xFF },
                                Z[4] = { 0x00, 0x0F, 0xF0, 0xFF };
  return std::uint8_t(X[x_sides] & Y[y_sides] & Z[z_sides]);
}

/// How many of a block's two keys along an axis are present, by its sides.
constexpr std::uint8_t SIDE_COUNT[4] = { 0, 1, 1, 2 };

/// A level-1 block's state from its present cells and the occupied ones: only eight alike cells make a leaf.
inline std::uint8_t cellsState(std::uint8_t present, std::uint8_t mask)
{
  if (present == 0)
    return ABSENT;
  return present == 0xFF && (mask == 0 || mask == 0xFF) ? std::uint8_t(mask & 1) : std::uint8_t(MIXED | (mask != 0));
}

/// Bits 0-3 of `bits` moved to bits 0, 2, 4 and 6.
constexpr std::uint8_t spreadNibble(unsigned bits)
{
  return std::uint8_t((bits & 1) | (bits & 2) << 1 | (bits & 4) << 2 | (bits & 8) << 3);
}

/// Bits 0-4 of `bits` moved to bits 0, 3, 6, 9 and 12: one axis of a Morton index.
constexpr unsigned spreadMorton(unsigned bits)
{
  return (bits & 1) | (bits & 2) << 2 | (bits & 4) << 4 | (bits & 8) << 6 | (bits & 16) << 8;
}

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

/**
 * Level 1 of a key box: per 2^3 block, bit c set when its child c (a key) holds an occupied cell.
 * Blocks are stored x fastest over the box's block range; a key without cells contributes 0.
 */
struct MaskPlane
{
  int lo[3] = { 0, 0, 0 };  // first block per axis
  int n[3] = { 0, 0, 0 };   // blocks per axis
  std::unique_ptr<std::uint8_t[]> masks;  // every mask is written, so never zeroed first
  /// Per axis and block (relative to lo): bit 0 when its low key holds cells of the box, bit 1 the high one.
  std::vector<std::uint8_t> sides[3];
  /// Per x block: childPresence() of its x sides alone, and how many of its x keys hold cells.
  std::vector<std::uint8_t> x_presence, x_count;
  /// Occupied cells among those read (every cell of the box's keys).
  std::uint64_t occupied_cells = 0;

  std::size_t index(int bx, int by, int bz) const
  {
    return std::size_t(bx - lo[0]) + std::size_t(n[0]) * (std::size_t(by - lo[1]) + std::size_t(n[1]) * std::size_t(bz - lo[2]));
  }
};

/// The masks of one row of blocks from its four key rows (child bits 2r and 2r+1 from row r, low
/// and high x key); each row holds 2 * blocks bytes from the first block's low key, non-zero occupied.
void maskRow(const std::uint8_t* const (&rows)[4], int blocks, std::uint8_t* __restrict out)
{
  int b = 0;
#if defined(__SSE2__)
  const __m128i one = _mm_set1_epi8(1), low_byte = _mm_set1_epi16(0x00FF);
  for (; b + 8 <= blocks; b += 8)
  {
    // Per 16-bit lane one block: low byte the low-x key, high byte the high-x key.
    __m128i mask = _mm_setzero_si128();
    for (int r = 0; r < 4; ++r)
    {
      const __m128i v = _mm_min_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(rows[r] + 2 * b)), one);
      const __m128i pair = _mm_or_si128(_mm_and_si128(v, low_byte), _mm_slli_epi16(_mm_srli_epi16(v, 8), 1));
      mask = _mm_or_si128(mask, _mm_slli_epi16(pair, 2 * r));
    }
    _mm_storel_epi64(reinterpret_cast<__m128i*>(out + b), _mm_packus_epi16(mask, mask));
  }
#endif
  for (; b < blocks; ++b)
  {
    unsigned mask = 0;
    for (int r = 0; r < 4; ++r)
      mask |= unsigned(rows[r][2 * b] != 0) << (2 * r) | unsigned(rows[r][2 * b + 1] != 0) << (2 * r + 1);
    out[b] = std::uint8_t(mask);
  }
}

/// The non-zero bytes of [data, data + n), counted while the row is in cache (a pass of its own over
/// the grid would cost as much as reading it for the masks).
inline unsigned countNonZero(const std::uint8_t* data, int n)
{
  unsigned count = 0;
  int i = 0;
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  __m128i zeros = zero;
  for (; i + 16 <= n; i += 16)
  {
    const __m128i is_zero = _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(data + i)), zero);
    zeros = _mm_add_epi64(zeros, _mm_sad_epu8(_mm_and_si128(is_zero, _mm_set1_epi8(1)), zero));
  }
  count = unsigned(i) - unsigned(_mm_cvtsi128_si32(zeros) + _mm_cvtsi128_si32(_mm_unpackhi_epi64(zeros, zeros)));
#endif
  for (; i < n; ++i)
    count += data[i] != 0;
  return count;
}

/// Cells [cell, cell + length) of a row (relative to the key box's first cell) whose keys are
/// [key, key + length) (relative to its first key).
struct KeyRun
{
  int key, cell, length;
  bool shared;  ///< the first cell's key is also the last key of the run before
};

/// dst[i] = src[i] for i < n, in 16-, 8- or 4-byte moves (overlapping at the end): runs are short,
/// and a call to memcpy would cost more than the copy.
inline void copyBytes(std::uint8_t* dst, const std::uint8_t* src, int n)
{
  if (n >= 16)
  {
    for (int i = 0; i + 16 <= n; i += 16)
      std::memcpy(dst + i, src + i, 16);
    std::memcpy(dst + n - 16, src + n - 16, 16);
  }
  else if (n >= 8)
  {
    std::memcpy(dst, src, 8);
    std::memcpy(dst + n - 8, src + n - 8, 8);
  }
  else if (n >= 4)
  {
    std::memcpy(dst, src, 4);
    std::memcpy(dst + n - 4, src + n - 4, 4);
  }
  else
    for (int i = 0; i < n; ++i)
      dst[i] = src[i];
}

/// dst[i] |= src[i] for i < n (ORing a byte twice changes nothing, so the moves may overlap).
inline void orBytes(std::uint8_t* dst, const std::uint8_t* src, int n)
{
  int i = 0;
#if defined(__SSE2__)
  for (; i + 16 <= n; i += 16)
  {
    const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(dst + i));
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + i), _mm_or_si128(a, b));
  }
#endif
  for (; i < n; ++i)
    dst[i] |= src[i];
}

/**
 * The keys of 16 consecutive x keys from a cell row at the half-cell shift, with SSSE3 byte
 * shuffles: the cells of those keys lie within 32 cells from `window`, loaded as two 16-byte
 * halves; each key takes its first cell and its second (if it holds two) from either half, a
 * key without cells takes nothing (index 0x80 gives 0).
 */
struct GatherGroup
{
  int window;
  std::uint8_t first_low[16], first_high[16], second_low[16], second_high[16];
};

#if defined(MAP_BUILDER_SSSE3_GATHER)
/// dst[t] (or dst[t] |=, for a further cell row of the same key row) for the groups' keys.
__attribute__((target("ssse3"))) void gatherGroups(const GatherGroup* groups, std::size_t count,
                                                     const std::uint8_t* src, std::uint8_t* dst, bool first_row)
{
  for (std::size_t g = 0; g < count; ++g, dst += 16)
  {
    const GatherGroup& group = groups[g];
    const __m128i low = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + group.window));
    const __m128i high = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + group.window + 16));
    const __m128i first_low = _mm_shuffle_epi8(low, _mm_loadu_si128(reinterpret_cast<const __m128i*>(group.first_low)));
    const __m128i first_high = _mm_shuffle_epi8(high, _mm_loadu_si128(reinterpret_cast<const __m128i*>(group.first_high)));
    const __m128i second_low =
        _mm_shuffle_epi8(low, _mm_loadu_si128(reinterpret_cast<const __m128i*>(group.second_low)));
    const __m128i second_high =
        _mm_shuffle_epi8(high, _mm_loadu_si128(reinterpret_cast<const __m128i*>(group.second_high)));
    __m128i keys = _mm_or_si128(_mm_or_si128(first_low, first_high), _mm_or_si128(second_low, second_high));
    if (!first_row)
      keys = _mm_or_si128(keys, _mm_loadu_si128(reinterpret_cast<const __m128i*>(dst)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), keys);
  }
}

bool canGather()
{
  static const bool supported = __builtin_cpu_supports("ssse3");
  return supported;
}
#else
void gatherGroups(const GatherGroup*, std::size_t, const std::uint8_t*, std::uint8_t*, bool) {}
bool canGather() { return false; }
#endif

/**
 * The shuffles of gatherGroups() for the keys [key_lo, key_lo + keys) of an axis whose cells begin
 * at `first_cell`, as many whole groups from the first key as stay inside the cells; the keys after
 * them are gathered one by one.
 */
std::vector<GatherGroup> gatherGroupsFor(const KeyAxis& axis, int key_lo, int keys, int first_cell, int cell_count)
{
  std::vector<GatherGroup> groups;
  for (int t0 = 0; t0 + 16 <= keys; t0 += 16)
  {
    GatherGroup group;
    group.window = axis.firstCellFrom(key_lo + t0) - first_cell;
    if (group.window + 32 > cell_count)
      break;
    bool fits = true;
    for (int t = 0; t < 16; ++t)
    {
      const int key = key_lo + t0 + t, first = axis.firstCellFrom(key) - first_cell - group.window;
      const int count = axis.cellsOf(key);
      const int indices[2] = { count > 0 ? first : -1, count > 1 ? first + 1 : -1 };
      fits = fits && indices[0] < 32 && indices[1] < 32;
      std::uint8_t* low[2] = { group.first_low, group.second_low };
      std::uint8_t* high[2] = { group.first_high, group.second_high };
      for (int c = 0; c < 2; ++c)
      {
        const int index = indices[c];
        low[c][t] = index >= 0 && index < 16 ? std::uint8_t(index) : 0x80;
        high[c][t] = index >= 16 && index < 32 ? std::uint8_t(index - 16) : 0x80;
      }
    }
    if (!fits)
      break;
    groups.push_back(group);
  }
  return groups;
}

/**
 * The mask plane of the key box [key_lo, key_hi] (inclusive) from `cells`, which hold every cell
 * of its keys. Each key row (one y and one z key) is the OR of the cell rows of its keys, with
 * the x keys gathered from their cells, in a zero-padded buffer starting at an even key.
 */
MaskPlane buildMaskPlane(const KeyLattice& lattice, const CellBlock& cells, const int (&key_lo)[3],
                         const int (&key_hi)[3], int threads)
{
  MaskPlane plane;
  for (int a = 0; a < 3; ++a)
  {
    plane.lo[a] = key_lo[a] >> 1;
    plane.n[a] = (key_hi[a] >> 1) - plane.lo[a] + 1;
    plane.sides[a].resize(std::size_t(plane.n[a]));
    for (int b = 0; b < plane.n[a]; ++b)
    {
      unsigned sides = 0;
      for (int d = 0; d < 2; ++d)
      {
        const int key = 2 * (plane.lo[a] + b) + d;
        if (key >= key_lo[a] && key <= key_hi[a] && lattice.axis[a].cellsOf(key) > 0)
          sides |= 1u << d;
      }
      plane.sides[a][std::size_t(b)] = std::uint8_t(sides);
    }
  }
  for (const std::uint8_t sides : plane.sides[0])
  {
    plane.x_presence.push_back(childPresence(sides, 3, 3));
    plane.x_count.push_back(SIDE_COUNT[sides]);
  }
  plane.masks.reset(new std::uint8_t[std::size_t(plane.n[0]) * std::size_t(plane.n[1]) * std::size_t(plane.n[2])]);

  // Along x, the box's cells as runs whose keys are consecutive: one run for the whole row off the
  // half-cell shift; at it, a new run starts where two cells share a key (its first cell is ORed
  // into the key the last run ended on) or where a key is skipped (that key stays 0).
  const KeyAxis& x_axis = lattice.axis[0];
  const int first_cell = x_axis.firstCellFrom(key_lo[0]), cell_count = x_axis.firstCellFrom(key_hi[0] + 1) - first_cell;
  const int row_offset = first_cell - cells.begin[0];
  const int key_offset = key_lo[0] - 2 * plane.lo[0];  // 0 or 1: where the box's first key sits in a key row
  const int keys = key_hi[0] - key_lo[0] + 1;
  std::vector<KeyRun> runs;
  std::vector<int> empty_keys;
  for (int c = 0; c < cell_count; ++c)
  {
    const int key = x_axis.keyOf(first_cell + c) - key_lo[0];
    if (!runs.empty() && key == runs.back().key + runs.back().length)
    {
      ++runs.back().length;
      continue;
    }
    const bool shared = !runs.empty() && key == runs.back().key + runs.back().length - 1;
    if (!runs.empty())
      for (int gap = runs.back().key + runs.back().length; gap < key; ++gap)
        empty_keys.push_back(gap);
    runs.push_back({ key, c, 1, shared });
  }

  // Off the consecutive case, where the CPU has byte shuffles, the keys are gathered 16 at a time
  // (cheaper than short runs), the last few one by one.
  const std::vector<GatherGroup> groups =
      !x_axis.contiguous() && canGather() ? gatherGroupsFor(x_axis, key_lo[0], keys, first_cell, cell_count)
                                          : std::vector<GatherGroup>();
  const int gathered = 16 * int(groups.size());
  std::vector<std::int32_t> tail_first, tail_count;
  for (int t = gathered; !groups.empty() && t < keys; ++t)
  {
    tail_first.push_back(x_axis.firstCellFrom(key_lo[0] + t) - first_cell);
    tail_count.push_back(x_axis.cellsOf(key_lo[0] + t));
  }

  const std::size_t row_bytes = 2 * std::size_t(plane.n[0]);
  const std::uint64_t box_cells = std::uint64_t(cell_count) * std::uint64_t(plane.n[1]) * std::uint64_t(plane.n[2]) * 4;
  std::vector<std::uint64_t> slab_occupied(std::size_t(plane.n[2]), 0);
  parallelFor(plane.n[2], box_cells >= PARALLEL_MIN_CELLS ? threads : 1, [&](int slab) {
    const int key_count = keys, offset = key_offset;
    std::uint64_t occupied = 0;
    const std::size_t bytes = row_bytes;
    std::vector<std::uint8_t> buffers(5 * bytes, 0);
    const std::uint8_t* const zero_row = buffers.data() + 4 * bytes;
    const int bz = plane.lo[2] + slab;
    for (int by = plane.lo[1]; by < plane.lo[1] + plane.n[1]; ++by)
    {
      const std::uint8_t* rows[4];
      for (int r = 0; r < 4; ++r)
      {
        const int ky = 2 * by + (r & 1), kz = 2 * bz + (r >> 1);
        const int nj = ky >= key_lo[1] && ky <= key_hi[1] ? lattice.axis[1].cellsOf(ky) : 0;
        const int nk = kz >= key_lo[2] && kz <= key_hi[2] ? lattice.axis[2].cellsOf(kz) : 0;
        if (nj == 0 || nk == 0)
        {
          rows[r] = zero_row;
          continue;
        }
        std::uint8_t* key_row = buffers.data() + std::size_t(r) * bytes;
        std::uint8_t* dst = key_row + offset;
        const int j0 = lattice.axis[1].firstCellFrom(ky), k0 = lattice.axis[2].firstCellFrom(kz);
        // The keys outside the box and the empty ones are 0; the first cell row is copied, the
        // others (cells sharing a y or z key) ORed in.
        std::memset(key_row, 0, std::size_t(offset));
        std::memset(key_row + offset + key_count, 0, bytes - std::size_t(offset + key_count));
        if (groups.empty())
          for (const int key : empty_keys)
            dst[key] = 0;
        bool first_row = true;
        for (int k = k0; k < k0 + nk; ++k)
        {
          for (int j = j0; j < j0 + nj; ++j, first_row = false)
          {
            const std::uint8_t* src = cells.row(j, k) + row_offset;
            occupied += countNonZero(src, cell_count);
            if (!groups.empty())
            {
              gatherGroups(groups.data(), groups.size(), src, dst, first_row);
              for (std::size_t t = 0; t < tail_first.size(); ++t)
              {
                const int first = tail_first[t], count = tail_count[t];
                const std::uint8_t value = std::uint8_t((count > 0 ? src[first] : 0) | (count > 1 ? src[first + 1] : 0));
                dst[gathered + int(t)] = first_row ? value : std::uint8_t(dst[gathered + int(t)] | value);
              }
              continue;
            }
            for (const KeyRun& run : runs)
            {
              if (!first_row)
                orBytes(dst + run.key, src + run.cell, run.length);
              else if (run.shared)
              {
                dst[run.key] |= src[run.cell];
                copyBytes(dst + run.key + 1, src + run.cell + 1, run.length - 1);
              }
              else
                copyBytes(dst + run.key, src + run.cell, run.length);
            }
          }
        }
        rows[r] = key_row;
      }
      maskRow(rows, plane.n[0], plane.masks.get() + plane.index(plane.lo[0], by, bz));
    }
    slab_occupied[std::size_t(slab)] = occupied;
  });
  for (const std::uint64_t occupied : slab_occupied)
    plane.occupied_cells += occupied;
  return plane;
}

/// Writes nodes into the two streams (either may be absent) as OccupancyOcTreeBase::writeBinaryNode()
/// (two bytes of 2-bit child codes per inner node, children 0-3 then 4-7: 01 free leaf, 10 occupied
/// leaf, 11 inner, 00 none) and OcTreeBaseImpl::writeNodesRecurs() (float log-odds and child mask
/// per node) write them; both in the same depth-first order, so one walk writes both.
class NodeWriter
{
public:
  NodeWriter(const KeyLattice& lattice, const std::vector<std::int8_t>& eight_leaves, std::int8_t* binary,
             std::int8_t* full)
    : binary_(binary), full_(full), eight_leaves_(eight_leaves.data())
  {
    std::memcpy(occupied_value_, &lattice.occupied_log, sizeof(float));
    std::memcpy(free_value_, &lattice.free_log, sizeof(float));
  }

  /// The eight leaf records below a level-1 block inside the grid, for each cell mask.
  static std::vector<std::int8_t> eightLeaves(const KeyLattice& lattice)
  {
    std::vector<std::int8_t> table(256 * 8 * FULL_NODE_BYTES);
    std::int8_t* leaf = table.data();
    for (unsigned mask = 0; mask < 256; ++mask)
      for (unsigned c = 0; c < 8; ++c, leaf += FULL_NODE_BYTES)
      {
        std::memcpy(leaf, ((mask >> c) & 1) ? &lattice.occupied_log : &lattice.free_log, sizeof(float));
        leaf[sizeof(float)] = 0;
      }
    return table;
  }

  std::int8_t*& binary() { return binary_; }
  std::int8_t*& full() { return full_; }

  /// A leaf (any present state without MIXED): a record without children.
  void leaf(std::uint8_t state)
  {
    if (full_)
      full_ = record(full_, state, 0);
  }

  /// An inner node of `state` whose eight children have the states `children` (one per byte).
  void inner(std::uint8_t state, std::uint64_t children)
  {
    if (binary_)
    {
      const std::uint64_t high = (children | children >> 1) & BYTE_ONES;  // leaf occupied or inner
      const std::uint64_t none = ~(children | children >> 1 | children >> 2) & BYTE_ONES;
      const std::uint64_t low = ((children >> 1) & BYTE_ONES) | none;  // leaf free or inner
      const unsigned lo = gatherByteBits(low), hi = gatherByteBits(high);
      std::int8_t* binary = binary_;
      binary[0] = std::int8_t(spreadNibble(lo & 0xF) | spreadNibble(hi & 0xF) << 1);
      binary[1] = std::int8_t(spreadNibble(lo >> 4) | spreadNibble(hi >> 4) << 1);
      binary_ = binary + 2;
    }
    if (full_)
      full_ = record(full_, state, std::uint8_t(~gatherByteBits((children >> 2) & BYTE_ONES)));
  }

  /// An inner level-1 block: its present cells and the occupied ones among them are its children.
  void cells(std::uint8_t state, std::uint8_t present, std::uint8_t mask)
  {
    if (binary_)
    {
      // Code 01 + occupied for a present cell, 00 for a missing one; the 2-bit fields cannot carry.
      std::int8_t* binary = binary_;
      binary[0] = std::int8_t(spreadNibble(present & 0xF) + spreadNibble(mask & 0xF));
      binary[1] = std::int8_t(spreadNibble(present >> 4) + spreadNibble(mask >> 4));
      binary_ = binary + 2;
    }
    if (full_)
    {
      std::int8_t* full = record(full_, state, present);
      const std::int8_t* leaves = eight_leaves_ + std::size_t(mask) * 8 * FULL_NODE_BYTES;
      if (present == 0xFF)
      {
        std::memcpy(full, leaves, 8 * FULL_NODE_BYTES);
        full += 8 * FULL_NODE_BYTES;
      }
      else
        for (unsigned left = present; left != 0; left &= left - 1)
        {
          std::memcpy(full, leaves + FULL_NODE_BYTES * unsigned(__builtin_ctz(left)), FULL_NODE_BYTES);
          full += FULL_NODE_BYTES;
        }
      full_ = full;
    }
  }

private:
  std::int8_t* record(std::int8_t* full, std::uint8_t state, std::uint8_t child_mask) const
  {
    std::memcpy(full, (state & OCCUPIED) ? occupied_value_ : free_value_, sizeof(float));
    full[sizeof(float)] = std::int8_t(child_mask);
    return full + FULL_NODE_BYTES;
  }

  std::int8_t* binary_;  // nullptr: not written
  std::int8_t* full_;    // nullptr: not written
  const std::int8_t* eight_leaves_;
  std::int8_t occupied_value_[sizeof(float)];
  std::int8_t free_value_[sizeof(float)];
};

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
      const __m128i count = _mm_and_si128(_mm_cmpeq_epi8(is_inner, one),
                                          _mm_loadu_si128(reinterpret_cast<const __m128i*>(x_count + x)));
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
    const int bx = first1_[0] + 2 * int(xyz & 15) - plane.lo[0], by = first1_[1] + 2 * int((xyz >> 4) & 15) - plane.lo[1],
              bz = first1_[2] + 2 * int(xyz >> 8) - plane.lo[2];
    std::uint8_t present[8], mask[8];
    if (bx >= 0 && by >= 0 && bz >= 0 && bx + 1 < plane.n[0] && by + 1 < plane.n[1] && bz + 1 < plane.n[2])
    {
      // All eight children inside the plane: two masks from each of four rows.
      const std::uint8_t x_sides[2] = { plane.sides[0][std::size_t(bx)], plane.sides[0][std::size_t(bx) + 1] };
      for (unsigned r = 0; r < 4; ++r)
      {
        const int y = by + int(r & 1), z = bz + int(r >> 1);
        const std::uint8_t yz = childPresence(3, plane.sides[1][std::size_t(y)], plane.sides[2][std::size_t(z)]);
        const std::uint8_t* row =
            plane.masks.get() + std::size_t(bx) + std::size_t(plane.n[0]) * (std::size_t(y) + std::size_t(plane.n[1]) * std::size_t(z));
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
        const bool inside =
            unsigned(x) < unsigned(plane.n[0]) && unsigned(y) < unsigned(plane.n[1]) && unsigned(z) < unsigned(plane.n[2]);
        present[c] = inside ? childPresence(plane.sides[0][std::size_t(x)], plane.sides[1][std::size_t(y)],
                                            plane.sides[2][std::size_t(z)]) :
                              0;
        mask[c] = inside ? plane.masks[std::size_t(x) + std::size_t(plane.n[0]) * (std::size_t(y) + std::size_t(plane.n[1]) * std::size_t(z))] : 0;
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
  int first1_[3] = { 0, 0, 0 };  // the tile's first level-1 block
  std::vector<std::uint8_t> rows_[4];  // the level-1 states of the four rows below one row of level-2 blocks
  std::uint8_t* levels_[TILE_LEVEL + 1] = {};  // levels 2..level_, Morton order, in the tile's storage
};

/**
 * The tree between a cube (the root, of level `root_level`) and the cubes of `child_level` below
 * it that lie in a box: their states and counts go in, the levels between are reduced from them,
 * and write() writes the nodes above the children and hands each inner child its place in the
 * streams. Levels are stored x fastest over the box's range, which is small: one entry per tile
 * or per block of the tiled build.
 */
class CubeTree
{
public:
  CubeTree(unsigned child_level, unsigned root_level, const std::array<int, 3>& lo, const std::array<int, 3>& hi)
    : child_level_(child_level), root_level_(root_level)
  {
    Box box;
    for (int a = 0; a < 3; ++a)
    {
      box.lo[a] = lo[a];
      box.n[a] = hi[a] - lo[a] + 1;
    }
    box.state.assign(box.size(), ABSENT);
    levels_.push_back(std::move(box));
    children_.resize(levels_[0].size());
  }

  std::size_t childCount() const { return children_.size(); }
  std::size_t childIndex(const std::array<int, 3>& cube) const { return levels_[0].index(cube[0], cube[1], cube[2]); }
  std::array<int, 3> childCube(std::size_t index) const
  {
    const Box& box = levels_[0];
    const int x = int(index % std::size_t(box.n[0])), rest = int(index / std::size_t(box.n[0]));
    return { box.lo[0] + x, box.lo[1] + rest % box.n[1], box.lo[2] + rest / box.n[1] };
  }
  void setChild(std::size_t index, const SubtreeCounts& counts)
  {
    children_[index] = counts;
    levels_[0].state[index] = counts.state;
  }
  const SubtreeCounts& child(std::size_t index) const { return children_[index]; }

  /// Reduces the levels above the children; returns the root's subtree counts.
  SubtreeCounts build()
  {
    std::uint64_t nodes = 0, inner = 0;
    for (unsigned level = child_level_ + 1; level <= root_level_; ++level)
    {
      const Box& below = levels_.back();
      Box box;
      for (int a = 0; a < 3; ++a)
      {
        box.lo[a] = below.lo[a] >> 1;
        box.n[a] = ((below.lo[a] + below.n[a] - 1) >> 1) - box.lo[a] + 1;
      }
      box.state.resize(box.size());
      for (int z = box.lo[2]; z < box.lo[2] + box.n[2]; ++z)
        for (int y = box.lo[1]; y < box.lo[1] + box.n[1]; ++y)
          for (int x = box.lo[0]; x < box.lo[0] + box.n[0]; ++x)
          {
            // prune() never collapses the root; no grid could make it a leaf anyway, as a side of
            // 32767 cells fills no level-15 cube.
            const std::uint64_t v = childStates(below, x, y, z);
            const std::uint8_t state = parentState(v);
            box.state[box.index(x, y, z)] = state;
            if (state & MIXED)
            {
              ++inner;
              nodes += presentChildren(v);
            }
          }
      levels_.push_back(std::move(box));
    }
    SubtreeCounts root;
    root.state = levels_.back().state[0];
    if (root.state & MIXED)
    {
      root.nodes = 1 + nodes;
      root.inner = inner;
      for (const SubtreeCounts& child : children_)
        if (child.state & MIXED)
        {
          root.nodes += child.nodes - 1;
          root.inner += child.inner;
        }
    }
    return root;
  }

  /// Writes the nodes above the children; `child(index, out)` writes inner child `index` at out's
  /// pointers and must advance them by exactly its counts.
  template <class WriteChild>
  void write(NodeWriter& out, WriteChild&& child) const
  {
    const Box& root = levels_.back();
    if (root.state[0] & MIXED)
      node(root_level_, root.lo[0], root.lo[1], root.lo[2], root.state[0], out, child);
  }

private:
  struct Box
  {
    int lo[3] = { 0, 0, 0 };
    int n[3] = { 0, 0, 0 };
    std::vector<std::uint8_t> state;
    std::size_t size() const { return std::size_t(n[0]) * std::size_t(n[1]) * std::size_t(n[2]); }
    std::size_t index(int x, int y, int z) const
    {
      return std::size_t(x - lo[0]) + std::size_t(n[0]) * (std::size_t(y - lo[1]) + std::size_t(n[1]) * std::size_t(z - lo[2]));
    }
    std::uint8_t at(int x, int y, int z) const
    {
      const bool inside = unsigned(x - lo[0]) < unsigned(n[0]) && unsigned(y - lo[1]) < unsigned(n[1]) &&
                          unsigned(z - lo[2]) < unsigned(n[2]);
      return inside ? state[index(x, y, z)] : ABSENT;
    }
  };

  /// The eight children of parent (x, y, z) in the box below, one state per byte, in child order.
  static std::uint64_t childStates(const Box& below, int x, int y, int z)
  {
    std::uint64_t v = 0;
    for (unsigned c = 0; c < 8; ++c)
      v |= std::uint64_t(below.at(2 * x + int(c & 1), 2 * y + int((c >> 1) & 1), 2 * z + int(c >> 2))) << (8 * c);
    return v;
  }

  template <class WriteChild>
  void node(unsigned level, int x, int y, int z, std::uint8_t state, NodeWriter& out, WriteChild& child) const
  {
    const Box& below = levels_[level - 1 - child_level_];
    const std::uint64_t v = childStates(below, x, y, z);
    out.inner(state, v);
    for (unsigned c = 0; c < 8; ++c)
    {
      const std::uint8_t s = std::uint8_t(v >> (8 * c));
      const int cx = 2 * x + int(c & 1), cy = 2 * y + int((c >> 1) & 1), cz = 2 * z + int(c >> 2);
      if (!(s & MIXED))
      {
        if (s != ABSENT)
          out.leaf(s);
      }
      else if (level - 1 == child_level_)
        child(below.index(cx, cy, cz), out);
      else
        node(level - 1, cx, cy, cz, s, out, child);
    }
  }

  unsigned child_level_, root_level_;
  std::vector<Box> levels_;  // child_level_ .. root_level_
  std::vector<SubtreeCounts> children_;
};

/// Asks for transparent huge pages for a large buffer about to be written whole: a fault per 2 MiB
/// instead of per 4 KiB saves a third of the time the writing takes.
void adviseHugePages(void* data, std::size_t bytes)
{
#if defined(MADV_HUGEPAGE)
  constexpr std::size_t HUGE_PAGE = std::size_t(2) << 20;
  if (bytes >= 4 * HUGE_PAGE)
  {
    const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1);
    const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(HUGE_PAGE - 1);
    if (end > begin)
      madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // advice only: failure changes nothing
  }
#else
  (void)data;
  (void)bytes;
#endif
}

/// Sizes a stream exactly; its bytes are then written, never read first.
void allocateStream(PayloadBytes& stream, std::size_t bytes, std::size_t headroom)
{
  stream = PayloadBytes(bytes, headroom, UNINITIALIZED);
  adviseHugePages(stream.data(), bytes);
}

/// Where a stream ends up after `count` units of `size` bytes (nullptr stays nullptr).
std::int8_t* advanced(std::int8_t* stream, std::uint64_t count, std::size_t size)
{
  return stream ? stream + count * size : nullptr;
}
}  // namespace

KeyAxis::KeyAxis(const octomap::OcTree& lattice, const GridSpec& spec, int axis, const char* caller)
{
  const int count = axis == 0 ? spec.nx() : axis == 1 ? spec.ny() : spec.nz();
  keys_.resize(std::size_t(std::max(count, 0)));
  for (int c = 0; c < count; ++c)
  {
    const double value = cellCenter(spec, axis == 0 ? c : 0, axis == 1 ? c : 0, axis == 2 ? c : 0)[axis];
    octomap::key_type key;
    if (!lattice.coordToKeyChecked(value, key))
    {
      std::ostringstream msg;
      msg.precision(17);
      msg << caller << ": cell centre " << "xyz"[axis] << " = " << value << " m (cell " << c
          << ") lies outside OctoMap's key range for resolution " << lattice.getResolution() << " m";
      throw GridSpecError(msg.str());
    }
    keys_[std::size_t(c)] = key;
  }
  if (keys_.empty())
    return;
  // Centres grow with the cell index, and so (floor of a product) do their keys.
  first_key_ = keys_.front();
  const int last_key = keys_.back();
  cell_begin_.resize(std::size_t(last_key - first_key_ + 2));
  int cell = 0;
  for (int key = first_key_; key <= last_key + 1; ++key)
  {
    while (cell < count && keys_[std::size_t(cell)] < key)
      ++cell;
    cell_begin_[std::size_t(key - first_key_)] = cell;
  }
  // A shared key and a skipped one can balance out, so every key is checked.
  contiguous_ = true;
  for (int c = 0; c < count; ++c)
    contiguous_ = contiguous_ && keys_[std::size_t(c)] == first_key_ + c;
}

KeyLattice::KeyLattice(const GridSpec& spec, const char* caller)
{
  const octomap::OcTree lattice(spec.grid_size);
  for (int a = 0; a < 3; ++a)
    axis[a] = KeyAxis(lattice, spec, a, caller);
  resolution = lattice.getResolution();
  occupied_log = lattice.getClampingThresMaxLog();
  free_log = lattice.getClampingThresMinLog();
}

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
  const auto forEachTile = [&](const std::function<void(TileBuilder&, int)>& body) {
    std::atomic<int> next(0);
    parallelFor(workers, workers, [&](int) {
      TileBuilder builder(tile_level);
      for (int t; (t = next++) < tiles;)
        body(builder, t);
    });
  };
  forEachTile([&](TileBuilder& builder, int t) {
    top.setChild(std::size_t(t), builder.build(plane, top.childCube(std::size_t(t)), storage.data() + tile_bytes * std::size_t(t)));
  });
  SubtreeCounts counts = top.build();
  counts.occupied_cells = plane.occupied_cells;
  if (!(counts.state & MIXED))
    return counts;
  const auto place = allocate(counts);

  // The nodes above the tiles, and where each inner tile's bytes go.
  std::vector<std::int8_t*> tile_binary(std::size_t(tiles), nullptr), tile_full(std::size_t(tiles), nullptr);
  NodeWriter out(lattice, eight_leaves, place.first, place.second);
  top.write(out, [&](std::size_t t, NodeWriter& at) {
    tile_binary[t] = at.binary();
    tile_full[t] = at.full();
    at.binary() = advanced(at.binary(), top.child(t).inner, 2);
    at.full() = advanced(at.full(), top.child(t).nodes, FULL_NODE_BYTES);
  });
  forEachTile([&](TileBuilder& builder, int t) {
    if (!(top.child(std::size_t(t)).state & MIXED))
      return;
    NodeWriter tile_out(lattice, eight_leaves, tile_binary[std::size_t(t)], tile_full[std::size_t(t)]);
    builder.write(plane, top.childCube(std::size_t(t)), storage.data() + tile_bytes * std::size_t(t), tile_out);
  });
  return counts;
}

OctomapPayload assembleOctomap(const KeyLattice& lattice, unsigned level, std::vector<CubeSubtree>& cubes, bool binary,
                               bool full, const OctomapHeadroom& headroom)
{
  std::array<int, 3> lo, hi;
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = lattice.axis[a].firstKey() >> level;
    hi[a] = lattice.axis[a].lastKey() >> level;
  }
  CubeTree top(level, TREE_DEPTH, lo, hi);
  std::vector<CubeSubtree*> subtree_of(top.childCount(), nullptr);
  for (CubeSubtree& cube : cubes)
  {
    const std::size_t index = top.childIndex(cube.cube);
    top.setChild(index, cube.counts);
    subtree_of[index] = &cube;
  }
  const SubtreeCounts counts = top.build();
  OctomapPayload payload;
  payload.resolution = lattice.resolution;
  payload.node_count = counts.nodes;
  if (binary)
    allocateStream(payload.binary, 2 * counts.inner, headroom.binary);
  if (full)
    allocateStream(payload.full, FULL_NODE_BYTES * counts.nodes, headroom.full);
  const std::vector<std::int8_t> eight_leaves = NodeWriter::eightLeaves(lattice);
  NodeWriter out(lattice, eight_leaves, binary ? payload.binary.data() : nullptr, full ? payload.full.data() : nullptr);
  top.write(out, [&](std::size_t index, NodeWriter& at) {
    CubeSubtree& subtree = *subtree_of[index];
    if (at.binary())
    {
      std::memcpy(at.binary(), subtree.binary.data(), subtree.binary.size());
      at.binary() += subtree.binary.size();
    }
    if (at.full())
    {
      std::memcpy(at.full(), subtree.full.data(), subtree.full.size());
      at.full() += subtree.full.size();
    }
    subtree.binary.reset();  // given back as soon as it is in place
    subtree.full.reset();
  });
  return payload;
}

ReleasedBytes::ReleasedBytes(std::size_t size) : size_(size)
{
  // Below this the heap serves better: a mapping costs a system call and whole pages.
  constexpr std::size_t MAPPED_MIN_BYTES = std::size_t(256) << 10;
  if (size < MAPPED_MIN_BYTES)
  {
    data_ = size ? new std::int8_t[size] : nullptr;
    return;
  }
  void* pages = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (pages == MAP_FAILED)
    throw std::bad_alloc();
  data_ = static_cast<std::int8_t*>(pages);
  mapped_ = true;
  adviseHugePages(data_, size);
}

void ReleasedBytes::reset()
{
  if (mapped_)
    munmap(data_, size_);
  else
    delete[] data_;
  data_ = nullptr;
  size_ = 0;
  mapped_ = false;
}

}  // namespace detail

namespace
{
/// Validates the grid for `caller`'s error messages.
void checkGrid(const DenseGrid& grid, const char* caller)
{
  const GridSpec& spec = grid.spec();
  spec.validate(spec.cellCount());
  if (grid.cells().size() != spec.cellCount())
    throw GridSpecError(std::string(caller) + ": the grid holds " + std::to_string(grid.cells().size()) +
                        " cells but its spec (" + spec.toString() + ") needs " + std::to_string(spec.cellCount()));
}

OctomapPayload serializeGrid(const DenseGrid& grid, bool binary, bool full, int threads, const char* caller,
                             const OctomapHeadroom& headroom = OctomapHeadroom())
{
  checkGrid(grid, caller);
  const GridSpec& spec = grid.spec();
  const detail::KeyLattice lattice(spec, caller);
  detail::CellBlock cells;
  cells.cells = grid.cells().data();
  cells.end = { spec.nx(), spec.ny(), spec.nz() };
  OctomapPayload payload;
  payload.resolution = lattice.resolution;
  const detail::SubtreeCounts root = detail::serializeCube(
      lattice, cells, detail::TREE_DEPTH, { 0, 0, 0 },
      [&](const detail::SubtreeCounts& counts) {
        if (binary)
          detail::allocateStream(payload.binary, 2 * counts.inner, headroom.binary);
        if (full)
          detail::allocateStream(payload.full, detail::FULL_NODE_BYTES * counts.nodes, headroom.full);
        return std::make_pair(binary ? payload.binary.data() : nullptr, full ? payload.full.data() : nullptr);
      },
      threads);
  payload.node_count = root.nodes;
  payload.occupied_cells = root.occupied_cells;
  return payload;
}

/// Reads a byte vector as a stream without copying it.
class VectorBuffer : public std::streambuf
{
public:
  explicit VectorBuffer(PayloadBytes& bytes)
  {
    char* begin = reinterpret_cast<char*>(bytes.data());
    setg(begin, begin, begin + bytes.size());
  }
};
}  // namespace

std::unique_ptr<octomap::OcTree> toOcTree(const DenseGrid& grid)
{
  OctomapPayload payload = serializeGrid(grid, false, true, 1, "toOcTree");
  auto tree = std::make_unique<octomap::OcTree>(grid.spec().grid_size);
  VectorBuffer buffer(payload.full);
  std::istream stream(&buffer);
  tree->readData(stream);
  if (!stream)
    throw MapBuilderError("toOcTree: OctoMap could not read the tree of " + grid.spec().toString());
  return tree;
}

OctomapPayload serializeOctomap(const DenseGrid& grid, bool binary, bool full, int threads,
                                const OctomapHeadroom& headroom)
{
  return serializeGrid(grid, binary, full, threads, "serializeOctomap", headroom);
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
