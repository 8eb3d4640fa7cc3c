#pragma once

// The memory the serialised streams are written into (not installed): the payload's streams, sized
// once and exactly, and the tiled build's per-tile bytes, given back to the system as each is copied.

#include <cstddef>
#include <cstdint>
#include <utility>

#include "map_builder/geometry/headroom_array.h"

namespace map_builder::core
{
namespace detail
{
/// Sizes `stream` to exactly `bytes` with `headroom` free bytes in front; its bytes are then
/// written, never read first, so they are left uninitialised. @throws std::bad_alloc.
void allocateStream(PayloadBytes& stream, std::size_t bytes, std::size_t headroom);

/**
 * Bytes whose memory goes back to the system as soon as they are freed (mapped pages, not the
 * heap, above a few pages): the tiled build holds every tile's subtree until they are joined, and
 * each one freed as it is copied keeps the peak near one copy of the payloads.
 */
class ReleasedBytes
{
public:
  ReleasedBytes() = default;
  /// `size` bytes, contents unspecified. @throws std::bad_alloc.
  explicit ReleasedBytes(std::size_t size);
  ~ReleasedBytes() { reset(); }
  ReleasedBytes(ReleasedBytes&& other) noexcept { swap(other); }
  ReleasedBytes& operator=(ReleasedBytes&& other) noexcept
  {
    ReleasedBytes(std::move(other)).swap(*this);
    return *this;
  }
  ReleasedBytes(const ReleasedBytes&) = delete;
  ReleasedBytes& operator=(const ReleasedBytes&) = delete;

  std::int8_t* data() { return data_; }
  const std::int8_t* data() const { return data_; }
  std::size_t size() const { return size_; }
  void reset();

private:
  void swap(ReleasedBytes& other) noexcept
  {
    std::swap(data_, other.data_);
    std::swap(size_, other.size_);
    std::swap(mapped_, other.mapped_);
  }
  std::int8_t* data_ = nullptr;
  std::size_t size_ = 0;
  bool mapped_ = false;
};

}  // namespace detail
}  // namespace map_builder::core
