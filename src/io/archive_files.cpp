// The probability archive's files (doc/contract.md section 5): their names, the atomic write that
// never replaces an archive, the chunked read, the listing. The byte layout is archive_codec.cpp.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "io/internal/archive_codec.h"
#include "map_builder/io/probability_archive.h"
#include "map_builder/util/atomic_file.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace
{
// File names stay below NAME_MAX (255) with the date, a suffix and ".map" (or the temp name) added.
constexpr std::size_t MAX_FILE_STEM = 200;
constexpr int MAX_NAME_SUFFIX = 9999;
// Probabilities are converted through a buffer of this many values when writing and reading.
constexpr std::size_t CHUNK_VALUES = 1 << 16;

using detail::inQuotes;

std::string errnoText(int error)
{
  return std::strerror(error);
}

std::string dateStamp(const ArchiveTime& t)
{
  char stamp[48];
  std::snprintf(stamp, sizeof(stamp), "%04u%02u%02u_%02u%02u%02u", unsigned(t.year), unsigned(t.month), unsigned(t.day),
                unsigned(t.hour), unsigned(t.minute), unsigned(t.second));
  return stamp;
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

struct FileDescriptor
{
  int fd = -1;
  ~FileDescriptor()
  {
    if (fd >= 0)
      ::close(fd);
  }
};

/// An AtomicFile failure of writeArchive() in the archive's words; `unnamed` is what messages call an unnamed file.
ArchiveError archiveWriteError(const AtomicFileError& e, const std::string& unnamed)
{
  using Step = AtomicFileError::Step;
  const std::string file = e.file().empty() ? unnamed : e.file();
  const char* what = e.step() == Step::CREATE_TEMPORARY ? "cannot create a temporary file"
                     : e.step() == Step::WRITE          ? "write failed"
                     : e.step() == Step::SYNC           ? "fsync failed"
                     : e.step() == Step::CLOSE          ? "close failed"
                     : e.step() == Step::SYNC_DIRECTORY ? "cannot sync the archive directory"
                                                        : "cannot create the archive file";
  return ArchiveError(inQuotes(file) + ": " + what + ": " + errnoText(e.error()));
}

}  // namespace

std::string sanitizeModelName(const std::string& name)
{
  std::string out = name;
  for (char& c : out)
  {
    const bool keep =
        (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_' || c == '.';
    if (!keep)
      c = '_';
  }
  return out;
}

std::string writeArchive(const std::string& directory, const ProbabilityArchive& archive)
{
  const std::string dir = directory.empty() ? "." : directory;
  detail::validateContent(archive, "cannot write a probability archive into " + inQuotes(dir));

  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw ArchiveError(inQuotes(dir) + ": exists but is not a directory, cannot write an archive into it");
  fs::create_directories(dir, ec);
  if (ec)
    throw ArchiveError(inQuotes(dir) + ": cannot create the archive directory: " + ec.message());

  const std::string stem_name =
      sanitizeModelName(archive.model_name).substr(0, MAX_FILE_STEM) + "_" + dateStamp(archive.time);
  const std::string stem = (fs::path(dir) / stem_name).string();
  // What error messages call the file being written while it has no name.
  const std::string unnamed = stem + ".map (unnamed until complete)";
  try
  {
    // Never over an existing archive: the file takes the first free name of stem, stem_1, stem_2, ...
    AtomicFile file = AtomicFile::creating(dir, stem_name);
    file.write(detail::encodeHeader(archive));
    std::vector<unsigned char> buffer(8 * std::min(CHUNK_VALUES, archive.probability.size()));
    for (std::size_t first = 0; first < archive.probability.size(); first += CHUNK_VALUES)
    {
      const std::size_t count = std::min(CHUNK_VALUES, archive.probability.size() - first);
      for (std::size_t n = 0; n < count; ++n)
        detail::putF64(&buffer[8 * n], archive.probability[first + n]);
      file.write(buffer.data(), 8 * count);
    }
    for (int suffix = 0;; ++suffix)
    {
      if (suffix > MAX_NAME_SUFFIX)
        throw ArchiveError(inQuotes(stem + ".map") + ": no free file name up to suffix _" +
                           std::to_string(MAX_NAME_SUFFIX));
      const std::string target = stem + (suffix == 0 ? "" : "_" + std::to_string(suffix)) + ".map";
      if (file.publishIfFree(target))
        return target;
    }
  }
  catch (const AtomicFileError& e)
  {
    throw archiveWriteError(e, unnamed);
  }
}

ProbabilityArchive readArchive(const std::string& path)
{
  FileDescriptor file;
  file.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (file.fd < 0)
    throw ArchiveError(detail::inQuotes(path) + ": cannot open the archive: " + errnoText(errno));
  struct stat info;
  if (::fstat(file.fd, &info) != 0)
    throw ArchiveError(detail::inQuotes(path) + ": cannot stat the archive: " + errnoText(errno));
  if (S_ISDIR(info.st_mode))
    throw ArchiveError(detail::inQuotes(path) + ": is a directory, not a probability archive file");
  if (!S_ISREG(info.st_mode))
    throw ArchiveError(detail::inQuotes(path) + ": is not a regular file");

  // The header fixes the length, so a huge or wrong file is refused before its data is read.
  const std::uint64_t file_bytes = std::uint64_t(info.st_size);
  unsigned char prefix[detail::ARCHIVE_MAX_HEADER_BYTES];
  const std::size_t prefix_bytes = std::size_t(std::min<std::uint64_t>(file_bytes, detail::ARCHIVE_MAX_HEADER_BYTES));
  readAll(file.fd, prefix, prefix_bytes, path);
  detail::ArchiveHeader header = detail::decodeHeader(prefix, file_bytes, path);

  ProbabilityArchive& archive = header.archive;
  archive.probability = detail::allocateProbabilities(header.cells, path);
  if (::lseek(file.fd, off_t(header.header_bytes), SEEK_SET) < 0)
    throw ArchiveError(detail::inQuotes(path) + ": seek failed: " + errnoText(errno));
  std::vector<unsigned char> buffer(8 * std::min<std::uint64_t>(CHUNK_VALUES, header.cells));
  for (std::uint64_t first = 0; first < header.cells; first += CHUNK_VALUES)
  {
    const std::size_t count = std::size_t(std::min<std::uint64_t>(CHUNK_VALUES, header.cells - first));
    readAll(file.fd, buffer.data(), 8 * count, path);
    detail::decodeProbabilities(buffer.data(), count, first, archive.spec, archive.probability.data() + first, path);
  }
  return std::move(archive);
}

std::vector<std::string> listArchives(const std::string& directory)
{
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::directory_iterator it(directory, ec);
  if (ec)
    throw ArchiveError(detail::inQuotes(directory) + ": cannot list the archive directory: " + ec.message());
  std::vector<std::string> names;
  for (; it != fs::directory_iterator(); it.increment(ec))
  {
    const std::string name = it->path().filename().string();
    std::error_code type_ec;
    if (name.size() > 4 && endsWith(name, ".map") && it->is_regular_file(type_ec))
      names.push_back(name);
  }
  if (ec)
    throw ArchiveError(detail::inQuotes(directory) + ": cannot list the archive directory: " + ec.message());
  std::sort(names.begin(), names.end());
  std::vector<std::string> paths;
  paths.reserve(names.size());
  for (const std::string& name : names)
    paths.push_back((fs::path(directory) / name).string());
  return paths;
}

}  // namespace map_builder::core