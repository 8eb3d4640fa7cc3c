// One load cache entry: its bytes and the inputs it checks (internal/load_cache_entry.h).

#include "loaders/internal/load_cache_entry.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include <cerrno>
#include <cstring>
#include <memory>

#include "map_builder/util/byte_io.h"
#include "map_builder/util/errors.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
constexpr char ENTRY_MAGIC[8] = { 'M', 'B', 'L', 'O', 'A', 'D', 'C', 'E' };
/// The entry layout's version; a change of the layout (or of the manifest) changes it.
constexpr std::uint32_t ENTRY_VERSION = 1;
constexpr std::size_t CHECKSUM_BYTES = 16;
constexpr std::size_t READ_CHUNK = std::size_t(1) << 20;

struct Fd
{
  int fd;
  ~Fd()
  {
    if (fd >= 0)
      ::close(fd);
  }
};

struct StateDeleter
{
  void operator()(XXH3_state_t* state) const { XXH3_freeState(state); }
};

bool isBelow(const std::string& path, const std::string& dir)
{
  return !dir.empty() && path.size() > dir.size() && path.compare(0, dir.size(), dir) == 0 && path[dir.size()] == '/';
}

void putHash(ByteWriter& out, const ContentHash& hash)
{
  out.u64(hash[0]);
  out.u64(hash[1]);
}

ContentHash getHash(ByteReader& in, const char* field)
{
  const std::uint64_t low = in.u64(field);
  return { { low, in.u64(field) } };
}

void putFolders(ByteWriter& out, const GazeboFolders& folders)
{
  out.string(folders.world_dir);
  out.strings(folders.model_dirs);
  out.strings(folders.resource_dirs);
  out.u64(folders.packages.size());
  for (const auto& [name, dir] : folders.packages)
  {
    out.string(name);
    out.string(dir);
  }
  out.strings(folders.fuel_cache_dirs);
}

GazeboFolders getFolders(ByteReader& in)
{
  GazeboFolders folders;
  folders.world_dir = in.string("a world folder");
  folders.model_dirs = in.strings("model folders");
  folders.resource_dirs = in.strings("resource folders");
  folders.packages.resize(in.count("packages", 16));
  for (auto& [name, dir] : folders.packages)
  {
    name = in.string("a package name");
    dir = in.string("a package folder");
  }
  folders.fuel_cache_dirs = in.strings("Fuel cache folders");
  return folders;
}

std::string describeDigest(const FileDigest& digest)
{
  return digest.kind == FileDigest::Kind::MISSING ? "missing"
         : digest.kind == FileDigest::Kind::FILE  ? "a file"
                                                  : "no file";
}
}  // namespace

ContentHash hashBytes(const void* data, std::size_t size)
{
  const XXH128_hash_t hash = XXH3_128bits(data, size);
  return { { hash.low64, hash.high64 } };
}

bool digestFile(const std::string& path, const FileStamp* stamp, FileDigest& digest)
{
  digest = FileDigest();
  digest.path = path;
  const FileStamp before = stampOf(path);
  if (stamp != nullptr && !(before == *stamp))
    return false;
  if (!before.exists)
    return true;
  const Fd file{ ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK) };
  struct stat info;
  if (file.fd < 0 || ::fstat(file.fd, &info) != 0)
    return false;
  if (!S_ISREG(info.st_mode))
  {
    digest.kind = FileDigest::Kind::OTHER;
    return true;
  }
  const std::unique_ptr<XXH3_state_t, StateDeleter> state(XXH3_createState());
  if (!state || XXH3_128bits_reset(state.get()) != XXH_OK)
    return false;
  std::vector<unsigned char> buffer(READ_CHUNK);
  std::uint64_t size = 0;
  for (;;)
  {
    const ssize_t n = ::read(file.fd, buffer.data(), buffer.size());
    if (n < 0 && errno == EINTR)
      continue;
    if (n < 0)
      return false;
    if (n == 0)
      break;
    XXH3_128bits_update(state.get(), buffer.data(), std::size_t(n));
    size += std::uint64_t(n);
  }
  // Bytes written while they were read would be a mix of two versions.
  if (!(stampOf(path) == before) || size != before.size)
    return false;
  const XXH128_hash_t hash = XXH3_128bits_digest(state.get());
  digest.kind = FileDigest::Kind::FILE;
  digest.size = size;
  digest.hash = { { hash.low64, hash.high64 } };
  return true;
}

