// The load cache (load_cache.h): the key, the lookup, the store and the eviction. The bytes of an
// entry and the inputs it checks are load_cache_entry.cpp; what the loaders report reading is
// load_inputs.cpp.

#include "map_builder/loaders/load_cache.h"

#include <elf.h>
#include <fcntl.h>
#include <link.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <vector>

#include "loaders/gazebo/internal/gazebo_paths.h"
#include "loaders/internal/load_cache_entry.h"
#include "loaders/internal/load_inputs.h"
#include "loaders/internal/loaders_internal.h"
#include "map_builder/io/loaded_model_codec.h"
#include "map_builder/util/atomic_file.h"
#include "map_builder/util/byte_io.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"
#include "map_builder/util/timing.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// An entry is `<32 hex digits of its key's hash>.load`.
constexpr const char* ENTRY_SUFFIX = ".load";
constexpr std::size_t ENTRY_STEM_LENGTH = 32;
/// A writer's temporary file (`.<entry>.XXXXXX`) this old is left by a writer that died: removed.
constexpr std::chrono::hours STALE_TEMPORARY_AGE{ 1 };
constexpr std::uint64_t MIB = std::uint64_t(1) << 20;

/// The environment variables the loaders' lookups read (gazebo_paths.cpp, fuel_cache.cpp, ros_packages.cpp).
const char* const KEY_VARIABLES[] = { "HOME",
                                      "GAZEBO_MODEL_PATH",
                                      "GAZEBO_RESOURCE_PATH",
                                      "SDF_PATH",
                                      "ROS_PACKAGE_PATH",
                                      "GZ_FUEL_CACHE_PATH",
                                      "IGN_FUEL_CACHE_PATH" };

/// The libraries whose parsing decides a loaded model, besides map_builder's own (matched by file name).
const char* const PARSER_LIBRARIES[] = { "libsdformat",  "libassimp",        "libCoin",    "libgdal",
                                         "libfreeimage", "liburdfdom_model", "libtinyxml", "libignition-math" };

std::string hex(const unsigned char* bytes, std::size_t size)
{
  static const char DIGITS[] = "0123456789abcdef";
  std::string text;
  for (std::size_t i = 0; i < size; ++i)
  {
    text += DIGITS[bytes[i] >> 4];
    text += DIGITS[bytes[i] & 15];
  }
  return text;
}

std::string hex(const detail::ContentHash& hash)
{
  unsigned char bytes[16];
  for (int b = 0; b < 8; ++b)
  {
    bytes[b] = (unsigned char)(hash[1] >> (56 - 8 * b));
    bytes[8 + b] = (unsigned char)(hash[0] >> (56 - 8 * b));
  }
  return hex(bytes, sizeof(bytes));
}

/// The GNU build ID of a loaded object (ld --build-id, the default of Debian's toolchain), or "".
std::string buildId(const dl_phdr_info& info)
{
  for (int h = 0; h < info.dlpi_phnum; ++h)
  {
    const ElfW(Phdr)& header = info.dlpi_phdr[h];
    if (header.p_type != PT_NOTE)
      continue;
    const unsigned char* at = reinterpret_cast<const unsigned char*>(info.dlpi_addr + header.p_vaddr);
    const unsigned char* end = at + header.p_memsz;
    while (at + sizeof(ElfW(Nhdr)) <= end)
    {
      ElfW(Nhdr) note;
      std::memcpy(&note, at, sizeof(note));
      const unsigned char* name = at + sizeof(note);
      const unsigned char* desc = name + ((note.n_namesz + 3) & ~3u);
      const unsigned char* next = desc + ((note.n_descsz + 3) & ~3u);
      if (next > end)
        break;
      if (note.n_type == NT_GNU_BUILD_ID && note.n_namesz == 4 && std::memcmp(name, "GNU", 4) == 0)
        return hex(desc, note.n_descsz);
      at = next;
    }
  }
  return "";
}

bool holds(const dl_phdr_info& info, const void* address)
{
  const auto wanted = reinterpret_cast<ElfW(Addr)>(address);
  for (int h = 0; h < info.dlpi_phnum; ++h)
  {
    const ElfW(Phdr)& header = info.dlpi_phdr[h];
    const ElfW(Addr) begin = info.dlpi_addr + header.p_vaddr;
    if (header.p_type == PT_LOAD && wanted >= begin && wanted < begin + header.p_memsz)
      return true;
  }
  return false;
}

/**
 * What built this process's loaders: the build IDs of the objects that hold map_builder's loaders
 * and geometry and of the parser libraries, so that a rebuilt map_builder or an upgraded sdformat,
 * assimp, ... never reads an entry of the old one. An object without a build ID counts by its
 * bytes.
 */
