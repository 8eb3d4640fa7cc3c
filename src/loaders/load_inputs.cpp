// What a load read, as the loaders report it (internal/load_inputs.h).

#include "loaders/internal/load_inputs.h"

#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <mutex>

namespace map_builder::core
{
namespace detail
{
namespace
{
std::mutex& recordingsMutex()
{
  static std::mutex mutex;
  return mutex;
}

/// The recordings alive now; guarded by recordingsMutex().
std::vector<LoadInputsRecording*>& recordings()
{
  static std::vector<LoadInputsRecording*> active;
  return active;
}

/// recordings().size(), read without the lock so that a load nobody records pays nothing.
std::atomic<std::size_t> recording_count{ 0 };

std::string normalPath(const std::string& path)
{
  std::error_code error;
  const std::filesystem::path absolute = std::filesystem::absolute(path, error);
  return (error ? std::filesystem::path(path) : absolute).lexically_normal().string();
}
}  // namespace

FileStamp stampOf(const std::string& path)
{
  FileStamp stamp;
  struct stat info;
  if (::stat(path.c_str(), &info) != 0)
    return stamp;
  stamp.exists = true;
  stamp.size = std::uint64_t(info.st_size);
  stamp.mtime_ns = std::int64_t(info.st_mtim.tv_sec) * 1000000000 + info.st_mtim.tv_nsec;
  stamp.inode = std::uint64_t(info.st_ino);
  return stamp;
}

LoadInputsRecording::LoadInputsRecording()
{
  const std::lock_guard<std::mutex> lock(recordingsMutex());
  recordings().push_back(this);
  recording_count = recordings().size();
}

LoadInputsRecording::~LoadInputsRecording()
{
  const std::lock_guard<std::mutex> lock(recordingsMutex());
  std::vector<LoadInputsRecording*>& active = recordings();
  active.erase(std::remove(active.begin(), active.end(), this), active.end());
  recording_count = active.size();
}

LoadInputs LoadInputsRecording::inputs() const
{
  const std::lock_guard<std::mutex> lock(recordingsMutex());
  return inputs_;
}

namespace
{
std::atomic<FileReadObserver> file_read_observer{ nullptr };
}  // namespace

void setFileReadObserver(FileReadObserver observer)
{
  file_read_observer = observer;
}

void recordFileRead(const std::string& path)
{
  if (const FileReadObserver observer = file_read_observer.load(); observer != nullptr && !path.empty())
    observer(path);
  if (recording_count == 0 || path.empty())
    return;
  const std::string normal = normalPath(path);
  const FileStamp stamp = stampOf(normal);
  const std::lock_guard<std::mutex> lock(recordingsMutex());
  for (LoadInputsRecording* recording : recordings())
    recording->inputs_.files.emplace(normal, stamp);  // the first report's stamp stays
}

void recordResolution(const RecordedResolution& resolution)
{
  if (recording_count == 0)
    return;
  const std::lock_guard<std::mutex> lock(recordingsMutex());
  for (LoadInputsRecording* recording : recordings())
    recording->inputs_.resolutions.insert(resolution);
}

void recordUncacheable(const std::string& reason)
{
  if (recording_count == 0)
    return;
  const std::lock_guard<std::mutex> lock(recordingsMutex());
  for (LoadInputsRecording* recording : recordings())
    if (std::find(recording->inputs_.uncacheable.begin(), recording->inputs_.uncacheable.end(), reason) ==
        recording->inputs_.uncacheable.end())
      recording->inputs_.uncacheable.push_back(reason);
}

}  // namespace detail
}  // namespace map_builder::core
