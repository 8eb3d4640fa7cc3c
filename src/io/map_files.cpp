#include "map_builder/io/map_files.h"

#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"
#include "map_builder/build/map_building.h"
#include "map_builder/octomap/octree_stream.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <functional>
#include <sstream>
#include <sys/stat.h>
#include <system_error>
#include <unistd.h>

namespace map_builder::core
{
namespace
{
std::string fileName(const std::string& path)
{
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string directoryOf(const std::string& path)
{
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
}

[[noreturn]] void fail(const std::string& path, const std::string& what, int error)
{
  throw MapBuilderError("cannot write " + path + ": " + what + ": " + std::strerror(error));
}

/// A YAML scalar for a file name: plain when that is unambiguous, else double-quoted.
std::string yamlScalar(const std::string& text)
{
  const bool plain = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' || c == '+';
  });
  if (plain && text[0] != '-')
    return text;
  std::string quoted = "\"";
  for (char c : text)
  {
    if (c == '"' || c == '\\')
      quoted += std::string("\\") + c;
    else if (static_cast<unsigned char>(c) < 0x20)
    {
      char escape[8];
      std::snprintf(escape, sizeof(escape), "\\x%02x", unsigned(static_cast<unsigned char>(c)));
      quoted += escape;
    }
    else
      quoted += c;
  }
  return quoted + "\"";
}

void checkMap2d(const std::string& path, const GridSpec& spec, const std::vector<std::uint8_t>& map2d)
{
  if (spec.nx() < 1 || spec.ny() < 1 || map2d.size() != spec.layerCellCount())
    throw MapBuilderError("cannot write " + path + ": the 2D map has " + std::to_string(map2d.size()) +
                          " cells, the grid " + std::to_string(spec.nx()) + " x " + std::to_string(spec.ny()));
}

/// The map_saver pixel of a 2D map cell.
inline std::uint8_t mapPixel(std::uint8_t cell) { return cell ? 0 : 254; }

/// Run-length pairs of the binvox data section: (value, count) with 1 <= count <= 255, into any
/// byte sink with push_back(char).
template <class Out>
class RunLengthEncoder
{
public:
  explicit RunLengthEncoder(Out& out) : out_(out) {}
  void add(std::uint8_t value, std::uint64_t count)
  {
    if (count == 0)
      return;
    if (value != value_)
      flush();
    value_ = value;
    count_ += count;
  }
  void flush()
  {
    while (count_ > 0)
    {
      const std::uint64_t run = std::min<std::uint64_t>(count_, 255);
      out_.push_back(char(value_));
      out_.push_back(char(run));
      count_ -= run;
    }
  }

private:
  Out& out_;
  std::uint8_t value_ = 0;
  std::uint64_t count_ = 0;
};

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

namespace
{
/// The open temporary file of writeFileAtomically(): writes go straight to it, nothing is held.
class FileSink
{
public:
  FileSink(int fd, const std::string& path) : fd_(fd), path_(path) {}

