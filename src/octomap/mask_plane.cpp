// The mask kernels: a key box's cells read once, row by row, into one occupancy bit mask per 2^3 key
// block (level 1 of the tree, the mask plane). Every grid cell passes through here once, so this is
// where a serialisation spends most of its time reading: the row copies, ORs and byte-shuffle gathers
// move 16 bytes at a time, and the occupied cells are counted while a row is in cache.
//
// A key row (one y and one z key) is the OR of the cell rows of its keys. Off the half-cell shift
// (see isLatticeAligned()) cell i of a row has key i + const and a row is copied; at it, two cells
// can share a key and the next key stays empty, and the x keys are gathered from their cells, with
// SSSE3 byte shuffles where the CPU has them.

#include "octomap/internal/mask_plane.h"

#include "map_builder/util/parallel_for.h"
#include "octomap/internal/node_states.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) || defined(__i386__)
#include <tmmintrin.h>
#define MAP_BUILDER_SSSE3_GATHER 1
#endif

#include <cstdint>
#include <cstring>
#include <vector>

namespace map_builder::core
{
namespace detail
{
namespace
{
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
    const __m128i first_high =
        _mm_shuffle_epi8(high, _mm_loadu_si128(reinterpret_cast<const __m128i*>(group.first_high)));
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
bool canGather()
{
  return false;
}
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

}  // namespace

// Each key row (one y and one z key) is the OR of the cell rows of its keys, with the x keys
// gathered from their cells, in a zero-padded buffer starting at an even key.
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
  const std::vector<GatherGroup> groups = !x_axis.contiguous() && canGather()
                                              ? gatherGroupsFor(x_axis, key_lo[0], keys, first_cell, cell_count)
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
  parallelFor(plane.n[2], box_cells >= PARALLEL_MIN_CELLS ? threads : 1,
              [&](int slab)
              {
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
                            const std::uint8_t value =
                                std::uint8_t((count > 0 ? src[first] : 0) | (count > 1 ? src[first + 1] : 0));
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

}  // namespace detail
}  // namespace map_builder::core
