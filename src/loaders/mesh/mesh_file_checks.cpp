// Declared sizes of PLY, binary STL and GLB files against the bytes the file holds
// (mesh_file_checks.h gives the rules), read through a read-only mapping of the file so that a
// large mesh is not copied for it.

#include "loaders/mesh/internal/mesh_file_checks.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "loaders/internal/loaders_internal.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
/// A file mapped read-only for the life of the object (empty when it cannot be mapped).
class MappedFile
{
public:
  explicit MappedFile(const std::string& path)
  {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0)
      return;
    struct stat st
    {
    };
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0)
    {
      void* mapped = ::mmap(nullptr, std::size_t(st.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
      if (mapped != MAP_FAILED)
      {
        data_ = static_cast<const char*>(mapped);
        size_ = std::size_t(st.st_size);
      }
    }
    ::close(fd);
  }
  ~MappedFile()
  {
    if (data_ != nullptr)
      ::munmap(const_cast<char*>(data_), size_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  const char* data() const { return data_; }
  std::size_t size() const { return size_; }

private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
};

/// A name from the file as a message shows it: quoted, cut after 80 characters.
std::string shown(const std::string& name)
{
  return quoted(name.size() > 80 ? name.substr(0, 80) + "..." : name);
}

std::string bytes(std::uint64_t n)
{
  return std::to_string(n) + (n == 1 ? " byte" : " bytes");
}

/// a * b, saturated at the largest uint64.
std::uint64_t times(std::uint64_t a, std::uint64_t b)
{
  return b != 0 && a > std::numeric_limits<std::uint64_t>::max() / b ? std::numeric_limits<std::uint64_t>::max()
                                                                     : a * b;
}

std::uint64_t plus(std::uint64_t a, std::uint64_t b)
{
  return a > std::numeric_limits<std::uint64_t>::max() - b ? std::numeric_limits<std::uint64_t>::max() : a + b;
}

std::uint32_t littleEndian32(const char* p)
{
  const auto* u = reinterpret_cast<const unsigned char*>(p);
  return std::uint32_t(u[0]) | std::uint32_t(u[1]) << 8 | std::uint32_t(u[2]) << 16 | std::uint32_t(u[3]) << 24;
}

// ---------------------------------------------------------------------------------------------
// PLY

/// A PLY scalar type as assimp's PLY::Property::ParseDataType() names them; 0 for an unknown one.
int plyTypeSize(const std::string& type)
{
  if (type == "char" || type == "int8" || type == "uchar" || type == "uint8")
    return 1;
  if (type == "short" || type == "int16" || type == "ushort" || type == "uint16")
    return 2;
  if (type == "int" || type == "int32" || type == "uint" || type == "uint32" || type == "float" || type == "float32")
    return 4;
  if (type == "double" || type == "double64" || type == "float64")
    return 8;
  return 0;
}

bool plyTypeSigned(const std::string& type)
{
  return type == "char" || type == "int8" || type == "short" || type == "int16" || type == "int" || type == "int32";
}

bool plyTypeFloat(const std::string& type)
{
  return type == "float" || type == "float32" || type == "double" || type == "double64" || type == "float64";
}

struct PlyProperty
{
  std::string name;
  bool list = false;
  std::string count_type, type;  ///< count_type only for a list
};

struct PlyElement
{
  std::string name;
  std::uint64_t count = 0;
  std::size_t line = 0;
  std::vector<PlyProperty> properties;
};

std::vector<std::string> splitBlanks(const char* begin, const char* end)
{
  std::vector<std::string> tokens;
  const char* p = begin;
  while (p < end)
  {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r'))
      ++p;
    const char* start = p;
    while (p < end && *p != ' ' && *p != '\t' && *p != '\r')
      ++p;
    if (p > start)
      tokens.emplace_back(start, p);
  }
  return tokens;
}

/// The leading digits of `text` as assimp's strtoul10() reads an element count, saturated.
std::uint64_t leadingCount(const std::string& text)
{
  std::uint64_t value = 0;
  for (const char c : text)
  {
    if (c < '0' || c > '9')
      break;
    value = plus(times(value, 10), std::uint64_t(c - '0'));
  }
  return value;
}

/// What a list's count reads as, as assimp converts it to unsigned int: a negative count is huge.
std::uint64_t listCountValue(const std::string& type, std::int64_t signed_value, double float_value, bool is_float)
{
  if (is_float)
  {
    if (!std::isfinite(float_value) || float_value < 0.0 || float_value > 4294967295.0)
      return std::numeric_limits<std::uint64_t>::max();
    return std::uint64_t(float_value);
  }
  if (plyTypeSigned(type) && signed_value < 0)
    return std::numeric_limits<std::uint64_t>::max();
  return std::uint64_t(signed_value);
}

/// A binary scalar of `type` at `p`, for a list count.
std::uint64_t binaryListCount(const char* p, const std::string& type, bool big_endian)
{
  const int size = plyTypeSize(type);
  unsigned char raw[8];
  std::memcpy(raw, p, std::size_t(size));
  if (big_endian)
    for (int i = 0; i < size / 2; ++i)
      std::swap(raw[i], raw[size - 1 - i]);
  std::uint64_t u = 0;
  std::memcpy(&u, raw, std::size_t(size));  // little-endian host
  if (plyTypeFloat(type))
  {
    double value;
    if (size == 4)
    {
      float f;
      std::memcpy(&f, raw, 4);
      value = f;
    }
    else
      std::memcpy(&value, raw, 8);
    return listCountValue(type, 0, value, true);
  }
  std::int64_t s = std::int64_t(u);
  if (plyTypeSigned(type))
  {
    const int bits = 8 * size;
    if (bits < 64 && (u >> (bits - 1)) & 1)
      s = std::int64_t(u) - (std::int64_t(1) << bits);
  }
  return listCountValue(type, s, 0.0, false);
}

/// An ASCII list count as assimp's PLY::PropertyInstance::ParseValue() reads it.
std::uint64_t asciiListCount(const std::string& token, const std::string& type)
{
  if (plyTypeFloat(type))
    return listCountValue(type, 0, std::strtod(token.c_str(), nullptr), true);
  const bool negative = !token.empty() && token[0] == '-';
  const bool sign = !token.empty() && (token[0] == '-' || token[0] == '+');
  if (negative && !plyTypeSigned(type))
    return 0;  // strtoul10 reads no digit
  const std::uint64_t magnitude = leadingCount(sign && plyTypeSigned(type) ? token.substr(1) : token);
  if (negative && magnitude > 0)
    return std::numeric_limits<std::uint64_t>::max();
  return magnitude;
}

void checkPly(const std::string& path, const MappedFile& file)
{
  const char* const begin = file.data();
  const char* const end = begin + file.size();
  std::vector<PlyElement> elements;
  std::string format;
  const char* data = end;  // where the data starts: the end when there is no end_header
  std::size_t line_number = 0;
  for (const char* line = begin; line < end;)
  {
    const char* eol = static_cast<const char*>(std::memchr(line, '\n', std::size_t(end - line)));
    const char* next = eol == nullptr ? end : eol + 1;
    ++line_number;
    const std::vector<std::string> tokens = splitBlanks(line, eol == nullptr ? end : eol);
    line = next;
    if (tokens.empty())
      continue;
    if (tokens[0] == "end_header")
    {
      data = next;
      break;
    }
    if (tokens[0] == "format" && tokens.size() > 1)
      format = tokens[1];
    else if (tokens[0] == "element" && tokens.size() > 1)
    {
      PlyElement element;
      element.name = tokens[1];
      element.count = tokens.size() > 2 ? leadingCount(tokens[2]) : 0;
      element.line = line_number;
      elements.push_back(element);
    }
    else if (tokens[0] == "property" && !elements.empty())
    {
      PlyProperty property;
      if (tokens.size() > 1 && tokens[1] == "list")
      {
        property.list = true;
        property.count_type = tokens.size() > 2 ? tokens[2] : "";
        property.type = tokens.size() > 3 ? tokens[3] : "";
        property.name = tokens.size() > 4 ? tokens[4] : "";
      }
      else
      {
        property.type = tokens.size() > 1 ? tokens[1] : "";
        property.name = tokens.size() > 2 ? tokens[2] : "";
      }
      elements.back().properties.push_back(property);
    }
  }
  const bool binary = format == "binary_little_endian" || format == "binary_big_endian";
  if (!binary && format != "ascii")
    return;  // assimp refuses any other format itself
  const bool big_endian = format == "binary_big_endian";
  const std::uint64_t available = std::uint64_t(end - data);
  const std::string after_header =
      "only " + bytes(available) + " follow its header (the file has " + bytes(file.size()) + ")";

  // Every element's smallest size first: no data is walked for a header that cannot fit.
  std::uint64_t needed = 0;
  for (const PlyElement& element : elements)
  {
    std::uint64_t smallest = 0;
    std::string what;
    if (binary)
    {
      for (const PlyProperty& property : element.properties)
      {
        const int size = plyTypeSize(property.list ? property.count_type : property.type);
        const int item = property.list ? plyTypeSize(property.type) : 1;
        if (size == 0 || item == 0)
          throw modelLoadError(path, "PLY element " + shown(element.name) + " (header line " +
                                         std::to_string(element.line) + ") has the property " + shown(property.name) +
                                         " of an unknown type: the layout of its binary data cannot be known");
        smallest += std::uint64_t(size);
      }
      what = "at least " + bytes(smallest) + " each";
    }
    else
    {
      smallest = 2 * std::uint64_t(element.properties.size());
      what = "each a line of at least " + bytes(smallest) + " (" + std::to_string(element.properties.size()) +
             " values and their separators)";
    }
    if (smallest == 0)
    {
      smallest = 1;  // assimp keeps an instance record for each even when there is nothing to read
      what = "counted as at least 1 byte each (it has no properties)";
    }
    needed = plus(needed, times(element.count, smallest));
    // An ASCII file may end without a line end after its last value.
    if (needed > plus(available, binary ? 0 : 1))
      throw modelLoadError(path, "PLY element " + shown(element.name) + " (header line " +
                                     std::to_string(element.line) + ") declares " + std::to_string(element.count) +
                                     " instances, " + what + ", so the elements up to it need " + bytes(needed) +
                                     ", but " + after_header);
  }

  // Then each list's count against what is left of the file (binary) or of its line (ASCII).
  if (binary)
  {
    const char* p = data;
    for (const PlyElement& element : elements)
    {
      bool lists = false;
      std::uint64_t fixed = 0;
      for (const PlyProperty& property : element.properties)
      {
        lists = lists || property.list;
        fixed += std::uint64_t(plyTypeSize(property.list ? property.count_type : property.type));
      }
      if (!lists)
      {
        const std::uint64_t total = times(element.count, fixed);
        if (total > std::uint64_t(end - p))
          throw modelLoadError(path, "PLY element " + shown(element.name) + " (header line " +
                                         std::to_string(element.line) + ") needs " + bytes(total) + " for its " +
                                         std::to_string(element.count) + " instances, but only " +
                                         bytes(std::uint64_t(end - p)) + " of the file are left for it");
        p += total;
        continue;
      }
      for (std::uint64_t i = 0; i < element.count; ++i)
      {
        for (const PlyProperty& property : element.properties)
        {
          const std::uint64_t left = std::uint64_t(end - p);
          const int size = plyTypeSize(property.list ? property.count_type : property.type);
          if (std::uint64_t(size) > left)
            throw modelLoadError(path, "PLY element " + shown(element.name) + " instance " + std::to_string(i) +
                                           " lies past the end of the file (" + bytes(file.size()) + ")");
          std::uint64_t take = std::uint64_t(size);
          if (property.list)
          {
            const std::uint64_t count = binaryListCount(p, property.count_type, big_endian);
            const std::uint64_t item = std::uint64_t(plyTypeSize(property.type));
            if (times(count, item) > left - take)
              throw modelLoadError(
                  path, "PLY element " + shown(element.name) + " instance " + std::to_string(i) + ": its list " +
                            shown(property.name) + " declares " +
                            (count == std::numeric_limits<std::uint64_t>::max() ? std::string("a negative count")
                                                                                : std::to_string(count) + " values") +
                            " of " + bytes(item) + " each, but only " + bytes(left - take) +
                            " of the file are left (the file has " + bytes(file.size()) + ")");
            take += count * item;
          }
          p += take;
        }
      }
    }
    return;
  }
  const char* line = data;
  std::size_t data_line = line_number;
  for (const PlyElement& element : elements)
  {
    bool lists = false;
    for (const PlyProperty& property : element.properties)
      lists = lists || property.list;
    for (std::uint64_t i = 0; i < element.count && line < end; ++i)
    {
      const char* eol = static_cast<const char*>(std::memchr(line, '\n', std::size_t(end - line)));
      const char* line_end = eol == nullptr ? end : eol;
      const char* start = line;
      line = eol == nullptr ? end : eol + 1;
      ++data_line;
      if (!lists)
        continue;
      const std::vector<std::string> tokens = splitBlanks(start, line_end);
      std::size_t t = 0;
      for (const PlyProperty& property : element.properties)
      {
        if (t >= tokens.size())
          break;  // assimp fills a missing value with a default and warns
        const std::string& token = tokens[t++];
        if (!property.list)
          continue;
        const std::uint64_t count = asciiListCount(token, property.count_type);
        const std::uint64_t left = tokens.size() - t;
        if (count > left)
          throw modelLoadError(
              path, "PLY element " + shown(element.name) + " instance " + std::to_string(i) + " (line " +
                        std::to_string(data_line) + "): its list " + shown(property.name) + " declares " +
                        (count == std::numeric_limits<std::uint64_t>::max() ? std::string("a negative count")
                                                                            : std::to_string(count) + " values") +
                        ", but its line holds only " + std::to_string(left) + " more");
        t += std::size_t(count);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// STL

/// Whether an STL file is ASCII, as rviz's STLLoader decides, or a truncated ASCII file (text only).
bool isAsciiStl(const MappedFile& file)
{
  const char* p = file.data();
  const char* const end = p + file.size();
  while (p < end && (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n'))
    ++p;
  if (end - p < 5 || std::strncmp(p, "solid", 5) != 0)
    return false;
  if (memmem(p + 5, std::size_t(end - p - 5), "endsolid", 8) != nullptr)
    return true;
  const std::size_t head = std::min<std::size_t>(file.size(), 512);
  for (std::size_t i = 0; i < head; ++i)
  {
    const unsigned char c = static_cast<unsigned char>(file.data()[i]);
    if (c >= 0x80 || (c < 0x20 && c != '\t' && c != '\r' && c != '\n'))
      return false;
  }
  return true;
}

MeshFileSizes checkStl(const std::string& path, const MappedFile& file)
{
  MeshFileSizes result;
  if (isAsciiStl(file))
    return result;
  if (file.size() < 84)
    throw modelLoadError(path, "it is a binary STL file (it is not ASCII: no 'solid' ... 'endsolid') of " +
                                   bytes(file.size()) + ", shorter than the 84 bytes of a binary STL header");
  const std::uint64_t triangles = littleEndian32(file.data() + 80);
  const std::uint64_t needed = 84 + 50 * triangles;
  if (file.size() < needed)
    throw modelLoadError(path, "its binary STL header declares " + std::to_string(triangles) +
                                   " triangles, which need 84 + 50 * " + std::to_string(triangles) + " = " +
                                   bytes(needed) + ", but the file has " + bytes(file.size()) +
                                   " (a truncated file; Gazebo 11 and rviz refuse it too)");
  if (file.size() > needed)
  {
    result.truncate = true;
    result.serve_bytes = std::size_t(needed);
  }
  return result;
}

// ---------------------------------------------------------------------------------------------
// GLB

void checkGlb(const std::string& path, const MappedFile& file)
{
  const std::uint64_t size = file.size();
  if (size < 12)
    throw modelLoadError(
        path, "it starts as a binary glTF (GLB) file but has " + bytes(size) + ", less than its 12-byte header");
  const std::uint32_t version = littleEndian32(file.data() + 4);
  const std::uint64_t length = littleEndian32(file.data() + 8);
  if (length > size)
    throw modelLoadError(path,
                         "its GLB header declares a length of " + bytes(length) + ", but the file has " + bytes(size));
  if (version == 1)
  {
    // glTF 1.0 (KHR_binary_glTF): magic, version, length, scene length, scene format, then the scene.
    if (size < 20)
      throw modelLoadError(path, "its glTF 1.0 binary header needs 20 bytes, the file has " + bytes(size));
    const std::uint64_t scene = littleEndian32(file.data() + 12);
    if (20 + scene > size)
      throw modelLoadError(path, "its glTF 1.0 binary header declares a scene of " + bytes(scene) +
                                     ", but the file has " + bytes(size) + " (20 of them the header)");
    return;
  }
  // glTF 2.0: chunks of (length, type, data) from byte 12, each padded to 4 bytes; assimp reads
  // the first two (JSON, BIN) and sizes a buffer from each length before it reads.
  std::uint64_t offset = 12;
  for (int chunk = 0; chunk < 2 && offset + 8 <= size; ++chunk)
  {
    const std::uint64_t chunk_length = littleEndian32(file.data() + offset);
    char type[5] = { 0, 0, 0, 0, 0 };
    std::memcpy(type, file.data() + offset + 4, 4);
    for (char& c : type)
      if (c != 0 && (c < 0x20 || c > 0x7e))
        c = '?';
    if (offset + 8 + chunk_length > size)
      throw modelLoadError(path, "GLB chunk " + std::to_string(chunk) + " ('" + type + "') at byte " +
                                     std::to_string(offset) + " declares " + bytes(chunk_length) + ", but only " +
                                     bytes(size - offset - 8) + " follow its header (the file has " + bytes(size) +
                                     ")");
    offset += 8 + ((chunk_length + 3) & ~std::uint64_t(3));
  }
}

}  // namespace

MeshFileSizes checkMeshFileSizes(const std::string& path, const std::string& ext)
{
  MeshFileSizes result;
  const MappedFile file(path);
  if (file.data() == nullptr)
    return result;  // empty or unreadable: assimp says so
  const std::size_t size = file.size();
  if (size >= 4 && std::memcmp(file.data(), "glTF", 4) == 0)
    checkGlb(path, file);
  else if (size >= 4 && std::memcmp(file.data(), "ply", 3) == 0 && (file.data()[3] == '\n' || file.data()[3] == '\r'))
    checkPly(path, file);
  else if (ext == "stl")
    result = checkStl(path, file);
  return result;
}

}  // namespace detail
}  // namespace map_builder::core
