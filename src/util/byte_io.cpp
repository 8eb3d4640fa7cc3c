#include "map_builder/util/byte_io.h"

#include <cstring>

#include "map_builder/util/errors.h"

namespace map_builder::core
{
void ByteWriter::u32(std::uint32_t value)
{
  for (int b = 0; b < 4; ++b)
    out_.push_back(char((value >> (8 * b)) & 0xff));
}

void ByteWriter::u64(std::uint64_t value)
{
  for (int b = 0; b < 8; ++b)
    out_.push_back(char((value >> (8 * b)) & 0xff));
}

void ByteWriter::f64(double value)
{
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  u64(bits);
}

void ByteWriter::string(const std::string& text)
{
  u64(text.size());
  out_ += text;
}

void ByteWriter::strings(const std::vector<std::string>& list)
{
  u64(list.size());
  for (const std::string& text : list)
    string(text);
}

void ByteWriter::bytes(const void* data, std::size_t size)
{
  out_.append(static_cast<const char*>(data), size);
}

ByteReader::ByteReader(const void* data, std::size_t size, const std::string& source)
  : at_(static_cast<const unsigned char*>(data)), left_(size), source_(source)
{
}

void ByteReader::fail(const std::string& what) const
{
  throw MapBuilderError(source_ + ": " + what);
}

void ByteReader::need(const char* field, std::uint64_t size) const
{
  if (size > left_)
    fail(std::string(field) + " needs " + std::to_string(size) + " bytes, " + std::to_string(left_) + " left");
}

std::uint32_t ByteReader::u32(const char* field)
{
  const unsigned char* in = bytes(field, 4);
  return std::uint32_t(in[0]) | std::uint32_t(in[1]) << 8 | std::uint32_t(in[2]) << 16 | std::uint32_t(in[3]) << 24;
}

std::uint64_t ByteReader::u64(const char* field)
{
  const unsigned char* in = bytes(field, 8);
  std::uint64_t value = 0;
  for (int b = 0; b < 8; ++b)
    value |= std::uint64_t(in[b]) << (8 * b);
  return value;
}

double ByteReader::f64(const char* field)
{
  const std::uint64_t bits = u64(field);
  double value;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

std::string ByteReader::string(const char* field)
{
  const std::uint64_t size = u64(field);
  need(field, size);
  const unsigned char* in = bytes(field, std::size_t(size));
  return std::string(reinterpret_cast<const char*>(in), std::size_t(size));
}

std::vector<std::string> ByteReader::strings(const char* field)
{
  std::vector<std::string> list(count(field, 8));
  for (std::string& text : list)
    text = string(field);
  return list;
}

std::size_t ByteReader::count(const char* field, std::size_t min_item_bytes)
{
  const std::uint64_t n = u64(field);
  if (min_item_bytes > 0 && n > left_ / min_item_bytes)
    fail(std::string(field) + ": " + std::to_string(n) + " items of at least " + std::to_string(min_item_bytes) +
         " bytes each, " + std::to_string(left_) + " bytes left");
  return std::size_t(n);
}

const unsigned char* ByteReader::bytes(const char* field, std::size_t size)
{
  need(field, size);
  const unsigned char* start = at_;
  at_ += size;
  left_ -= size;
  return start;
}

}  // namespace map_builder::core
