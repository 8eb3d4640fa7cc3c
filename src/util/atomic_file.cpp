#include "map_builder/util/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <utility>

#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace
{
/// Six characters for a temporary name that no other writer picks at the same moment.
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

/// Puts the named file `temp` under `target` unless `target` exists. @returns false when it exists.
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
  throw AtomicFileError(AtomicFileError::Step::LINK, target, errno);
}

/// Gives the unnamed file `fd` (O_TMPFILE) the name `target` unless it exists. @returns false when it exists.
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
  throw AtomicFileError(AtomicFileError::Step::LINK, target, errno);
}
}  // namespace

AtomicFileError::AtomicFileError(Step step, const std::string& file, int error)
  : MapBuilderError("'" + file + "': atomic write failed: " + std::strerror(error))
  , step_(step)
  , file_(file)
  , error_(error)
{
}

AtomicFile::AtomicFile(int fd, std::string directory, std::string temp_path)
  : fd_(fd), directory_(std::move(directory)), temp_path_(std::move(temp_path))
{
}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
  : fd_(std::exchange(other.fd_, -1))
  , directory_(std::move(other.directory_))
  , temp_path_(std::move(other.temp_path_))
  , synced_(other.synced_)
  , published_(std::exchange(other.published_, true))
{
}

AtomicFile::~AtomicFile()
{
  if (fd_ >= 0)
    ::close(fd_);
  if (!published_ && !temp_path_.empty())
    ::unlink(temp_path_.c_str());
}

AtomicFile AtomicFile::replacing(const std::string& path)
{
  const std::string directory = directoryOf(path);
  std::string temp = directory + "/." + fileNameOf(path) + ".XXXXXX";
  const int fd = ::mkostemp(&temp[0], O_CLOEXEC);
  if (fd < 0)
    throw AtomicFileError(AtomicFileError::Step::CREATE_TEMPORARY, directory, errno);
  return AtomicFile(fd, directory, temp);
}

AtomicFile AtomicFile::creating(const std::string& directory, const std::string& stem)
{
  const int anonymous = ::open(directory.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
  if (anonymous >= 0)
    return AtomicFile(anonymous, directory, "");
  for (int attempt = 0;; ++attempt)
  {
    // Starts with '.' and ends with ".tmp": never taken for a real file, even when left by a crash.
    const std::string candidate =
        (std::filesystem::path(directory) / ("." + stem + "." + randomTag() + ".tmp")).string();
    const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0)
      return AtomicFile(fd, directory, candidate);
    if (errno != EEXIST || attempt >= 100)
      throw AtomicFileError(AtomicFileError::Step::CREATE_TEMPORARY, candidate, errno);
  }
}

void AtomicFile::write(const void* data, std::size_t size)
{
  const char* bytes = static_cast<const char*>(data);
  while (size > 0)
  {
    const ssize_t n = ::write(fd_, bytes, size);
    if (n < 0 && errno == EINTR)
      continue;
    if (n <= 0)
      throw AtomicFileError(AtomicFileError::Step::WRITE, temp_path_, n < 0 ? errno : EIO);
    bytes += n;
    size -= std::size_t(n);
  }
}

void AtomicFile::sync()
{
  if (synced_)
    return;
  // The data must be on disk before the name appears, or a crash could leave a named partial file.
  if (::fsync(fd_) != 0)
    throw AtomicFileError(AtomicFileError::Step::SYNC, temp_path_, errno);
  synced_ = true;
  if (!unnamed())
  {
    const int fd = std::exchange(fd_, -1);
    if (::close(fd) != 0)
      throw AtomicFileError(AtomicFileError::Step::CLOSE, temp_path_, errno);
  }
}

void AtomicFile::publishReplacing(const std::string& path)
{
  // mkstemp() makes the file 0600; a map file is 0644, for others to read.
  if (::fchmod(fd_, 0644) != 0)
    throw AtomicFileError(AtomicFileError::Step::SYNC, temp_path_, errno);
  sync();
  if (std::rename(temp_path_.c_str(), path.c_str()) != 0)
    throw AtomicFileError(AtomicFileError::Step::RENAME, path, errno);
  published_ = true;
  // The rename is durable only once the directory entry is synced too; the file itself is
  // complete either way, so a directory that cannot be synced is no reason to fail.
  const int dir_fd = ::open(directory_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0)
  {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

bool AtomicFile::publishIfFree(const std::string& path)
{
  sync();
  if (unnamed() ? !linkAnonymousNoReplace(fd_, path) : !linkNoReplace(temp_path_, path))
    return false;
  published_ = true;
  // The data was synced before the name was given; closing cannot lose it any more.
  if (fd_ >= 0)
    ::close(std::exchange(fd_, -1));
  // The file is complete under its final name now; a failing unlink would only leave a stale
  // temporary file, which is no reason to report it as not written.
  if (!temp_path_.empty())
    ::unlink(temp_path_.c_str());
  // Make the new directory entry durable too. EINVAL: the filesystem cannot sync directories.
  const int dir_fd = ::open(directory_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0 || (::fsync(dir_fd) != 0 && errno != EINVAL))
  {
    const int error = errno;
    if (dir_fd >= 0)
      ::close(dir_fd);
    ::unlink(path.c_str());
    throw AtomicFileError(AtomicFileError::Step::SYNC_DIRECTORY, directory_, error);
  }
  ::close(dir_fd);
  return true;
}

void writeFileAtomically(const std::string& path, const std::function<void(AtomicFile&)>& produce)
{
  try
  {
    AtomicFile file = AtomicFile::replacing(path);
    produce(file);
    file.publishReplacing(path);
  }
  catch (const AtomicFileError& e)
  {
    using Step = AtomicFileError::Step;
    const std::string what = e.step() == Step::CREATE_TEMPORARY ? "cannot create a temporary file in " + e.file()
                             : e.step() == Step::WRITE          ? "write failed"
                             : e.step() == Step::CLOSE          ? "close failed"
                             : e.step() == Step::RENAME         ? "rename failed"
                                                                : "fsync failed";
    throw MapBuilderError("cannot write " + path + ": " + what + ": " + std::strerror(e.error()));
  }
}

void writeFileAtomically(const std::string& path, const std::string& bytes)
{
  writeFileAtomically(path, [&](AtomicFile& file) { file.write(bytes); });
}

}  // namespace map_builder::core
