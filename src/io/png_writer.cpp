// The 2D map as a PNG. Written here with zlib rather than through FreeImage (which the loaders link
// for heightmaps): map_builder_maps must need nothing beyond Eigen, OctoMap and zlib.

#include <zlib.h>

#include <algorithm>
#include <cstring>

#include "io/internal/map_files_internal.h"
#include "map_builder/io/map_files.h"
#include "map_builder/util/atomic_file.h"
#include "map_builder/util/errors.h"

namespace map_builder::core
{
namespace
{
void appendBigEndian32(std::string& out, std::uint32_t value)
{
  for (int shift = 24; shift >= 0; shift -= 8)
    out.push_back(char((value >> shift) & 0xFF));
}

void appendPngChunk(std::string& png, const char* type, const char* data, std::size_t size)
{
  appendBigEndian32(png, std::uint32_t(size));
  png.append(type, 4);
  png.append(data, size);
  uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(type), 4);
  if (size > 0)  // crc32() with a null buffer returns the initial value, not `crc`
    crc = crc32(crc, reinterpret_cast<const Bytef*>(data), uInt(size));
  appendBigEndian32(png, std::uint32_t(crc));
}
}  // namespace

void writePng(const std::string& path, const GridSpec& spec, const std::vector<std::uint8_t>& map2d)
{
  detail::checkMap2d(path, spec, map2d);
  const int width = spec.nx(), height = spec.ny();

  z_stream zs;
  std::memset(&zs, 0, sizeof(zs));
  if (deflateInit(&zs, Z_DEFAULT_COMPRESSION) != Z_OK)
    throw MapBuilderError("cannot write " + path + ": zlib deflateInit failed");
  std::string compressed;
  std::vector<unsigned char> line(std::size_t(width) + 1);
  unsigned char buffer[1 << 16];
  auto pump = [&](int flush)
  {
    int status = Z_OK;
    do
    {
      zs.next_out = buffer;
      zs.avail_out = sizeof(buffer);
      status = deflate(&zs, flush);
      if (status == Z_STREAM_ERROR)
      {
        deflateEnd(&zs);
        throw MapBuilderError("cannot write " + path + ": zlib deflate failed");
      }
      compressed.append(reinterpret_cast<const char*>(buffer), sizeof(buffer) - zs.avail_out);
    } while (zs.avail_out == 0);
    return status;
  };
  // Image rows run from the top (highest y) down, like the PGM; filter type 0 (none) per row.
  for (int row = 0; row < height; ++row)
  {
    const std::size_t j = std::size_t(height - 1 - row);
    line[0] = 0;
    for (int i = 0; i < width; ++i)
      line[std::size_t(i) + 1] = detail::mapPixel(map2d[std::size_t(i) + std::size_t(width) * j]);
    zs.next_in = line.data();
    zs.avail_in = uInt(line.size());
    pump(Z_NO_FLUSH);
  }
  const int status = pump(Z_FINISH);
  deflateEnd(&zs);
  if (status != Z_STREAM_END)
    throw MapBuilderError("cannot write " + path + ": zlib did not finish the stream");

  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string header;
  appendBigEndian32(header, std::uint32_t(width));
  appendBigEndian32(header, std::uint32_t(height));
  header += std::string("\x08\x00\x00\x00\x00", 5);  // 8-bit grayscale, deflate, filter 0, no interlace
  appendPngChunk(png, "IHDR", header.data(), header.size());
  constexpr std::size_t IDAT_SIZE = 1 << 20;
  for (std::size_t offset = 0; offset < compressed.size(); offset += IDAT_SIZE)
    appendPngChunk(png, "IDAT", compressed.data() + offset, std::min(IDAT_SIZE, compressed.size() - offset));
  appendPngChunk(png, "IEND", nullptr, 0);
  writeFileAtomically(path, png);
}

}  // namespace map_builder::core
