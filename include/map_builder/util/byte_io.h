#pragma once

// Little-endian fields in a byte string and back, every read checked against the bytes left: the
// one reader and writer under the binary formats that hold strings and counts (a loaded model, a
// load cache entry).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace map_builder::core
{
/// Appends fields to a byte string.
class ByteWriter
{
public:
  explicit ByteWriter(std::string& out) : out_(out) {}

  void u32(std::uint32_t value);
  void u64(std::uint64_t value);
  /// The IEEE 754 bits of `value` (NaNs and signed zeros kept).
  void f64(double value);
  /// The byte count (u64), then the bytes.
  void string(const std::string& text);
  /// The count (u64), then each string.
  void strings(const std::vector<std::string>& list);
  void bytes(const void* data, std::size_t size);

private:
  std::string& out_;
};

/**
 * Reads what a ByteWriter wrote. Nothing is trusted: a field that runs past the end, or a count of
 * more items than the bytes left could hold, throws MapBuilderError "<source>: <field> needs N
 * bytes, M left" before anything is allocated.
 */
class ByteReader
{
public:
  /// `source` names the bytes in messages; it must outlive the reader.
  ByteReader(const void* data, std::size_t size, const std::string& source);

  /// Throws MapBuilderError "<source>: <what>".
  [[noreturn]] void fail(const std::string& what) const;

  std::uint32_t u32(const char* field);
  std::uint64_t u64(const char* field);
  double f64(const char* field);
  std::string string(const char* field);
  std::vector<std::string> strings(const char* field);
  /// A count (u64) of items of at least `min_item_bytes` each, refused when the bytes left cannot hold them.
  std::size_t count(const char* field, std::size_t min_item_bytes);
  /// The next `size` bytes, in place.
  const unsigned char* bytes(const char* field, std::size_t size);

  std::size_t left() const { return left_; }

private:
  void need(const char* field, std::uint64_t size) const;

  const unsigned char* at_;
  std::size_t left_;
  const std::string& source_;
};

}  // namespace map_builder::core
