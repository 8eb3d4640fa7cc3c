#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <utility>
#include <vector>

namespace map_builder::core
{
/**
 * A fixed array of bytes (1-byte T) in one allocation that can keep `headroom()` free bytes in
 * front of its elements. A caller that knows the header its consumer wants before the data (the
 * grid_3d and OctoMap messages: a length, a std_msgs/Header and a few fields) asks for that much
 * headroom, writes the header there once (takeHeadroom()) and hands the whole allocation on
 * (allocation()) instead of copying the elements behind a header elsewhere.
 *
 * A value type like std::vector: copies are deep (fresh allocation, same headroom, headroom not
 * taken), moves leave the source empty. Elements start zero (unless made UNINITIALIZED): the
 * memory comes from calloc(), which maps large arrays as fresh zero pages without writing them, so
 * only the pages that get written become resident.
 */
/// Selects HeadroomArray's constructor whose elements start unspecified, for an array its maker
/// writes whole (calloc would zero resident heap pages only to have them overwritten).
struct UninitializedTag
{
};
constexpr UninitializedTag UNINITIALIZED{};

template <typename T>
class HeadroomArray
{
  static_assert(sizeof(T) == 1, "HeadroomArray holds bytes");

public:
  using value_type = T;
  using size_type = std::size_t;
  using iterator = T*;
  using const_iterator = const T*;
  using reference = T&;
  using const_reference = const T&;

  HeadroomArray() = default;
  /// `size` zero elements after `headroom` free bytes. @throws std::bad_alloc.
  explicit HeadroomArray(std::size_t size, std::size_t headroom = 0) { allocate(size, headroom, true); }
  /// `size` elements of unspecified value after `headroom` free bytes. @throws std::bad_alloc.
  HeadroomArray(std::size_t size, std::size_t headroom, UninitializedTag) { allocate(size, headroom, false); }
  HeadroomArray(const HeadroomArray& other) { copyFrom(other.data(), other.size(), other.headroom_); }
  HeadroomArray(HeadroomArray&& other) noexcept { swap(other); }
  HeadroomArray& operator=(const HeadroomArray& other)
  {
    if (this != &other)
    {
      HeadroomArray copy(other);
      swap(copy);
    }
    return *this;
  }
  HeadroomArray& operator=(HeadroomArray&& other) noexcept
  {
    HeadroomArray moved(std::move(other));
    swap(moved);
    return *this;
  }
  /// A copy of `values`, without headroom.
  explicit HeadroomArray(const std::vector<T>& values) { copyFrom(values.data(), values.size(), 0); }

  void swap(HeadroomArray& other) noexcept
  {
    std::swap(block_, other.block_);
    std::swap(data_, other.data_);
    std::swap(size_, other.size_);
    std::swap(headroom_, other.headroom_);
  }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  T* data() { return data_; }
  const T* data() const { return data_; }
  T* begin() { return data_; }
  T* end() { return data_ + size_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }
  T& operator[](std::size_t n) { return data_[n]; }
  const T& operator[](std::size_t n) const { return data_[n]; }
  T& back() { return data_[size_ - 1]; }
  const T& back() const { return data_[size_ - 1]; }

  /// Drops the last element (the allocation stays).
  void pop_back() { --size_; }
  /// Releases everything (headroom included).
  void clear() { *this = HeadroomArray(); }
  /// `size` elements of `value`, keeping the headroom; a new allocation.
  void assign(std::size_t size, T value)
  {
    HeadroomArray fresh(size, headroom_);
    if (value != T(0))
      std::memset(fresh.data_, int(static_cast<unsigned char>(value)), size);
    swap(fresh);
  }
  /// `size` elements, the first ones kept, new ones zero, keeping the headroom; a new allocation.
  void resize(std::size_t size)
  {
    HeadroomArray fresh(size, headroom_);
    if (size_ && size)
      std::memcpy(fresh.data_, data_, size < size_ ? size : size_);
    swap(fresh);
  }

  /// A std::vector copy of the elements.
  operator std::vector<T>() const { return std::vector<T>(begin(), end()); }

  /// The free bytes in front of data().
  std::size_t headroom() const { return headroom_; }
  /**
   * The headroom() bytes just in front of data(), for the first caller only: later calls, and
   * arrays without headroom, get nullptr (the first caller's header stays as it wrote it). The
   * headroom is not part of the array's value, so a caller holding the array const may write it;
   * the elements must not change once the allocation is handed on.
   */
  std::uint8_t* takeHeadroom() const
  {
    if (!block_ || headroom_ == 0 || block_->taken.exchange(true))
      return nullptr;
    return block_->bytes;
  }
  /// Owns the allocation (headroom and elements) for as long as any copy of it lives.
  std::shared_ptr<const void> allocation() const { return block_; }

private:
  struct Block
  {
    std::uint8_t* bytes = nullptr;
    std::atomic<bool> taken{ false };
    ~Block() { std::free(bytes); }
  };

  void allocate(std::size_t size, std::size_t headroom, bool zero)
  {
    if (size == 0 && headroom == 0)
      return;
    auto block = std::make_shared<Block>();
    block->bytes = static_cast<std::uint8_t*>(zero ? std::calloc(headroom + size, 1) : std::malloc(headroom + size));
    if (!block->bytes)
      throw std::bad_alloc();
    block_ = std::move(block);
    data_ = reinterpret_cast<T*>(block_->bytes + headroom);
    size_ = size;
    headroom_ = headroom;
  }
  void copyFrom(const T* values, std::size_t size, std::size_t headroom)
  {
    allocate(size, headroom, false);
    if (size)
      std::memcpy(data_, values, size);
  }

  std::shared_ptr<Block> block_;
  T* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t headroom_ = 0;
};

template <typename T>
bool operator==(const HeadroomArray<T>& a, const HeadroomArray<T>& b)
{
  return a.size() == b.size() && (a.size() == 0 || std::memcmp(a.data(), b.data(), a.size()) == 0);
}
template <typename T>
bool operator==(const HeadroomArray<T>& a, const std::vector<T>& b)
{
  return a.size() == b.size() && (a.size() == 0 || std::memcmp(a.data(), b.data(), a.size()) == 0);
}
template <typename T>
bool operator==(const std::vector<T>& a, const HeadroomArray<T>& b)
{
  return b == a;
}
template <typename T>
bool operator!=(const HeadroomArray<T>& a, const HeadroomArray<T>& b)
{
  return !(a == b);
}
template <typename T>
bool operator!=(const HeadroomArray<T>& a, const std::vector<T>& b)
{
  return !(a == b);
}
template <typename T>
bool operator!=(const std::vector<T>& a, const HeadroomArray<T>& b)
{
  return !(b == a);
}

/// The dense grid's cells (DenseGrid::cells()).
using CellArray = HeadroomArray<std::uint8_t>;
/// An OctoMap stream (OctomapPayload), int8 as octomap_msgs/Octomap.data holds it.
using PayloadBytes = HeadroomArray<std::int8_t>;

}  // namespace map_builder::core