const std::string& ownBuildIdentity()
{
  static const std::string identity = []
  {
    struct Search
    {
      std::vector<const void*> own;
      std::vector<std::string> found;
    } search;
    search.own = { reinterpret_cast<const void*>(&loadModel), reinterpret_cast<const void*>(&poseFromXYZRPY) };
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void* data)
        {
          auto& search = *static_cast<Search*>(data);
          const std::string file = info->dlpi_name != nullptr && *info->dlpi_name ? info->dlpi_name : "";
          const std::string name = fs::path(file.empty() ? "(program)" : file).filename().string();
          bool wanted = std::any_of(search.own.begin(), search.own.end(),
                                    [info](const void* address) { return holds(*info, address); });
          for (const char* library : PARSER_LIBRARIES)
            wanted = wanted || name.compare(0, std::strlen(library), library) == 0;
          if (!wanted)
            return 0;
          std::string id = buildId(*info);
          if (id.empty())
          {
            detail::FileDigest digest;
            const std::string path = file.empty() ? fs::read_symlink("/proc/self/exe").string() : file;
            id = detail::digestFile(path, nullptr, digest) ? "bytes " + hex(digest.hash) : "unknown";
          }
          search.found.push_back(name + "=" + id);
          return 0;
        },
        &search);
    std::sort(search.found.begin(), search.found.end());
    search.found.erase(std::unique(search.found.begin(), search.found.end()), search.found.end());
    std::string joined;
    for (const std::string& part : search.found)
      joined += part + ";";
    return joined;
  }();
  return identity;
}

/// The load worker keys its entries as the process that started it does (setLoadCacheIdentity()).
std::mutex identity_mutex;
std::string identity_override;

std::string buildIdentity()
{
  const std::lock_guard<std::mutex> lock(identity_mutex);
  return identity_override.empty() ? ownBuildIdentity() : identity_override;
}

/// Everything besides the files that decides loadModel(path, placement, options), as bytes. A new
/// ModelLoadOptions field that can change the model joins it (one that only changes how fast it
/// loads need not).
std::string cacheKey(const std::string& path, const ModelPlacement& placement, const ModelLoadOptions& options)
{
  std::string key;
  ByteWriter out(key);
  out.string("map_builder load cache key");
  out.u32(LOADED_MODEL_CODEC_VERSION);
  out.string(buildIdentity());
  out.string(path);
  std::error_code error;
  out.string(fs::absolute(path, error).lexically_normal().string());
  for (double value : placement.pose)
    out.f64(value);
  out.f64(placement.scale);
  out.strings(options.exclude_models);
  out.string(toString(options.geometry_source));
  out.u32(options.strict_world ? 1 : 0);
  for (const char* name : KEY_VARIABLES)
  {
    const char* value = std::getenv(name);
    out.string(name);
    out.u32(value != nullptr ? 1 : 0);
    out.string(value != nullptr ? value : "");
  }
  return key;
}

std::string megabytes(std::uint64_t bytes)
{
  return formatSignificant(double(bytes) / double(MIB), 3) + " MiB";
}

/// The bytes of the entry file, or nullopt with `miss` saying why there is none to use.
std::optional<std::string> readEntry(const std::string& path, std::uint64_t max_bytes, std::string& miss)
{
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0)
  {
    miss = errno == ENOENT ? "no entry" : "the entry cannot be opened: " + std::string(std::strerror(errno));
    return std::nullopt;
  }
  std::string bytes;
  struct stat info;
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode))
    miss = "the entry is no regular file";
  else if (std::uint64_t(info.st_size) > max_bytes)
    miss = "the entry is larger than load_cache_max_mb";
  else
  {
    bytes.resize(std::size_t(info.st_size));
    std::size_t done = 0;
    while (done < bytes.size())
    {
      const ssize_t n = ::read(fd, &bytes[done], bytes.size() - done);
      if (n < 0 && errno == EINTR)
        continue;
      if (n <= 0)
        break;
      done += std::size_t(n);
    }
    if (done != bytes.size())
      miss = "the entry cannot be read whole";
  }
  ::close(fd);
  if (!miss.empty())
    return std::nullopt;
  return bytes;
}

