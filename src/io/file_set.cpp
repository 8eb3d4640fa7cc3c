// A set of files moved into its folder all or none, one set of a name at a time (file_set.h).
//
// The lock is flock() on a file of its own, `<directory>/.<stem>.lock`:
// - flock(), not fcntl() record locks: a record lock belongs to the process, so two threads of one
//   process would both hold it, and closing any descriptor of the file drops it; a flock() lock
//   belongs to the open file description, so two threads that each open the file exclude each other
//   as two processes do (and Linux maps flock() to NFS locks on NFS mounts).
// - a file, not the directory: over NFS an exclusive lock needs a file opened for writing, which a
//   directory cannot be; and a lock per name leaves saves of other names in the folder alone.
// - removed once the set is in place, so the folder holds only the maps (a stray hidden file in a
//   map folder is taken for a leftover, and copied along with the maps). Removing a lock file is safe
//   only with the check below: whoever gets the lock of a file that was removed meanwhile (its
//   holder removed it on release) holds a lock that guards nothing, so it opens the name again.

#include "io/internal/file_set.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <thread>

#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
std::string folderOf(const std::string& directory)
{
  return directory.empty() || directory.back() == '/' ? directory : directory + "/";
}

/// Whether a link() failure says the file system has no hard links (FAT, some FUSE and network mounts).
bool noHardLinks(int error)
{
  return error == EPERM || error == EOPNOTSUPP || error == ENOSYS || error == EMLINK;
}

/// Makes the renames of the set durable where the folder can be synced (the files were synced when staged).
void syncFolder(const std::string& directory)
{
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0)
  {
    ::fsync(fd);
    ::close(fd);
  }
}

/// Runs one step: 0, or the errno it failed with (the hook's, when it injects one).
int runStep(const std::function<int(int)>& hook, int& counter, int (*op)(const char*, const char*),
            const std::string& from, const std::string& to)
{
  const int step = counter++;
  if (hook)
    if (const int injected = hook(step))
      return injected;
  return op(from.c_str(), to.c_str()) == 0 ? 0 : errno;
}

int linkNoFollow(const char* from, const char* to)
{
  return ::linkat(AT_FDCWD, from, AT_FDCWD, to, 0);
}

int unlinkOnly(const char* path, const char*)
{
  return ::unlink(path);
}

/// One entry's progress through a commit.
struct Target
{
  std::string path;    ///< in the folder
  std::string backup;  ///< the earlier file's name in the staging folder
  bool existed = false;
  bool linked = false;      ///< the earlier file is also under `backup` (a hard link)
  bool moved_away = false;  ///< the earlier file is under `backup` only
  bool replaced = false;    ///< the new file (or, for a removal, nothing) is under `path`
};
}  // namespace

FileSetHooks& fileSetHooks()
{
  static FileSetHooks hooks;
  return hooks;
}

void checkNotDirectory(const std::string& directory, const std::string& name)
{
  const std::string path = folderOf(directory) + name;
  struct stat st;
  if (::lstat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw MapBuilderError("cannot write " + path + ": it is a directory");
}

FileSetLock::FileSetLock(const std::string& directory, const std::string& stem)
  : path_(folderOf(directory) + "." + stem + ".lock")
{
  const auto start = std::chrono::steady_clock::now();
  const double timeout = fileSetHooks().lock_timeout_seconds;
  auto delay = std::chrono::microseconds(500);
  for (;;)
  {
    int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0 && errno == EACCES)  // another user's file, left by a crash: a local flock() needs no write access
      fd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0)
      throw MapBuilderError("cannot lock " + path_ + ": " + std::strerror(errno));
    while (::flock(fd, LOCK_EX | LOCK_NB) != 0)
    {
      const int error = errno;
      if (error == EINTR)
        continue;
      if (error == ENOLCK || error == EOPNOTSUPP || error == ENOSYS)
      {
        // A file system without locks (an NFS mount whose lock service is unreachable): saving
        // unserialised, as before there was a lock, beats not saving at all.
        fd_ = fd;
        return;
      }
      if (error != EWOULDBLOCK)
      {
        ::close(fd);
        throw MapBuilderError("cannot lock " + path_ + ": " + std::strerror(error));
      }
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >= timeout)
      {
        ::close(fd);
        throw MapBuilderError("cannot lock " + path_ + ": another save has held it for " + formatRoundTrip(timeout) +
                              " s (a process stopped while saving?)");
      }
      std::this_thread::sleep_for(delay);
      delay = std::min(delay * 2, std::chrono::microseconds(20000));
    }
    struct stat held, named;
    if (::fstat(fd, &held) == 0 && ::lstat(path_.c_str(), &named) == 0 && held.st_dev == named.st_dev &&
        held.st_ino == named.st_ino)
    {
      fd_ = fd;
      return;
    }
    ::close(fd);  // removed by the holder before: lock the file now under that name
  }
}

