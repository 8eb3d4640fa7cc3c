#include "map_builder/octomap/octree_stream.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "octomap/internal/node_writer.h"
#include "octomap/internal/octomap_blocks.h"

namespace map_builder::core
{
namespace
{
/// First pass: whether each inner node (numbered in stream order) has an occupied leaf below it.
/// The full stream gives an inner node's value before its children, the binary stream after them.
class InnerOccupancy
{
public:
  explicit InnerOccupancy(std::size_t inner_nodes) : bits_((inner_nodes + 63) / 64, 0) {}

  void inner(unsigned level, int, int, int, std::uint16_t) { open_[level] = next_++; }
  void leaf(unsigned, int, int, int, bool) {}
  static constexpr bool VISITS_LEAVES = true;
  bool descend(unsigned) const { return true; }
  void innerDone(unsigned level, int, int, int, bool occupied)
  {
    if (occupied)
      bits_[open_[level] / 64] |= std::uint64_t(1) << (open_[level] % 64);
  }
  bool occupied(std::uint64_t n) const { return (bits_[n / 64] >> (n % 64)) & 1; }

private:
  std::vector<std::uint64_t> bits_;
  std::uint64_t open_[OCTREE_ROOT_LEVEL + 1] = {};
  std::uint64_t next_ = 0;
};

/// Second pass: the 5-byte records, in pieces.
class FullStreamWriter
{
public:
  FullStreamWriter(const InnerOccupancy& occupancy, float occupied_log, float free_log, const StreamSink& sink,
                   std::size_t chunk_bytes)
    : occupancy_(occupancy), sink_(sink)
  {
    std::memcpy(occupied_, &occupied_log, sizeof(float));
    std::memcpy(free_, &free_log, sizeof(float));
    buffer_.resize(std::max(detail::FULL_NODE_BYTES, chunk_bytes - chunk_bytes % detail::FULL_NODE_BYTES));
  }

  void inner(unsigned, int, int, int, std::uint16_t codes)
  {
    std::uint8_t mask = 0;
    for (unsigned c = 0; c < 8; ++c)
      mask |= std::uint8_t(childCode(codes, c) != ChildCode::UNKNOWN) << c;
    record(occupancy_.occupied(next_inner_++), mask);
  }
  void leaf(unsigned, int, int, int, bool occupied) { record(occupied, 0); }
  static constexpr bool VISITS_LEAVES = true;
  bool descend(unsigned) const { return true; }
  void innerDone(unsigned, int, int, int, bool) {}

  std::uint64_t finish()
  {
    flush();
    return written_;
  }

private:
  void record(bool occupied, std::uint8_t mask)
  {
    if (used_ == buffer_.size())
      flush();
    detail::writeFullRecord(buffer_.data() + used_, occupied ? occupied_ : free_, mask);
    used_ += detail::FULL_NODE_BYTES;
  }
  void flush()
  {
    if (used_)
      sink_(buffer_.data(), used_);
    written_ += used_;
    used_ = 0;
  }

  const InnerOccupancy& occupancy_;
  const StreamSink& sink_;
  std::int8_t occupied_[sizeof(float)];
  std::int8_t free_[sizeof(float)];
  std::vector<std::int8_t> buffer_;
  std::size_t used_ = 0;
  std::uint64_t written_ = 0;
  std::uint64_t next_inner_ = 0;
};
}  // namespace

std::uint64_t expandFullStream(const OctomapPayload& payload, const StreamSink& sink, std::size_t chunk_bytes)
{
  if (payload.binary.empty() || payload.binary.size() % 2 != 0)
    throw MapBuilderError("OctoMap binary stream of " + std::to_string(payload.binary.size()) +
                          " bytes: not two bytes per inner node");
  InnerOccupancy occupancy(payload.binary.size() / 2);
  const std::uint64_t nodes = walkBinaryStream(payload.binary, occupancy);
  if (nodes != payload.node_count)
    throw MapBuilderError("OctoMap binary stream: it holds " + std::to_string(nodes) + " nodes, the payload says " +
                          std::to_string(payload.node_count));
  // The values toOcTree() and serializeOctomap() give their leaves.
  const octomap::OcTree lattice(payload.resolution);
  FullStreamWriter writer(occupancy, lattice.getClampingThresMaxLog(), lattice.getClampingThresMinLog(), sink,
                          chunk_bytes);
  walkBinaryStream(payload.binary, writer);
  return writer.finish();
}

}  // namespace map_builder::core