  void write(const void* data, std::size_t size)
  {
    const char* bytes = static_cast<const char*>(data);
    std::size_t written = 0;
    while (written < size)
    {
      const ssize_t n = ::write(fd_, bytes + written, size - written);
      if (n < 0 && errno == EINTR)
        continue;
      if (n <= 0)
        fail(path_, "write failed", n < 0 ? errno : EIO);
      written += std::size_t(n);
    }
  }
  void write(const std::string& text) { write(text.data(), text.size()); }

private:
  int fd_;
  const std::string& path_;
};

/// Bytes gathered into pieces of a fixed size before they go to a FileSink (many small writes).
class BufferedSink
{
public:
  explicit BufferedSink(FileSink& file, std::size_t capacity = std::size_t(1) << 20) : file_(file)
  {
    buffer_.reserve(capacity);
  }
  void push_back(char byte)
  {
    if (buffer_.size() == buffer_.capacity())
      flush();
    buffer_.push_back(byte);
  }
  void flush()
  {
    file_.write(buffer_.data(), buffer_.size());
    buffer_.clear();
  }

private:
  FileSink& file_;
  std::string buffer_;
};

/**
 * Writes a file to a temporary name in its directory, `produce` handing it its bytes as they are
 * made, then fsyncs it and renames it into place: a failure leaves no file of that name.
 */
void writeFileAtomically(const std::string& path, const std::function<void(FileSink&)>& produce)
{
  std::string temp = directoryOf(path) + "/." + fileName(path) + ".XXXXXX";
  const int fd = mkstemp(&temp[0]);
  if (fd < 0)
    fail(path, "cannot create a temporary file in " + directoryOf(path), errno);
  try
  {
    FileSink sink(fd, path);
    produce(sink);
  }
  catch (...)
  {
    ::close(fd);
    ::unlink(temp.c_str());
    throw;
  }
  if (::fsync(fd) != 0 || ::fchmod(fd, 0644) != 0)
  {
    const int error = errno;
    ::close(fd);
    ::unlink(temp.c_str());
    fail(path, "fsync failed", error);
  }
  if (::close(fd) != 0)
  {
    const int error = errno;
    ::unlink(temp.c_str());
    fail(path, "close failed", error);
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0)
  {
    const int error = errno;
    ::unlink(temp.c_str());
    fail(path, "rename failed", error);
  }
  // The rename is durable only once the directory entry is synced too; the file itself is
  // complete either way, so a directory that cannot be synced is no reason to fail.
  const int dir_fd = ::open(directoryOf(path).c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd >= 0)
  {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

void writeFileAtomically(const std::string& path, const std::string& bytes)
{
  writeFileAtomically(path, [&](FileSink& file) { file.write(bytes); });
}
}  // namespace

std::vector<std::string> writeMapServerFiles(const std::string& base, const GridSpec& spec,
                                             const std::vector<std::uint8_t>& map2d)
{
  const int width = spec.nx(), height = spec.ny();
  checkMap2d(base + ".pgm", spec, map2d);
  const std::string pgm_header = "P5\n# CREATOR: map_builder " + std::to_string(spec.grid_size) + " m/pix\n" +
                                 std::to_string(width) + " " + std::to_string(height) + "\n255\n";

  const std::string yaml = "image: " + yamlScalar(fileName(base) + ".pgm") +
                           "\nresolution: " + formatRoundTrip(spec.grid_size) + "\norigin: [" +
                           formatRoundTrip(spec.origin_x) + ", " + formatRoundTrip(spec.origin_y) +
                           ", 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n\n";

  writeFileAtomically(base + ".pgm", [&](FileSink& file) {
    file.write(pgm_header);
    // Image rows run from the top (highest y) down, as map_saver writes them.
    std::string line(std::size_t(width), '\0');
    for (int row = 0; row < height; ++row)
    {
      const std::size_t j = std::size_t(height - 1 - row);
      for (int i = 0; i < width; ++i)
        line[std::size_t(i)] = char(mapPixel(map2d[std::size_t(i) + std::size_t(width) * j]));
      file.write(line);
    }
  });
  writeFileAtomically(base + ".yaml", yaml);
  return { base + ".pgm", base + ".yaml" };
}

namespace
{
// The header is written here rather than by writeBinaryConst()/write(): those print to stderr
// (the core never prints) and round the resolution to 6 digits. Readers match the first line.
std::string octomapHeader(bool binary, const std::string& id, std::uint64_t size, double resolution)
{
  return std::string(binary ? "# Octomap OcTree binary file" : "# Octomap OcTree file") +
         "\n# (feel free to add / change comments, but leave the first line as it is!)\n#\nid " + id + "\nsize " +
         std::to_string(size) + "\nres " + formatRoundTrip(resolution) + "\ndata\n";
}
}  // namespace

void writeOctomapFile(const std::string& path, const octomap::OcTree& tree, bool binary)
{
  std::ostringstream stream;
  stream << octomapHeader(binary, tree.getTreeType(), tree.size(), tree.getResolution());
  if (binary)
    tree.writeBinaryData(stream);
  else
    tree.writeData(stream);
  if (!stream)
    throw MapBuilderError("cannot write " + path + ": OctoMap failed to serialise the tree");
  writeFileAtomically(path, stream.str());
}

namespace
{
/// A payload of a tree of payload.node_count nodes: it always has its root, 2 bytes of binary data
/// per inner node, 5 bytes of full data per node. A full file is written from the binary data when
/// the full data was not made.
void checkOctomapPayload(const std::string& path, const OctomapPayload& payload, bool binary)
{
  if (!binary && payload.full.empty() && !payload.binary.empty())
    binary = true;
  const PayloadBytes& data = binary ? payload.binary : payload.full;
  const bool consistent = payload.node_count > 0 && payload.resolution > 0.0 &&
                          (binary ? !data.empty() && data.size() % 2 == 0 && data.size() / 2 < payload.node_count
                                  : data.size() == (sizeof(float) + 1) * payload.node_count);
  if (!consistent)
    throw MapBuilderError("cannot write " + path + ": the OctoMap payload holds " + std::to_string(data.size()) +
                          " bytes of " + (binary ? "binary" : "full") + " data for " +
                          std::to_string(payload.node_count) + " nodes");
}
}  // namespace

void writeOctomapFile(const std::string& path, const OctomapPayload& payload, bool binary)
{
  checkOctomapPayload(path, payload, binary);
  writeFileAtomically(path, [&](FileSink& file) {
    file.write(octomapHeader(binary, OCTOMAP_TREE_ID, payload.node_count, payload.resolution));
    const PayloadBytes& data = binary ? payload.binary : payload.full;
    if (binary || !data.empty())
      file.write(data.data(), data.size());
    else
      expandFullStream(payload, [&](const std::int8_t* piece, std::size_t size) { file.write(piece, size); });
  });
}

int binvoxDimension(const GridSpec& spec) { return std::max({ spec.nx(), spec.ny(), spec.nz() }); }

void writeBinvox(const std::string& path, const DenseGrid& grid)
{
  const GridSpec& spec = grid.spec();
  const int nx = spec.nx(), ny = spec.ny(), nz = spec.nz();
  const int dim = binvoxDimension(spec);
  if (nx < 1 || ny < 1 || nz < 1 || grid.cells().size() != spec.cellCount())
    throw MapBuilderError("cannot write " + path + ": the grid " + spec.toString() + " has " +
                          std::to_string(grid.cells().size()) + " cells");
  if (dim > MAX_BINVOX_DIM)
    throw MapBuilderError("cannot write " + path + ": binvox grids are cubic and the " + std::to_string(nx) + " x " +
                          std::to_string(ny) + " x " + std::to_string(nz) + " grid would need " +
                          std::to_string(dim) + "^3 voxels, more than the limit of " +
                          std::to_string(MAX_BINVOX_DIM) + "^3");
  const Eigen::Vector3d min = gridMin(spec);
  const std::string header = "#binvox 1\ndim " + std::to_string(dim) + " " + std::to_string(dim) + " " +
                             std::to_string(dim) + "\ntranslate " + formatRoundTrip(min.x()) + " " +
                             formatRoundTrip(min.y()) + " " + formatRoundTrip(min.z()) + "\nscale " +
                             formatRoundTrip(double(dim) * spec.grid_size) + "\ndata\n";
  writeFileAtomically(path, [&](FileSink& file) {
    file.write(header);
    BufferedSink out(file);
    RunLengthEncoder<BufferedSink> encoder(out);
    const std::uint64_t d = std::uint64_t(dim);
    // binvox runs y fastest, then z, then x, across the grid's x-fastest rows: gather a block of
    // x columns in binvox order first so the grid is read sequentially, not with stride NX.
    constexpr int BLOCK = 64;
    std::vector<std::uint8_t> block;
    const std::uint8_t* cells = grid.cells().data();
    for (int x0 = 0; x0 < nx; x0 += BLOCK)
    {
      const int width = std::min(BLOCK, nx - x0);
      block.resize(std::size_t(width) * std::size_t(ny) * std::size_t(nz));
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
        {
          const std::uint8_t* row = cells + cellIndex(spec, x0, j, k);
          for (int b = 0; b < width; ++b)
            block[(std::size_t(b) * std::size_t(nz) + std::size_t(k)) * std::size_t(ny) + std::size_t(j)] = row[b];
        }
      for (int b = 0; b < width; ++b)
      {
        for (int k = 0; k < nz; ++k)
        {
          const std::uint8_t* column =
              block.data() + (std::size_t(b) * std::size_t(nz) + std::size_t(k)) * std::size_t(ny);
          for (int j = 0; j < ny; ++j)
            encoder.add(column[j] ? 1 : 0, 1);
          encoder.add(0, d - std::uint64_t(ny));
        }
        encoder.add(0, (d - std::uint64_t(nz)) * d);
      }
    }
    encoder.add(0, (d - std::uint64_t(nx)) * d * d);
    encoder.flush();
    out.flush();
  });
}

void writePng(const std::string& path, const GridSpec& spec, const std::vector<std::uint8_t>& map2d)
{
  checkMap2d(path, spec, map2d);
  const int width = spec.nx(), height = spec.ny();

  z_stream zs;
  std::memset(&zs, 0, sizeof(zs));
  if (deflateInit(&zs, Z_DEFAULT_COMPRESSION) != Z_OK)
    throw MapBuilderError("cannot write " + path + ": zlib deflateInit failed");
  std::string compressed;
  std::vector<unsigned char> line(std::size_t(width) + 1);
  unsigned char buffer[1 << 16];
  auto pump = [&](int flush) {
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
      line[std::size_t(i) + 1] = mapPixel(map2d[std::size_t(i) + std::size_t(width) * j]);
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

void validateMapBasename(const std::string& basename)
{
  std::string reason;
  if (basename.empty())
    reason = "must not be empty";
  else if (basename == "." || basename == "..")
    reason = "must not be \".\" or \"..\"";
  else if (basename.find('/') != std::string::npos)
    reason = "must not contain '/'";
  else if (std::any_of(basename.begin(), basename.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20; }))
    reason = "must not contain NUL or other control characters";
  if (!reason.empty())
  {
    std::string shown;
    for (char c : basename)
      shown += static_cast<unsigned char>(c) < 0x20 ? '?' : c;
    throw MapBuilderError("invalid map file basename \"" + shown + "\": " + reason);
  }
}

namespace
{
/// writeAllMapFiles(); with `release` (the maps themselves), each map is freed once its files are written.
std::vector<std::string> writeMapFiles(const std::string& directory, const std::string& basename, const BuiltMaps& maps,
                                       BuiltMaps* release)
{
  validateMapBasename(basename);
  if (directory.empty())
    throw MapBuilderError("invalid output directory \"\": must not be empty");
  // A grid built in tiles has no dense grid, and so no .binvox.
  const GridSpec spec = maps.gridSpec();
  if (spec.cellCount() == 0 || (!maps.tiled && maps.grid.cells().size() != spec.cellCount()))
    throw MapBuilderError("cannot write the " + basename + " map files: the 3D grid has " +
                          std::to_string(maps.grid.cells().size()) + " cells, its spec " +
                          std::to_string(spec.cellCount()));
  checkMap2d(basename + ".pgm", spec, maps.map2d);
  checkOctomapPayload(basename + ".bt", maps.octomap, true);
  checkOctomapPayload(basename + ".ot", maps.octomap, false);
  if (maps.octomap.resolution != spec.grid_size)
    throw MapBuilderError("cannot write " + basename + ".bt: the OctoMap's resolution " +
                          formatRoundTrip(maps.octomap.resolution) + " differs from the grid's " +
                          formatRoundTrip(spec.grid_size));

  std::error_code error;
  std::filesystem::create_directories(directory, error);
  if (error)
    throw MapBuilderError("cannot create output directory " + directory + ": " + error.message());
  if (!std::filesystem::is_directory(directory, error))
    throw MapBuilderError("output directory " + directory + " is not a directory");

  // All files are written into a hidden staging folder beside their final place, then renamed
  // into place only when every one is complete: a failure (a full disk, a file-size limit) leaves
  // the directory as it was, including any earlier files of the same name.
  const std::string folder = directory.back() == '/' ? directory : directory + "/";
  std::string staging = folder + "." + basename + ".XXXXXX";
  if (!mkdtemp(&staging[0]))
    throw MapBuilderError("cannot write the " + basename + " map files in " + directory + ": " +
                          std::strerror(errno));
  const std::string base = staging + "/" + basename;
  // Listed in this order; written so that the largest map, the grid, can go first.
  std::vector<std::string> names = { basename + ".pgm", basename + ".yaml", basename + ".bt", basename + ".ot" };
  const bool binvox = !maps.tiled && binvoxDimension(spec) <= MAX_BINVOX_DIM;
  if (binvox)
    names.push_back(basename + ".binvox");
  names.push_back(basename + ".png");
  try
  {
    writeMapServerFiles(base, spec, maps.map2d);
    writePng(base + ".png", spec, maps.map2d);
    if (binvox)
      writeBinvox(base + ".binvox", maps.grid);
    if (release)
      release->grid = DenseGrid();
    writeOctomapFile(base + ".ot", maps.octomap, false);
    if (release)
      release->octomap.full.clear();
    writeOctomapFile(base + ".bt", maps.octomap, true);
  }
  catch (...)
  {
    std::filesystem::remove_all(staging, error);
    throw;
  }
  std::vector<std::string> written;
  for (const std::string& name : names)
  {
    if (std::rename((staging + "/" + name).c_str(), (folder + name).c_str()) != 0)
    {
      const int rename_error = errno;
      std::filesystem::remove_all(staging, error);
      throw MapBuilderError("cannot move " + name + " into " + directory + ": " + std::strerror(rename_error));
    }
    written.push_back(folder + name);
  }
  std::filesystem::remove(staging, error);
  if (release)
    *release = BuiltMaps();
  return written;
}
}  // namespace

std::vector<std::string> writeAllMapFiles(const std::string& directory, const std::string& basename,
                                          const BuiltMaps& maps)
{
  return writeMapFiles(directory, basename, maps, nullptr);
}

std::vector<std::string> writeAllMapFiles(const std::string& directory, const std::string& basename, BuiltMaps&& maps)
{
  return writeMapFiles(directory, basename, maps, &maps);
}

}  // namespace map_builder::core