FileSetLock::~FileSetLock()
{
  // Removed while still locked: a waiter that opened this file finds it gone and opens the name again.
  ::unlink(path_.c_str());
  ::close(fd_);
}

void commitFileSet(const std::string& directory, const std::string& set_name, const std::string& staging,
                   const std::vector<FileSetEntry>& entries)
{
  const FileSetHooks& hooks = fileSetHooks();
  const std::string folder = folderOf(directory);
  std::vector<Target> targets(entries.size());
  int step = 0;
  std::string failure;
  std::string restore_failure;
  const std::string set = "the " + set_name + " map files in " + directory;
  std::optional<FileSetLock> lock;
  if (hooks.before_lock)
    hooks.before_lock();
  try
  {
    lock.emplace(directory, set_name);
  }
  catch (const MapBuilderError& e)
  {
    std::error_code ignored;
    std::filesystem::remove_all(staging, ignored);
    throw MapBuilderError(std::string(e.what()) + " (" + set + " are left as they were)");
  }
  try
  {
    // What the folder holds now, and a second name for each earlier file, before anything changes.
    for (std::size_t e = 0; e < entries.size() && failure.empty(); ++e)
    {
      Target& target = targets[e];
      target.path = folder + entries[e].name;
      target.backup = staging + "/" + entries[e].name + ".old";
      struct stat st;
      if (::lstat(target.path.c_str(), &st) == 0)
      {
        if (S_ISDIR(st.st_mode))
          failure = "cannot write " + target.path + ": it is a directory";
        target.existed = true;
      }
      else if (errno != ENOENT)
        failure = "cannot write " + target.path + ": " + std::strerror(errno);
      if (!failure.empty() || !target.existed || entries[e].staged.empty())
        continue;
      const int error =
          hooks.no_hard_links ? EPERM : runStep(hooks.before_step, step, linkNoFollow, target.path, target.backup);
      if (error == 0)
        target.linked = true;
      else if (!noHardLinks(error))
        failure = "cannot keep the earlier " + target.path + " while saving: " + std::strerror(error);
    }

    // The set into place, one rename at a time.
    for (std::size_t e = 0; e < entries.size() && failure.empty(); ++e)
    {
      Target& target = targets[e];
      const std::string& staged = entries[e].staged;
      if (target.existed && !target.linked)
      {
        // A removal, or a file system without hard links: the earlier file moves to its backup name.
        if (const int error = runStep(hooks.before_step, step, ::rename, target.path, target.backup))
        {
          failure = "cannot move the earlier " + target.path + " aside: " + std::strerror(error);
          break;
        }
        target.moved_away = true;
      }
      if (!staged.empty())
      {
        if (const int error = runStep(hooks.before_step, step, ::rename, staged, target.path))
        {
          failure = "cannot move the new " + target.path + " into place: " + std::strerror(error);
          break;
        }
        target.replaced = true;
      }
      else
        target.replaced = target.moved_away;
    }
  }
  catch (const std::exception& thrown)  // out of memory, say: the folder must still be put back
  {
    failure = thrown.what();
  }

  // After a failure: every earlier file back under its name, every new name of the set removed.
  if (!failure.empty())
  {
    int restore_step = 0;
    for (std::size_t e = targets.size(); e-- > 0;)
    {
      const Target& target = targets[e];
      if (!target.replaced && !target.moved_away)
        continue;
      const int error = target.existed
                            ? runStep(hooks.before_restore, restore_step, ::rename, target.backup, target.path)
                            : runStep(hooks.before_restore, restore_step, unlinkOnly, target.path, "");
      if (error != 0 && restore_failure.empty())
        restore_failure = (target.existed ? "cannot move " + target.backup + " back to " + target.path
                                          : "cannot remove " + target.path) +
                          ": " + std::strerror(error);
    }
  }
  syncFolder(directory);
  lock.reset();
  if (restore_failure.empty())
  {
    std::error_code ignored;
    std::filesystem::remove_all(staging, ignored);
  }
  if (!failure.empty())
    throw MapBuilderError(failure + (restore_failure.empty()
                                         ? " (" + set + " are left as they were)"
                                         : "; putting back " + set + " failed too (" + restore_failure +
                                               "): the earlier files are kept in " + staging));
}

}  // namespace detail
}  // namespace map_builder::core
