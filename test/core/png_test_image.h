#pragma once
// PNG images written byte by byte (a small encoder over zlib, independent of the FreeImage reader
// that heightmaps are read with): the heightmap tests' images and the load cache's.

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace map_builder::core::test
{
inline void appendBigEndian(std::string& out, std::uint32_t value, int bytes)
{
  for (int b = bytes - 1; b >= 0; --b)
    out += char((value >> (8 * b)) & 0xff);
}

inline std::string pngChunk(const std::string& type, const std::string& data)
{
  std::string chunk;
  appendBigEndian(chunk, std::uint32_t(data.size()), 4);
  const std::string body = type + data;
  chunk += body;
  appendBigEndian(chunk, std::uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))), 4);
  return chunk;
}

/**
 * A PNG (no gamma chunk, filter 0 on every row) of `width` x `height` pixels: colour type 0 (grey)
 * or 2 (RGB), `depth` 8 or 16 bits; `samples` are the channel values, rows top first.
 */
inline void writePng(const std::string& path, int width, int height, int depth, int color_type,
                     const std::vector<std::uint32_t>& samples)
{
  const int channels = color_type == 2 ? 3 : 1;
  ASSERT_EQ(samples.size(), std::size_t(width * height * channels));
  std::string raw;
  for (int row = 0; row < height; ++row)
  {
    raw += char(0);
    for (int s = 0; s < width * channels; ++s)
      appendBigEndian(raw, samples[std::size_t(row * width * channels + s)], depth / 8);
  }
  uLongf packed_size = compressBound(uLong(raw.size()));
  std::string packed(packed_size, '\0');
  ASSERT_EQ(compress(reinterpret_cast<Bytef*>(&packed[0]), &packed_size, reinterpret_cast<const Bytef*>(raw.data()),
                     uLong(raw.size())),
            Z_OK);
  packed.resize(packed_size);
  std::string header;
  appendBigEndian(header, std::uint32_t(width), 4);
  appendBigEndian(header, std::uint32_t(height), 4);
  header += char(depth);
  header += char(color_type);
  header += std::string(3, '\0');  // deflate, adaptive filtering, no interlace
  std::ofstream(path, std::ios::binary) << std::string("\x89PNG\r\n\x1a\n", 8) << pngChunk("IHDR", header)
                                        << pngChunk("IDAT", packed) << pngChunk("IEND", "");
}

inline void writeGrey8(const std::string& path, int side, const std::vector<std::uint32_t>& values)
{
  writePng(path, side, side, 8, 0, values);
}

}  // namespace map_builder::core::test
