#pragma once

// Private to src/loaders: one load cache entry — its bytes, and the inputs it must find unchanged
// before it is trusted (the file format is in doc/costs.md, "The load cache"). The lookup, the store
// and the eviction are load_cache.cpp.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "loaders/gazebo/internal/gazebo_paths.h"
#include "loaders/internal/load_inputs.h"

namespace map_builder::core
{
namespace detail
{
/// XXH3-128 of some bytes: low, high.
using ContentHash = std::array<std::uint64_t, 2>;

/// XXH3-128 of `size` bytes at `data`.
ContentHash hashBytes(const void* data, std::size_t size);

/// A file's content as a load read it.
struct FileDigest
{
  enum class Kind : std::uint8_t
  {
    MISSING = 0,  ///< nothing at the path: it must stay so
    FILE = 1,     ///< a regular file: `size` and `hash` of its bytes
    OTHER = 2,    ///< a folder or anything else that is no regular file
  };
  std::string path;
  Kind kind = Kind::MISSING;
  std::uint64_t size = 0;
  ContentHash hash{ { 0, 0 } };

  bool operator==(const FileDigest& other) const
  {
    return path == other.path && kind == other.kind && size == other.size && hash == other.hash;
  }
};

/**
 * The digest of `path` now, its bytes read through once. `stamp`, when given, is how the file was
 * when the load first reported it: a file whose stat differs then, or changes while it is read
 * here, gives false (its bytes may not be the ones the load read). An unreadable file gives false too.
 */
bool digestFile(const std::string& path, const FileStamp* stamp, FileDigest& digest);

/// What an entry must find as it was: the files the load read and the lookups it made.
struct LoadCacheManifest
{
  /// standInModelDir() of the process that stored the entry: the folder of Gazebo's stand-in
  /// models differs per process, and where it appears (folder lists, lookups, warnings) the
  /// reader puts its own.
  std::string stand_in_dir;
  std::vector<FileDigest> files;
  std::vector<GazeboFolders> folders;
  struct Resolution
  {
    std::size_t folders = 0;  ///< index into `folders`
    std::string uri;
    std::string file_dir;
    std::string found;
    std::string searched;
  };
  std::vector<Resolution> resolutions;
};

/**
 * The manifest of `inputs`, every file digested now. Files below `stand_in_dir` are left out (their
 * content is written by map_builder itself).
 * @returns "" or why no entry can be kept: a file that changed while it was loaded, or that cannot be read.
 */
std::string manifestOf(const LoadInputs& inputs, const std::string& stand_in_dir, LoadCacheManifest& manifest);

/**
 * The first input of `manifest` that is not as it was, in words for the load log (e.g.
 * "/w/models/chair/model.sdf changed", "model://chair now resolves to /w2/chair"), or "" when
 * every one holds. `stand_in_dir` is this process's standInModelDir(). `files_checked` counts the
 * files digested.
 */
std::string firstChange(const LoadCacheManifest& manifest, const std::string& stand_in_dir, std::size_t& files_checked);

/// `text` with every `from` replaced by `to` (the stand-in folder of another process by this one's).
std::string replaceAll(std::string text, const std::string& from, const std::string& to);

/// The bytes of an entry: magic, version, key, manifest, the encoded model, then a checksum of all before it.
std::string encodeEntry(const std::string& key, const LoadCacheManifest& manifest, const std::string& model_bytes);

/// A decoded entry: its manifest, and where the encoded model lies in the entry's bytes.
struct DecodedEntry
{
  LoadCacheManifest manifest;
  std::size_t model_offset = 0;
  std::size_t model_size = 0;
};

/**
 * Checks and decodes an entry's bytes: length, checksum, magic, version, then that it is the entry
 * of `key` (another key's entry under this name is foreign), then the manifest's fields.
 * @throws MapBuilderError with the reason, in words for the load log ("its checksum does not match
 *         (corrupt or truncated)", "written by another entry format (version 3)", "the entry of another load").
 */
DecodedEntry decodeEntry(const std::string& bytes, const std::string& key);

/**
 * The build identity load cache keys hold: the build IDs of map_builder's loaders and of the parser
 * libraries in this process. In a build whose loaders are linked statically, the load worker and the
 * program that starts it are two objects of one build; the worker takes its parent's identity
 * (setLoadCacheIdentity(), from the request), so that what one stores the other finds.
 */
std::string loadCacheIdentity();
void setLoadCacheIdentity(const std::string& identity);

}  // namespace detail
}  // namespace map_builder::core
