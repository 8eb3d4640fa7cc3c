#include "reference_check.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <memory>
#include <random>
#include <sstream>
#include <thread>
#include <utility>

#include "map_builder/octomap/octree_stream.h"
#include "map_builder/reference/fcl_voxelizer.h"

namespace map_builder::bench
{
namespace mb = map_builder::core;

namespace
{
struct CellIndex
{
  int i, j, k;
};

CellIndex splitIndex(const mb::GridSpec& spec, std::uint64_t index)
{
  const std::uint64_t nx = std::uint64_t(spec.nx()), nxy = nx * std::uint64_t(spec.ny());
  return { int(index % nx), int((index % nxy) / nx), int(index / nxy) };
}

/// Whether the closed cell box grown by `margin` on every side (shrunk when negative) meets the mesh.
bool boxMeetsMesh(const mb::TriangleMesh& mesh, const mb::GridSpec& spec, const CellIndex& c, double margin)
{
  const Eigen::Vector3d lo(mb::cellLowerX(spec, c.i), mb::cellLowerY(spec, c.j), mb::cellLowerZ(spec, c.k));
  const Eigen::Vector3d hi(mb::cellLowerX(spec, c.i + 1), mb::cellLowerY(spec, c.j + 1), mb::cellLowerZ(spec, c.k + 1));
  const Eigen::Vector3d pad = Eigen::Vector3d::Constant(margin);
  for (const mb::Triangle& triangle : mesh.triangles)
  {
    if (mb::triangleIntersectsBox(triangle, lo - pad, hi + pad))
    {
      return true;
    }
  }
  return false;
}

/// Interleaves the bits of a key as the tree's depth-first walk orders its leaves: per level, x in
/// the lowest bit, then y, then z (OctoMap's child index), the root's level highest.
std::uint64_t treeOrder(unsigned x, unsigned y, unsigned z)
{
  std::uint64_t code = 0;
  for (unsigned bit = 0; bit < 16; ++bit)
  {
    code |= std::uint64_t((x >> bit) & 1) << (3 * bit) | std::uint64_t((y >> bit) & 1) << (3 * bit + 1) |
            std::uint64_t((z >> bit) & 1) << (3 * bit + 2);
  }
  return code;
}

/// Reads the OctoMap's leaves for the cells of `order` (sorted by treeOrder()), in one pass.
struct SampleWalker
{
  const std::vector<std::pair<std::uint64_t, std::size_t>>& order;
  std::vector<std::int8_t> values;
  std::size_t next = 0;
  void inner(unsigned, int, int, int, std::uint16_t) {}
  static constexpr bool VISITS_LEAVES = true;
  bool descend(unsigned) const { return true; }
  void innerDone(unsigned, int, int, int, bool) {}
  void leaf(unsigned level, int x, int y, int z, bool occupied)
  {
    const std::uint64_t first = treeOrder(unsigned(x) << level, unsigned(y) << level, unsigned(z) << level);
    const std::uint64_t end = first + (std::uint64_t(1) << (3 * level));
    while (next < order.size() && order[next].first < first)
    {
      ++next;  // in unknown space: stays -1
    }
    for (; next < order.size() && order[next].first < end; ++next)
    {
      values[order[next].second] = occupied ? 1 : 0;
    }
  }
};
}  // namespace

void countMismatch(bool fast, bool reference, std::uint64_t index, CaseResult& result)
{
  if (fast == reference)
  {
    return;
  }
  (fast ? result.fast_only : result.reference_only) += 1;
  if (result.mismatch_cells.size() < MAX_LISTED_MISMATCHES)
  {
    result.mismatch_cells.push_back(index);
  }
}

void compareFull(const mb::DenseGrid& fast, const mb::DenseGrid& reference, CaseResult& result)
{
  const mb::CellArray& a = fast.cells();
  const mb::CellArray& b = reference.cells();
  result.compared = std::min(a.size(), b.size());
  for (std::size_t n = 0; n < result.compared; ++n)
  {
    countMismatch(a[n] != 0, b[n] != 0, n, result);
  }
}

void classifyMismatches(const mb::TriangleMesh& mesh, const mb::GridSpec& spec, CaseResult& result)
{
  for (std::size_t n = 0; n < result.mismatch_cells.size(); ++n)
  {
    const CellIndex c = splitIndex(spec, result.mismatch_cells[n]);
    const bool fast = boxMeetsMesh(mesh, spec, c, 0.0);
    const bool near =
        fast ? !boxMeetsMesh(mesh, spec, c, -FCL_TOLERANCE_M) : boxMeetsMesh(mesh, spec, c, FCL_TOLERANCE_M);
    result.near_touching += near;
    if (n < MAX_NOTED_MISMATCHES)
    {
      std::ostringstream note;
      note << "mismatch at cell (" << c.i << ", " << c.j << ", " << c.k << "): fast " << (fast ? 1 : 0)
           << ", reference " << (fast ? 0 : 1) << (near ? ", within 1e-6 m of touching" : ", NOT near touching");
      result.notes.push_back(note.str());
    }
  }
}

std::vector<std::uint64_t> sampleCells(const mb::GridSpec& spec, std::size_t count)
{
  const std::uint64_t cells = spec.cellCount();
  std::vector<std::uint64_t> sample;
  if (cells <= count)
  {
    for (std::uint64_t n = 0; n < cells; ++n)
    {
      sample.push_back(n);
    }
    return sample;
  }
  std::mt19937_64 random(20240501u);
  std::uniform_int_distribution<std::uint64_t> pick(0, cells - 1);
  sample.reserve(count + count / 8);
  while (sample.size() < count)
  {
    for (std::size_t n = sample.size(); n < count; ++n)
    {
      sample.push_back(pick(random));
    }
    std::sort(sample.begin(), sample.end());
    sample.erase(std::unique(sample.begin(), sample.end()), sample.end());
  }
  return sample;
}

std::vector<std::uint8_t> probeReference(const MeasureSettings& settings, const mb::TriangleMesh& mesh,
                                         const mb::GridSpec& spec, const std::vector<std::uint64_t>& sample,
                                         CaseResult& result)
{
  const Clock::time_point build_start = Clock::now();
  std::vector<std::unique_ptr<mb::ReferenceVoxelizer::CellProbe>> probes;
  probes.push_back(std::make_unique<mb::ReferenceVoxelizer::CellProbe>(mesh));
  result.reference_build_s = secondsSince(build_start);
  const int threads = settings.resolved_threads;
  while (int(probes.size()) < threads)
  {
    probes.push_back(std::make_unique<mb::ReferenceVoxelizer::CellProbe>(mesh));
  }

  std::vector<std::uint8_t> decided(sample.size(), 0);
  auto probeRange = [&](int t)
  {
    for (std::size_t n = std::size_t(t); n < sample.size(); n += std::size_t(threads))
    {
      const CellIndex c = splitIndex(spec, sample[n]);
      decided[n] = probes[t]->occupied(spec, c.i, c.j, c.k) ? 1 : 0;
    }
  };
  result.reference = timeRuns(settings.runs,
                              [&]()
                              {
                                std::vector<std::thread> workers;
                                for (int t = 1; t < threads; ++t)
                                {
                                  workers.emplace_back(probeRange, t);
                                }
                                probeRange(0);
                                for (std::thread& worker : workers)
                                {
                                  worker.join();
                                }
                              });
  result.reference_sampled = true;
  result.reference_s =
      result.reference_build_s + result.reference.median() * double(spec.cellCount()) / double(sample.size());
  return decided;
}

std::vector<std::int8_t> octomapAtCells(const mb::OctomapPayload& payload, const mb::GridSpec& spec,
                                        const std::vector<std::uint64_t>& sample)
{
  const octomap::OcTree lattice(spec.grid_size);
  std::vector<std::pair<std::uint64_t, std::size_t>> order(sample.size());
  for (std::size_t n = 0; n < sample.size(); ++n)
  {
    const CellIndex c = splitIndex(spec, sample[n]);
    const Eigen::Vector3d centre = mb::cellCenter(spec, c.i, c.j, c.k);
    const octomap::OcTreeKey key = lattice.coordToKey(centre.x(), centre.y(), centre.z());
    order[n] = { treeOrder(key[0], key[1], key[2]), n };
  }
  std::sort(order.begin(), order.end());
  SampleWalker walker{ order, std::vector<std::int8_t>(sample.size(), -1) };
  mb::walkBinaryStream(payload.binary, walker);
  return std::move(walker.values);
}

std::size_t countDifferences(const mb::DenseGrid& a, const mb::DenseGrid& b)
{
  if (a.cells().size() != b.cells().size())
  {
    return std::max(a.cells().size(), b.cells().size());
  }
  std::size_t differences = 0;
  for (std::size_t n = 0; n < a.cells().size(); ++n)
  {
    differences += (a.cells()[n] != 0) != (b.cells()[n] != 0);
  }
  return differences;
}

}  // namespace map_builder::bench
