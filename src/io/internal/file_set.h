#pragma once

// Private to src/io: moving a set of staged files into their folder as one set (map_files.cpp's
// writeAllMapFiles()), under a lock that serialises the sets of one name across threads and processes.

#include <functional>
#include <string>
#include <vector>

namespace map_builder::core
{
namespace detail
{
/// One file of a set: `name` in the folder gets the complete file `staged`, or is removed when `staged` is "".
struct FileSetEntry
{
  std::string name;
  std::string staged;
};

/**
 * Puts `entries` in place in `directory`, in their order, all or none: under the lock
 * `<directory>/.<set_name>.lock` (FileSetLock), every target is checked (none may be a directory),
 * each existing one is kept as a hard link `<staging>/<name>.old` (or, where the file system has no
 * hard links, renamed there just before its replacement), then each staged file is renamed over its
 * target and each entry without a staged file is moved to its backup. If any step fails, every target
 * already replaced or removed gets its earlier file back (a target that did not exist is removed
 * again), so the folder holds the earlier set, and the error is thrown. `staging` must be a folder on
 * the same file system; it is removed at the end with the backups in it, unless an earlier file
 * could not be put back. Messages speak of "the <set_name> map files".
 * @throws MapBuilderError naming the file and the reason, and whether the earlier files were put back
 * (when even that fails, the message names the staging folder that keeps them).
 */
void commitFileSet(const std::string& directory, const std::string& set_name, const std::string& staging,
                   const std::vector<FileSetEntry>& entries);

/// @throws MapBuilderError naming `<directory>/<name>` when it is a directory (no file can replace it).
void checkNotDirectory(const std::string& directory, const std::string& name);

/**
 * Holds the exclusive flock() of `<directory>/.<stem>.lock` for its lifetime, and removes that file
 * when released. Waits for another holder for at most fileSetHooks().lock_timeout_seconds. On a file
 * system without locks (ENOLCK, EOPNOTSUPP) it holds the file without a lock.
 * @throws MapBuilderError naming the lock file: it cannot be made, or the wait timed out.
 */
class FileSetLock
{
public:
  FileSetLock(const std::string& directory, const std::string& stem);
  ~FileSetLock();
  FileSetLock(const FileSetLock&) = delete;
  FileSetLock& operator=(const FileSetLock&) = delete;
  const std::string& path() const { return path_; }

private:
  std::string path_;
  int fd_ = -1;
};

/// For tests: ways to make a commit fail at a chosen step.
struct FileSetHooks
{
  /// Called when a commit is about to take the lock.
  std::function<void()> before_lock;
  /// Called before each step of a commit that changes the folder or keeps a backup (a link, a
  /// rename), counted from 0; a non-zero return fails that step with this errno.
  std::function<int(int step)> before_step;
  /// Likewise before each step that puts an earlier file back after a failure.
  std::function<int(int step)> before_restore;
  /// Acts as if the file system had no hard links: each earlier file is renamed to its backup name.
  bool no_hard_links = false;
  /// How long a save waits for another one's lock before it gives up.
  double lock_timeout_seconds = 60.0;
};
/// The hooks every commit consults; set them only while no save runs.
FileSetHooks& fileSetHooks();

}  // namespace detail
}  // namespace map_builder::core