std::string manifestOf(const LoadInputs& inputs, const std::string& stand_in_dir, LoadCacheManifest& manifest)
{
  manifest = LoadCacheManifest();
  manifest.stand_in_dir = stand_in_dir;
  for (const auto& [path, stamp] : inputs.files)
  {
    if (isBelow(path, stand_in_dir))
      continue;
    FileDigest digest;
    if (!digestFile(path, &stamp, digest))
      return path + " changed while it was loaded, or cannot be read";
    manifest.files.push_back(digest);
  }
  for (const RecordedResolution& resolution : inputs.resolutions)
  {
    std::size_t index = 0;
    while (index < manifest.folders.size() && !(manifest.folders[index] == *resolution.folders))
      ++index;
    if (index == manifest.folders.size())
      manifest.folders.push_back(*resolution.folders);
    manifest.resolutions.push_back(
        { index, resolution.uri, resolution.file_dir, resolution.found, resolution.searched });
  }
  return "";
}

std::string replaceAll(std::string text, const std::string& from, const std::string& to)
{
  if (from.empty() || from == to)
    return text;
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

std::string firstChange(const LoadCacheManifest& manifest, const std::string& stand_in_dir, std::size_t& files_checked)
{
  files_checked = 0;
  for (const FileDigest& recorded : manifest.files)
  {
    FileDigest now;
    if (!digestFile(recorded.path, nullptr, now))
      return recorded.path + " cannot be read";
    ++files_checked;
    if (now == recorded)
      continue;
    if (recorded.kind == FileDigest::Kind::FILE && now.kind == FileDigest::Kind::FILE)
      return recorded.path + " changed";
    if (recorded.kind == FileDigest::Kind::MISSING)
      return recorded.path + " appeared";
    return recorded.path + " was " + describeDigest(recorded) + ", is " + describeDigest(now);
  }
  // Each lookup again, in folders of the same content: the stand-ins' folder is this process's.
  const auto local = [&](const std::string& text) { return replaceAll(text, manifest.stand_in_dir, stand_in_dir); };
  std::vector<std::unique_ptr<GazeboPaths>> paths(manifest.folders.size());
  for (const LoadCacheManifest::Resolution& resolution : manifest.resolutions)
  {
    if (resolution.folders >= paths.size())
      return "its lookups name folders it does not hold";
    std::unique_ptr<GazeboPaths>& lookup = paths[resolution.folders];
    if (!lookup)
    {
      GazeboFolders folders = manifest.folders[resolution.folders];
      for (std::string& dir : folders.model_dirs)
        dir = local(dir);
      lookup = std::make_unique<GazeboPaths>(folders);
    }
    std::string searched;
    const std::string found = lookup->resolve(resolution.uri, resolution.file_dir, searched);
    if (found != local(resolution.found))
      return "'" + resolution.uri + "' now resolves to " + (found.empty() ? std::string("nothing") : found) +
             (resolution.found.empty() ? std::string(", was not found") : ", was " + local(resolution.found));
    if (found.empty() && searched != local(resolution.searched))
      return "'" + resolution.uri + "' is looked for elsewhere now";
  }
  return "";
}

std::string encodeEntry(const std::string& key, const LoadCacheManifest& manifest, const std::string& model_bytes)
{
  std::string bytes;
  bytes.reserve(key.size() + model_bytes.size() + 4096);
  ByteWriter out(bytes);
  out.bytes(ENTRY_MAGIC, sizeof(ENTRY_MAGIC));
  out.u32(ENTRY_VERSION);
  out.string(key);
  out.string(manifest.stand_in_dir);
  out.u64(manifest.files.size());
  for (const FileDigest& file : manifest.files)
  {
    out.string(file.path);
    out.u32(std::uint32_t(file.kind));
    out.u64(file.size);
    putHash(out, file.hash);
  }
  out.u64(manifest.folders.size());
  for (const GazeboFolders& folders : manifest.folders)
    putFolders(out, folders);
  out.u64(manifest.resolutions.size());
  for (const LoadCacheManifest::Resolution& resolution : manifest.resolutions)
  {
    out.u64(resolution.folders);
    out.string(resolution.uri);
    out.string(resolution.file_dir);
    out.string(resolution.found);
    out.string(resolution.searched);
  }
  out.string(model_bytes);
  putHash(out, hashBytes(bytes.data(), bytes.size()));
  return bytes;
}

DecodedEntry decodeEntry(const std::string& bytes, const std::string& key)
{
  if (bytes.size() < sizeof(ENTRY_MAGIC) + 4 + CHECKSUM_BYTES)
    throw MapBuilderError("it is truncated (" + std::to_string(bytes.size()) + " bytes)");
  const std::size_t body = bytes.size() - CHECKSUM_BYTES;
  const std::string source = "the entry";
  ByteReader tail(bytes.data() + body, CHECKSUM_BYTES, source);
  if (getHash(tail, "the checksum") != hashBytes(bytes.data(), body))
    throw MapBuilderError("its checksum does not match (corrupt or truncated)");

  ByteReader in(bytes.data(), body, source);
  if (std::memcmp(in.bytes("the magic", sizeof(ENTRY_MAGIC)), ENTRY_MAGIC, sizeof(ENTRY_MAGIC)) != 0)
    throw MapBuilderError("it is not a load cache entry");
  const std::uint32_t version = in.u32("the version");
  if (version != ENTRY_VERSION)
    throw MapBuilderError("it has another entry format (version " + std::to_string(version) + ")");
  if (in.string("the key") != key)
    throw MapBuilderError("it is the entry of another load");

  DecodedEntry entry;
  LoadCacheManifest& manifest = entry.manifest;
  manifest.stand_in_dir = in.string("the stand-ins' folder");
  manifest.files.resize(in.count("files", 8 + 4 + 8 + CHECKSUM_BYTES));
  for (FileDigest& file : manifest.files)
  {
    file.path = in.string("a file's path");
    const std::uint32_t kind = in.u32("a file's kind");
    if (kind > std::uint32_t(FileDigest::Kind::OTHER))
      in.fail("file kind " + std::to_string(kind) + " is none of 0, 1, 2");
    file.kind = FileDigest::Kind(kind);
    file.size = in.u64("a file's size");
    file.hash = getHash(in, "a file's hash");
  }
  manifest.folders.resize(in.count("folder lists", 5 * 8));
  for (GazeboFolders& folders : manifest.folders)
    folders = getFolders(in);
  manifest.resolutions.resize(in.count("lookups", 5 * 8));
  for (LoadCacheManifest::Resolution& resolution : manifest.resolutions)
  {
    resolution.folders = std::size_t(in.u64("a lookup's folders"));
    resolution.uri = in.string("a lookup's URI");
    resolution.file_dir = in.string("a lookup's folder");
    resolution.found = in.string("a lookup's result");
    resolution.searched = in.string("a lookup's search");
  }
  const std::size_t model_size = std::size_t(in.u64("the model"));
  entry.model_offset = body - in.left();
  in.bytes("the model", model_size);
  entry.model_size = model_size;
  if (in.left() != 0)
    in.fail(std::to_string(in.left()) + " bytes after the model");
  return entry;
}

}  // namespace detail
}  // namespace map_builder::core
