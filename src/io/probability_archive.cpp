#include "map_builder/io/probability_archive.h"

#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <limits>
#include <new>
#include <random>
#include <sstream>

namespace map_builder::core
{
namespace
{
// The NUL that ends the model name must lie among the first 256 bytes (doc/contract.md section 5).
constexpr std::size_t NAME_FIELD_LIMIT = 256;
// Six uint16 date fields, four float64 grid values, four uint16 counts.
constexpr std::size_t FIXED_HEADER_BYTES = 6 * 2 + 4 * 8 + 4 * 2;
constexpr std::size_t MAX_HEADER_BYTES = NAME_FIELD_LIMIT + FIXED_HEADER_BYTES;
// The GridSpec counts are int16; the archive stores them as uint16.
constexpr unsigned MAX_GRID_COUNT = std::numeric_limits<std::int16_t>::max();
// File names stay below NAME_MAX (255) with the date, a suffix and ".map" (or the temp name) added.
constexpr std::size_t MAX_FILE_STEM = 200;
constexpr int MAX_NAME_SUFFIX = 9999;
// Probabilities are converted through a buffer of this many values when writing and reading.
constexpr std::size_t CHUNK_VALUES = 1 << 16;

std::string inQuotes(const std::string& path) { return "'" + path + "'"; }

std::string errnoText(int error) { return std::strerror(error); }

std::string byteCount(std::uint64_t count) { return std::to_string(count) + (count == 1 ? " byte" : " bytes"); }

void putU16(std::string& out, std::uint16_t value)
{
  out.push_back(char(value & 0xff));
  out.push_back(char(value >> 8));
}

// Explicit byte order so that the layout is little-endian on any host.
void putF64(unsigned char* out, double value)
{
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  for (int b = 0; b < 8; ++b)
    out[b] = static_cast<unsigned char>(bits >> (8 * b));
}

void putF64(std::string& out, double value)
{
  unsigned char bytes[8];
  putF64(bytes, value);
  out.append(reinterpret_cast<const char*>(bytes), 8);
}

std::uint16_t getU16(const unsigned char* in) { return std::uint16_t(in[0] | (unsigned(in[1]) << 8)); }

double getF64(const unsigned char* in)
{
  std::uint64_t bits = 0;
  for (int b = 0; b < 8; ++b)
    bits |= std::uint64_t(in[b]) << (8 * b);
  double value;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

bool isLeapYear(unsigned year) { return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0; }

unsigned daysInMonth(unsigned year, unsigned month)
{
  static const unsigned DAYS[] = { 31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31 };
  return month == 2 && isLeapYear(year) ? 29 : DAYS[month - 1];
}

/// The first date field out of range, described, or "" when the date is valid.
std::string timeFault(const ArchiveTime& time)
{
  auto fault = [](const char* field, unsigned value, unsigned low, unsigned high) {
    return std::string(field) + " = " + std::to_string(value) + " is out of range " + std::to_string(low) + ".." +
           std::to_string(high);
  };
  if (time.month < 1 || time.month > 12)
    return fault("month", time.month, 1, 12);
  const unsigned last_day = daysInMonth(time.year, time.month);
  if (time.day < 1 || time.day > last_day)
    return fault("day", time.day, 1, last_day) + " (year " + std::to_string(time.year) + ", month " +
           std::to_string(time.month) + ")";
  if (time.hour > 23)
    return fault("hour", time.hour, 0, 23);
  if (time.minute > 59)
    return fault("minute", time.minute, 0, 59);
  if (time.second > 60)  // 60: a leap second
    return fault("second", time.second, 0, 60);
  return "";
}

/// Why probability `index` is not acceptable, or "" when it is finite and in [0, 1].
std::string probabilityFault(const GridSpec& spec, std::uint64_t index, double value)
{
  if (std::isfinite(value) && value >= 0.0 && value <= 1.0)
    return "";
  const std::uint64_t layer = spec.layerCellCount();
  std::ostringstream out;
  out << "probability[" << index << "] (cell " << index % spec.nx() << ", " << (index % layer) / spec.nx() << ", "
      << index / layer << ") = " << formatFullPrecision(value)
      << (std::isfinite(value) ? " is outside [0, 1]" : " is not a finite number");
  return out.str();
}

/// GridSpec::validate() without a cell limit beyond the format's own, as an ArchiveError.
void validateSpec(const GridSpec& spec, const std::string& context)
{
  try
  {
    spec.validate(std::numeric_limits<std::uint64_t>::max());
  }
  catch (const GridSpecError& e)
  {
    throw ArchiveError(context + ": " + e.what());
  }
}

/// Everything encodeArchive() and writeArchive() refuse, checked before any byte is produced.
void validateContent(const ProbabilityArchive& archive, const std::string& context)
{
  const std::string& name = archive.model_name;
  if (name.size() >= NAME_FIELD_LIMIT)
    throw ArchiveError(context + ": model name is " + std::to_string(name.size()) + " bytes long, at most " +
                       std::to_string(NAME_FIELD_LIMIT - 1) + " fit the archive format");
  for (std::size_t p = 0; p < name.size(); ++p)
  {
    const unsigned char byte = static_cast<unsigned char>(name[p]);
    if (byte == 0 || byte > 0x7f)
    {
      char hex[8];
      std::snprintf(hex, sizeof(hex), "0x%02x", byte);
      throw ArchiveError(context + ": model name byte " + std::to_string(p) + " is " + hex +
                         (byte == 0 ? ", a NUL (it would end the name early)" : ", not ASCII"));
    }
  }
  const std::string time_fault = timeFault(archive.time);
  if (!time_fault.empty())
    throw ArchiveError(context + ": archive time " + time_fault);
  validateSpec(archive.spec, context);
  if (archive.probability.size() != archive.spec.cellCount())
    throw ArchiveError(context + ": " + std::to_string(archive.probability.size()) + " probabilities for a grid of " +
                       std::to_string(archive.spec.cellCount()) + " cells");
  for (std::size_t index = 0; index < archive.probability.size(); ++index)
  {
    const std::string fault = probabilityFault(archive.spec, index, archive.probability[index]);
    if (!fault.empty())
      throw ArchiveError(context + ": " + fault);
  }
}

std::string encodeHeader(const ProbabilityArchive& archive)
{
  std::string out = archive.model_name;
  out.push_back('\0');
  const ArchiveTime& t = archive.time;
  for (std::uint16_t field : { t.year, t.month, t.day, t.hour, t.minute, t.second })
    putU16(out, field);
  const GridSpec& s = archive.spec;
  for (double field : { s.origin_x, s.origin_y, s.origin_z, s.grid_size })
    putF64(out, field);
  for (std::int16_t field : { s.grid_number_x, s.grid_number_y, s.grid_number_z_hi, s.grid_number_z_lo })
    putU16(out, std::uint16_t(field));  // validated non-negative
  return out;
}

/// An archive header and where the probabilities start.
struct Header
{
  ProbabilityArchive archive;  ///< probability left empty
  std::size_t header_bytes = 0;
  std::uint64_t cells = 0;
};

/**
 * Parses and validates everything but the probabilities, in the reader's order: name, header
 * completeness, date, grid, file length.
 * @param data the file's first min(file_bytes, MAX_HEADER_BYTES) bytes.
 * @param file_bytes the whole file's length.
 */
Header decodeHeader(const unsigned char* data, std::uint64_t file_bytes, const std::string& source)
{
  const std::string context = inQuotes(source);
  if (file_bytes == 0)
    throw ArchiveError(context + ": the file is empty (0 bytes), not a probability archive");
  const std::size_t available = std::size_t(std::min<std::uint64_t>(file_bytes, MAX_HEADER_BYTES));
  const std::size_t name_window = std::min(available, NAME_FIELD_LIMIT);
  const void* nul = std::memchr(data, 0, name_window);
  if (nul == nullptr)
  {
    if (name_window == NAME_FIELD_LIMIT)
      throw ArchiveError(context + ": the model name is not terminated within " + std::to_string(NAME_FIELD_LIMIT) +
                         " bytes (no 0x00 among the first " + std::to_string(NAME_FIELD_LIMIT) + " bytes)");
    throw ArchiveError(context + ": incomplete header: the file ends after " + byteCount(file_bytes) +
                       " inside the model name (no terminating 0x00)");
  }
  Header header;
  const std::size_t name_bytes = std::size_t(static_cast<const unsigned char*>(nul) - data);
  header.header_bytes = name_bytes + 1 + FIXED_HEADER_BYTES;
  if (file_bytes < header.header_bytes)
    throw ArchiveError(context + ": incomplete header: the file has " + byteCount(file_bytes) +
                       ", its header needs " + std::to_string(header.header_bytes) + " (a " +
                       std::to_string(name_bytes) + "-byte model name, its 0x00 and " +
                       std::to_string(FIXED_HEADER_BYTES) + " bytes of date and grid)");

  ProbabilityArchive& archive = header.archive;
  archive.model_name.assign(reinterpret_cast<const char*>(data), name_bytes);
  const unsigned char* p = data + name_bytes + 1;
  std::uint16_t* time_fields[] = { &archive.time.year, &archive.time.month,  &archive.time.day,
                                   &archive.time.hour, &archive.time.minute, &archive.time.second };
  for (std::uint16_t* field : time_fields)
  {
    *field = getU16(p);
    p += 2;
  }
  const std::string time_fault = timeFault(archive.time);
  if (!time_fault.empty())
    throw ArchiveError(context + ": invalid date in header: " + time_fault);

  GridSpec& spec = archive.spec;
  for (double* field : { &spec.origin_x, &spec.origin_y, &spec.origin_z, &spec.grid_size })
  {
    *field = getF64(p);
    p += 8;
  }
  const std::pair<const char*, std::int16_t*> counts[] = { { "grid_number_x", &spec.grid_number_x },
                                                           { "grid_number_y", &spec.grid_number_y },
                                                           { "grid_number_z_hi", &spec.grid_number_z_hi },
                                                           { "grid_number_z_lo", &spec.grid_number_z_lo } };
  for (const auto& count : counts)
  {
    const std::uint16_t stored = getU16(p);
    p += 2;
    if (stored > MAX_GRID_COUNT)
      throw ArchiveError(context + ": invalid grid: " + count.first + " = " + std::to_string(stored) +
                         ": larger than " + std::to_string(MAX_GRID_COUNT) + ", the largest SetGrid count (int16)");
    *count.second = std::int16_t(stored);
  }
  validateSpec(spec, context);

  header.cells = spec.cellCount();
  const std::uint64_t expected = header.header_bytes + 8 * header.cells;
  if (file_bytes != expected)
  {
    const std::uint64_t diff = file_bytes < expected ? expected - file_bytes : file_bytes - expected;
    throw ArchiveError(context + ": wrong file length: " + byteCount(file_bytes) + ", expected " +
                       std::to_string(expected) + " (" + std::to_string(header.header_bytes) + " header bytes + 8 x " +
                       std::to_string(header.cells) + " cells of a " + std::to_string(spec.nx()) + " x " +
                       std::to_string(spec.ny()) + " x " + std::to_string(spec.nz()) + " grid): " +
                       byteCount(diff) +
                       (file_bytes < expected ? " missing" : " too many"));
  }
  return header;
}

/// Decodes `count` probabilities starting with index `first`, validating each.
void decodeProbabilities(const unsigned char* data, std::size_t count, std::uint64_t first, const GridSpec& spec,
                         double* out, const std::string& source)
{
  for (std::size_t n = 0; n < count; ++n)
  {
    const double value = getF64(data + 8 * n);
    if (!(value >= 0.0 && value <= 1.0))  // also catches NaN
      throw ArchiveError(inQuotes(source) + ": " + probabilityFault(spec, first + n, value));
    out[n] = value;
  }
}

std::vector<double> allocateProbabilities(std::uint64_t cells, const std::string& source)
{
  try
  {
    return std::vector<double>(std::size_t(cells));
  }
  catch (const std::bad_alloc&)
  {
    throw ArchiveError(inQuotes(source) + ": not enough memory for " + std::to_string(cells) + " probabilities");
  }
}

std::string dateStamp(const ArchiveTime& t)
{
  char stamp[48];
  std::snprintf(stamp, sizeof(stamp), "%04u%02u%02u_%02u%02u%02u", unsigned(t.year), unsigned(t.month),
                unsigned(t.day), unsigned(t.hour), unsigned(t.minute), unsigned(t.second));
  return stamp;
}

std::string randomTag()
{
  static const char ALPHABET[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  thread_local std::mt19937_64 generator(std::random_device{}() ^
                                         std::uint64_t(std::chrono::steady_clock::now().time_since_epoch().count()));
  std::string tag(6, ' ');
  for (char& c : tag)
    c = ALPHABET[generator() % (sizeof(ALPHABET) - 1)];
  return tag;
}

void writeAll(int fd, const void* data, std::size_t size, const std::string& path)
{
  const char* p = static_cast<const char*>(data);
  while (size > 0)
  {
    const ssize_t written = ::write(fd, p, size);
    if (written < 0)
    {
      if (errno == EINTR)
        continue;
      throw ArchiveError(inQuotes(path) + ": write failed: " + errnoText(errno));
    }
    p += written;
    size -= std::size_t(written);
  }
}

/// Reads exactly `size` bytes; a shorter file means it changed under us.
void readAll(int fd, void* data, std::size_t size, const std::string& path)
{
  char* p = static_cast<char*>(data);
  while (size > 0)
  {
    const ssize_t got = ::read(fd, p, size);
    if (got < 0)
    {
      if (errno == EINTR)
        continue;
      throw ArchiveError(inQuotes(path) + ": read failed: " + errnoText(errno));
    }
    if (got == 0)
      throw ArchiveError(inQuotes(path) + ": the file ended early (was it changed while being read?)");
    p += got;
    size -= std::size_t(got);
  }
}

/// Owns a descriptor and, until released, the temporary file's name: any exit path removes it.
struct TempFile
{
  std::string path;
  int fd = -1;

  ~TempFile()
  {
    if (fd >= 0)
      ::close(fd);
    if (!path.empty())
      ::unlink(path.c_str());
  }
};

struct FileDescriptor
{
  int fd = -1;
  ~FileDescriptor()
  {
    if (fd >= 0)
      ::close(fd);
  }
};

/// Puts `temp` under `target` unless `target` exists. @returns false when it exists (EEXIST).
bool linkNoReplace(const std::string& temp, const std::string& target)
{
  if (::link(temp.c_str(), target.c_str()) == 0)
    return true;
  if (errno == EEXIST)
    return false;
  // Filesystems without hard links (FAT, some FUSE and network mounts): an exclusive rename.
  if (errno == EPERM || errno == EOPNOTSUPP || errno == ENOSYS || errno == EMLINK)
  {
    if (::renameat2(AT_FDCWD, temp.c_str(), AT_FDCWD, target.c_str(), RENAME_NOREPLACE) == 0)
      return true;
    if (errno == EEXIST)
      return false;
  }
  throw ArchiveError(inQuotes(target) + ": cannot create the archive file: " + errnoText(errno));
}

/**
 * Gives the unnamed file `fd` (O_TMPFILE) the name `target` unless `target` exists.
 * @returns false when it exists (EEXIST).
 */
bool linkAnonymousNoReplace(int fd, const std::string& target)
{
  const std::string proc_path = "/proc/self/fd/" + std::to_string(fd);
  if (::linkat(AT_FDCWD, proc_path.c_str(), AT_FDCWD, target.c_str(), AT_SYMLINK_FOLLOW) == 0)
    return true;
  if (errno == EEXIST)
    return false;
  // Without /proc: AT_EMPTY_PATH, which needs CAP_DAC_READ_SEARCH.
  if (::linkat(fd, "", AT_FDCWD, target.c_str(), AT_EMPTY_PATH) == 0)
    return true;
  if (errno == EEXIST)
    return false;
  throw ArchiveError(inQuotes(target) + ": cannot create the archive file: " + errnoText(errno));
}

}  // namespace

std::string ArchiveTime::toString() const
{
  char text[48];
  std::snprintf(text, sizeof(text), "%04u-%02u-%02u %02u:%02u:%02u", unsigned(year), unsigned(month), unsigned(day),
                unsigned(hour), unsigned(minute), unsigned(second));
  return text;
}

double ArchiveTime::toUnixSeconds() const
{
  std::tm local{};
  local.tm_year = int(year) - 1900;
  local.tm_mon = int(month) - 1;
  local.tm_mday = day;
  local.tm_hour = hour;
  local.tm_min = minute;
  local.tm_sec = second;
  local.tm_isdst = -1;  // let the time zone rules decide whether DST applied at that time
  return double(std::mktime(&local));
}

ArchiveTime archiveTimeNow()
{
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  ArchiveTime time;
  time.year = std::uint16_t(local.tm_year + 1900);
  time.month = std::uint16_t(local.tm_mon + 1);
  time.day = std::uint16_t(local.tm_mday);
  time.hour = std::uint16_t(local.tm_hour);
  time.minute = std::uint16_t(local.tm_min);
  time.second = std::uint16_t(local.tm_sec);
  return time;
}

std::string sanitizeModelName(const std::string& name)
{
  std::string out = name;
  for (char& c : out)
  {
    const bool keep = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
                      c == '_' || c == '.';
    if (!keep)
      c = '_';
  }
  return out;
}

std::string encodeArchive(const ProbabilityArchive& archive)
{
  validateContent(archive, "cannot encode the probability archive of model " + inQuotes(archive.model_name));
  std::string out = encodeHeader(archive);
  const std::size_t header_bytes = out.size();
  out.resize(header_bytes + 8 * archive.probability.size());
  unsigned char* p = reinterpret_cast<unsigned char*>(&out[header_bytes]);
  for (double value : archive.probability)
  {
    putF64(p, value);
    p += 8;
  }
  return out;
}

ProbabilityArchive decodeArchive(const std::string& bytes, const std::string& source)
{
  const unsigned char* data = reinterpret_cast<const unsigned char*>(bytes.data());
  Header header = decodeHeader(data, bytes.size(), source);
  header.archive.probability = allocateProbabilities(header.cells, source);
  decodeProbabilities(data + header.header_bytes, header.archive.probability.size(), 0, header.archive.spec,
                      header.archive.probability.data(), source);
  return std::move(header.archive);
}

std::string writeArchive(const std::string& directory, const ProbabilityArchive& archive)
{
  const std::string dir = directory.empty() ? "." : directory;
  validateContent(archive, "cannot write a probability archive into " + inQuotes(dir));

  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw ArchiveError(inQuotes(dir) + ": exists but is not a directory, cannot write an archive into it");
  fs::create_directories(dir, ec);
  if (ec)
    throw ArchiveError(inQuotes(dir) + ": cannot create the archive directory: " + ec.message());

  const std::string stem_name = sanitizeModelName(archive.model_name).substr(0, MAX_FILE_STEM) + "_" +
                                dateStamp(archive.time);
  const std::string stem = (fs::path(dir) / stem_name).string();

  TempFile temp;
  // An unnamed file (O_TMPFILE) is named only once it is complete, so even SIGKILL or a power cut
  // in the middle leaves nothing behind. Filesystems without it get a named temporary file.
  temp.fd = ::open(dir.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
  const bool anonymous = temp.fd >= 0;
  for (int attempt = 0; temp.fd < 0; ++attempt)
  {
    // Starts with '.' and ends with ".tmp": never taken for an archive, even when left by a crash.
    const std::string candidate = (fs::path(dir) / ("." + stem_name + "." + randomTag() + ".tmp")).string();
    const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0)
    {
      temp.fd = fd;
      temp.path = candidate;
    }
    else if (errno != EEXIST || attempt >= 100)
      throw ArchiveError(inQuotes(candidate) + ": cannot create a temporary file: " + errnoText(errno));
  }

  // What error messages call the file being written.
  const std::string written = anonymous ? stem + ".map (unnamed until complete)" : temp.path;
  const std::string header = encodeHeader(archive);
  writeAll(temp.fd, header.data(), header.size(), written);
  std::vector<unsigned char> buffer(8 * std::min(CHUNK_VALUES, archive.probability.size()));
  for (std::size_t first = 0; first < archive.probability.size(); first += CHUNK_VALUES)
  {
    const std::size_t count = std::min(CHUNK_VALUES, archive.probability.size() - first);
    for (std::size_t n = 0; n < count; ++n)
      putF64(&buffer[8 * n], archive.probability[first + n]);
    writeAll(temp.fd, buffer.data(), 8 * count, written);
  }
  // The data must be on disk before the name appears, or a crash could leave a named partial file.
  if (::fsync(temp.fd) != 0)
    throw ArchiveError(inQuotes(written) + ": fsync failed: " + errnoText(errno));
  if (!anonymous)
  {
    const int fd = temp.fd;
    temp.fd = -1;
    if (::close(fd) != 0)
      throw ArchiveError(inQuotes(temp.path) + ": close failed: " + errnoText(errno));
  }

  std::string target;
  for (int suffix = 0;; ++suffix)
  {
    if (suffix > MAX_NAME_SUFFIX)
      throw ArchiveError(inQuotes(stem + ".map") + ": no free file name up to suffix _" +
                         std::to_string(MAX_NAME_SUFFIX));
    target = stem + (suffix == 0 ? "" : "_" + std::to_string(suffix)) + ".map";
    if (anonymous ? linkAnonymousNoReplace(temp.fd, target) : linkNoReplace(temp.path, target))
      break;
  }
  // The data was synced before the name was given; closing cannot lose it any more.
  if (anonymous)
  {
    ::close(temp.fd);
    temp.fd = -1;
  }
  // The archive is complete under its final name now; a failing unlink would only leave a stale
  // temporary file, which is no reason to report the archive as not written.
  if (!temp.path.empty())
    ::unlink(temp.path.c_str());
  temp.path.clear();

  // Make the new directory entry durable too. EINVAL: the filesystem cannot sync directories.
  FileDescriptor dir_fd;
  dir_fd.fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd.fd < 0 || (::fsync(dir_fd.fd) != 0 && errno != EINVAL))
  {
    const int error = errno;
    ::unlink(target.c_str());
    throw ArchiveError(inQuotes(dir) + ": cannot sync the archive directory: " + errnoText(error));
  }
  return target;
}

ProbabilityArchive readArchive(const std::string& path)
{
  FileDescriptor file;
  file.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (file.fd < 0)
    throw ArchiveError(inQuotes(path) + ": cannot open the archive: " + errnoText(errno));
  struct stat info;
  if (::fstat(file.fd, &info) != 0)
    throw ArchiveError(inQuotes(path) + ": cannot stat the archive: " + errnoText(errno));
  if (S_ISDIR(info.st_mode))
    throw ArchiveError(inQuotes(path) + ": is a directory, not a probability archive file");
  if (!S_ISREG(info.st_mode))
    throw ArchiveError(inQuotes(path) + ": is not a regular file");

  // The header fixes the length, so a huge or wrong file is refused before its data is read.
  const std::uint64_t file_bytes = std::uint64_t(info.st_size);
  unsigned char prefix[MAX_HEADER_BYTES];
  const std::size_t prefix_bytes = std::size_t(std::min<std::uint64_t>(file_bytes, MAX_HEADER_BYTES));
  readAll(file.fd, prefix, prefix_bytes, path);
  Header header = decodeHeader(prefix, file_bytes, path);

  ProbabilityArchive& archive = header.archive;
  archive.probability = allocateProbabilities(header.cells, path);
  if (::lseek(file.fd, off_t(header.header_bytes), SEEK_SET) < 0)
    throw ArchiveError(inQuotes(path) + ": seek failed: " + errnoText(errno));
  std::vector<unsigned char> buffer(8 * std::min<std::uint64_t>(CHUNK_VALUES, header.cells));
  for (std::uint64_t first = 0; first < header.cells; first += CHUNK_VALUES)
  {
    const std::size_t count = std::size_t(std::min<std::uint64_t>(CHUNK_VALUES, header.cells - first));
    readAll(file.fd, buffer.data(), 8 * count, path);
    decodeProbabilities(buffer.data(), count, first, archive.spec, archive.probability.data() + first, path);
  }
  return std::move(archive);
}

std::vector<std::string> listArchives(const std::string& directory)
{
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::directory_iterator it(directory, ec);
  if (ec)
    throw ArchiveError(inQuotes(directory) + ": cannot list the archive directory: " + ec.message());
  std::vector<std::string> names;
  for (; it != fs::directory_iterator(); it.increment(ec))
  {
    const std::string name = it->path().filename().string();
    std::error_code type_ec;
    if (name.size() > 4 && name.compare(name.size() - 4, 4, ".map") == 0 && it->is_regular_file(type_ec))
      names.push_back(name);
  }
  if (ec)
    throw ArchiveError(inQuotes(directory) + ": cannot list the archive directory: " + ec.message());
  std::sort(names.begin(), names.end());
  std::vector<std::string> paths;
  paths.reserve(names.size());
  for (const std::string& name : names)
    paths.push_back((fs::path(directory) / name).string());
  return paths;
}

}  // namespace map_builder::core