#pragma once

// Private to src/loaders: what a load read, reported by the loaders as they read it, for the load
// cache (load_cache.cpp), which keys an entry by the content of these files and makes these URI
// lookups again before it trusts the entry. Every loader calls the record functions where it reads
// a file or resolves a URI; they cost one atomic load while nothing records.

#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "loaders/gazebo/internal/gazebo_paths.h"

namespace map_builder::core
{
namespace detail
{
/// One URI lookup of a load (GazeboPaths::resolve(), which the SDF and URDF loaders share).
struct RecordedResolution
{
  std::shared_ptr<const GazeboFolders> folders;  ///< the folders searched
  std::string uri;
  std::string file_dir;
  std::string found;     ///< the path found, "" for none
  std::string searched;  ///< where it looked, for a failed lookup (its warning quotes it)

  bool operator<(const RecordedResolution& other) const
  {
    return std::tie(folders, uri, file_dir) < std::tie(other.folders, other.uri, other.file_dir);
  }
};

/// A file as it was when a loader first reported it: to tell whether it changed while it was loaded.
struct FileStamp
{
  bool exists = false;
  std::uint64_t size = 0;
  std::int64_t mtime_ns = 0;
  std::uint64_t inode = 0;

  bool operator==(const FileStamp& other) const
  {
    return exists == other.exists && size == other.size && mtime_ns == other.mtime_ns && inode == other.inode;
  }
};

/// stat(2) of `path` as a FileStamp (`exists` false when there is nothing to stat).
FileStamp stampOf(const std::string& path);

/// What one load depended on besides its arguments and the environment.
struct LoadInputs
{
  /// Absolute, lexically normal paths of the files read, each stamped when first reported. A path
  /// that does not exist (an unresolved include's target, say) is kept: it must stay missing.
  std::map<std::string, FileStamp> files;
  std::set<RecordedResolution> resolutions;
  /// Why the result cannot be reproduced from the above (e.g. xacro, which reads files of its own): no entry is kept.
  std::vector<std::string> uncacheable;
};

/**
 * While it lives, every file read and every URI resolved in this process is recorded into it, on
 * any thread, so that a loader that works in parallel has nothing to hand on. Recordings may
 * overlap (two loads at once): each then also holds the other's reads, which can only make its
 * cache entry miss more often, never hold a stale result.
 */
class LoadInputsRecording
{
public:
  LoadInputsRecording();
  ~LoadInputsRecording();
  LoadInputsRecording(const LoadInputsRecording&) = delete;
  LoadInputsRecording& operator=(const LoadInputsRecording&) = delete;

  /// What was recorded so far.
  LoadInputs inputs() const;

private:
  friend void recordFileRead(const std::string& path);
  friend void recordResolution(const RecordedResolution& resolution);
  friend void recordUncacheable(const std::string& reason);
  LoadInputs inputs_;
};

/// The loaders read (or tried to read) `path`: its content is part of the result. Reported before the read.
void recordFileRead(const std::string& path);

/// Called with every path recordFileRead() gets, on the thread that reads it.
using FileReadObserver = void (*)(const std::string& path);
/// The load worker's: it tells its parent which file it opened last, for the message if it dies in it.
/// nullptr (the default) observes nothing.
void setFileReadObserver(FileReadObserver observer);

/// The loaders resolved a URI as `resolution` says: the lookup must give the same answer again.
void recordResolution(const RecordedResolution& resolution);

/// The result depends on more than the loaders can list (`reason` says what): the load is not cached.
void recordUncacheable(const std::string& reason);

}  // namespace detail
}  // namespace map_builder::core