/// The model of the entry at `path` when it is whole, of this load, and every input it lists holds.
std::optional<LoadedModel> lookUp(const std::string& path, const std::string& key, std::uint64_t max_bytes,
                                  std::size_t& files_checked, std::string& miss)
{
  const std::optional<std::string> bytes = readEntry(path, max_bytes, miss);
  if (!bytes)
    return std::nullopt;
  try
  {
    const detail::DecodedEntry entry = detail::decodeEntry(*bytes, key);
    const std::string stand_in = entry.manifest.stand_in_dir.empty() ? "" : detail::standInModelDir();
    miss = detail::firstChange(entry.manifest, stand_in, files_checked);
    if (!miss.empty())
      return std::nullopt;
    LoadedModel model = decodeLoadedModel(bytes->data() + entry.model_offset, entry.model_size, "the entry's model");
    for (std::string& warning : model.warnings)
      warning = detail::replaceAll(warning, entry.manifest.stand_in_dir, stand_in);
    return model;
  }
  catch (const std::exception& e)  // the core's refusals, and bad_alloc: an entry never fails a load
  {
    miss = std::string("the entry is not usable: ") + e.what();
    return std::nullopt;
  }
}

bool isEntryName(const std::string& name)
{
  const std::size_t suffix = std::strlen(ENTRY_SUFFIX);
  return name.size() == ENTRY_STEM_LENGTH + suffix && name.compare(ENTRY_STEM_LENGTH, suffix, ENTRY_SUFFIX) == 0 &&
         name.find_first_not_of("0123456789abcdef") == ENTRY_STEM_LENGTH;
}

/// Removes the least recently used entries until the folder's entries fit `max_bytes`, never `keep`.
void evict(const std::string& dir, std::uint64_t max_bytes, const std::string& keep)
{
  struct Entry
  {
    fs::file_time_type used;
    std::uint64_t size;
    fs::path path;
  };
  std::vector<Entry> entries;
  std::uint64_t total = 0;
  std::error_code error;
  const fs::file_time_type now = fs::file_time_type::clock::now();
  for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error))
  {
    const std::string name = it->path().filename().string();
    std::error_code ignored;
    const fs::file_time_type written = fs::last_write_time(it->path(), ignored);
    if (ignored || !it->is_regular_file(ignored))
      continue;
    // A temporary file of a writer that died long ago (a live writer's is seconds old).
    if (name.size() > 1 && name[0] == '.' && name.find(ENTRY_SUFFIX) != std::string::npos)
    {
      if (now - written > STALE_TEMPORARY_AGE)
        fs::remove(it->path(), ignored);
      continue;
    }
    if (!isEntryName(name))
      continue;
    const std::uint64_t size = it->file_size(ignored);
    entries.push_back({ written, size, it->path() });
    total += size;
  }
  if (total <= max_bytes)
    return;
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.used != b.used ? a.used < b.used : a.path < b.path; });
  for (const Entry& entry : entries)
  {
    if (total <= max_bytes)
      break;
    if (entry.path == keep)
      continue;
    std::error_code ignored;
    if (fs::remove(entry.path, ignored) || !fs::exists(entry.path, ignored))
      total -= std::min(total, entry.size);
  }
}

/// Writes the entry and evicts; returns what happened, for the load log.
std::string store(const std::string& dir, const std::string& path, const std::string& bytes, std::uint64_t max_bytes)
{
  if (bytes.size() > max_bytes)
    return "not stored: the entry of " + megabytes(bytes.size()) + " is larger than load_cache_max_mb";
  std::error_code error;
  fs::create_directories(dir, error);
  if (error)
    return "not stored: cannot create " + dir + ": " + error.message();
  try
  {
    writeFileAtomically(path, bytes);
  }
  catch (const MapBuilderError& e)
  {
    return std::string("not stored: ") + e.what();
  }
  evict(dir, max_bytes, path);
  return "stored " + megabytes(bytes.size());
}

void addCacheStage(LoadedModel& model, double seconds, const std::string& detail)
{
  model.stages.push_back({ "cache", seconds, detail });
  model.load_seconds += seconds;
}

}  // namespace

LoadCacheSettings LoadCacheSettings::off()
{
  LoadCacheSettings settings;
  settings.enabled = false;
  return settings;
}

void LoadCacheSettings::validate() const
{
  if (max_mb < 1 || max_mb > MAX_LOAD_CACHE_MAX_MB)
    throw ParameterError("invalid parameter load_cache_max_mb = " + std::to_string(max_mb) + ": must be 1 to " +
                         std::to_string(MAX_LOAD_CACHE_MAX_MB) + " (MiB)");
}

std::string defaultLoadCacheDirectory()
{
  const std::string xdg = detail::environmentVariable("XDG_CACHE_HOME");
  if (!xdg.empty() && xdg[0] == '/')  // the XDG specification ignores a relative value
    return xdg + "/map_builder/load_cache";
  const std::string ros_home = detail::environmentVariable("ROS_HOME");
  if (!ros_home.empty() && ros_home[0] == '/')
    return ros_home + "/map_builder/load_cache";
  const std::string home = detail::environmentVariable("HOME");
  if (!home.empty())
    return home + "/.cache/map_builder/load_cache";
  return "";
}

namespace
{
/// Where a load's entry lives and, when it is trusted now, the model it holds.
struct CacheLookup
{
  std::string dir;  ///< "" when there is no folder for the cache
  std::uint64_t max_bytes = 0;
  std::string key;
  std::string entry;
  std::optional<LoadedModel> hit;
  std::string miss;  ///< why it missed
};

CacheLookup lookUpLoad(const std::string& path, const ModelPlacement& placement, const ModelLoadOptions& options,
                       const LoadCacheSettings& cache, Clock::time_point start)
{
  CacheLookup lookup;
  lookup.dir = cache.directory.empty() ? defaultLoadCacheDirectory() : cache.directory;
  if (lookup.dir.empty())
    return lookup;
  lookup.max_bytes = std::uint64_t(std::clamp(cache.max_mb, std::int64_t(1), MAX_LOAD_CACHE_MAX_MB)) * MIB;
  lookup.key = cacheKey(path, placement, options);
  lookup.entry =
      (fs::path(lookup.dir) / (hex(detail::hashBytes(lookup.key.data(), lookup.key.size())) + ENTRY_SUFFIX)).string();
  std::size_t files_checked = 0;
  lookup.hit = lookUp(lookup.entry, lookup.key, lookup.max_bytes, files_checked, lookup.miss);
  if (lookup.hit)
  {
    // Used now: the eviction removes the least recently used entries first.
    ::utimensat(AT_FDCWD, lookup.entry.c_str(), nullptr, 0);
    const double seconds = secondsSince(start);
    lookup.hit->stages = { { "cache", seconds,
                             "hit: " + std::to_string(files_checked) + " file" + (files_checked == 1 ? "" : "s") +
                                 " unchanged" } };
    lookup.hit->load_seconds = seconds;
  }
  return lookup;
}
}  // namespace

namespace detail
{
std::string loadCacheIdentity()
{
  return buildIdentity();
}

void setLoadCacheIdentity(const std::string& identity)
{
  const std::lock_guard<std::mutex> lock(identity_mutex);
  identity_override = identity;
}
}  // namespace detail

std::optional<LoadedModel> loadFromCacheOnly(const std::string& path, const ModelPlacement& placement,
                                             const ModelLoadOptions& options, const LoadCacheSettings& cache)
{
  if (!cache.enabled)
    return std::nullopt;
  return lookUpLoad(path, placement, options, cache, Clock::now()).hit;
}

LoadedModel loadModelCached(const std::string& path, const ModelPlacement& placement, const ModelLoadOptions& options,
                            const LoadCacheSettings& cache)
{
  if (!cache.enabled)
    return loadModel(path, placement, options);
  const Clock::time_point start = Clock::now();
  CacheLookup lookup = lookUpLoad(path, placement, options, cache, start);
  if (lookup.dir.empty())
  {
    LoadedModel model = loadModel(path, placement, options);
    addCacheStage(model, 0.0, "off: no folder for it (XDG_CACHE_HOME, ROS_HOME and HOME are unset)");
    return model;
  }
  if (lookup.hit)
    return *std::move(lookup.hit);
  const std::string& dir = lookup.dir;
  const std::string& key = lookup.key;
  const std::string& entry = lookup.entry;
  const std::string& miss = lookup.miss;
  const std::uint64_t max_bytes = lookup.max_bytes;
  const double lookup_seconds = secondsSince(start);

  LoadedModel model;
  detail::LoadInputs inputs;
  {
    const detail::LoadInputsRecording recording;
    model = loadModel(path, placement, options);
    inputs = recording.inputs();
  }
  const Clock::time_point stored = Clock::now();
  std::string outcome = "miss: " + miss;
  if (!inputs.uncacheable.empty())
    outcome = "bypassed: " + inputs.uncacheable.front();
  else
  {
    try
    {
      detail::LoadCacheManifest manifest;
      const std::string stand_in = inputs.resolutions.empty() ? "" : detail::standInModelDir();
      const std::string unkept = detail::manifestOf(inputs, stand_in, manifest);
      if (!unkept.empty())
        outcome += "; not stored: " + unkept;
      else
        outcome += "; " + store(dir, entry, detail::encodeEntry(key, manifest, encodeLoadedModel(model)), max_bytes);
    }
    catch (const std::exception& e)  // out of memory for the entry's bytes: the model itself is loaded
    {
      outcome += std::string("; not stored: ") + e.what();
    }
  }
  addCacheStage(model, lookup_seconds + secondsSince(stored), outcome);
  return model;
}

}  // namespace map_builder::core
