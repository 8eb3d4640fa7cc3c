// The file set of one build (writeAllMapFiles()): every file checked first, all written into a
// staging folder, then moved into place together, all or none (file_set.cpp). Each format has its own file:
// pgm_yaml.cpp, png_writer.cpp, binvox_writer.cpp, octree_files.cpp.

#include "map_builder/io/map_files.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "io/internal/file_set.h"
#include "io/internal/map_files_internal.h"
#include "map_builder/build/map_building.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"

namespace map_builder::core
{
void validateMapBasename(const std::string& basename)
{
  std::string reason;
  if (basename.empty())
    reason = "must not be empty";
  else if (basename == "." || basename == "..")
    reason = "must not be \".\" or \"..\"";
  else if (basename.find('/') != std::string::npos)
    reason = "must not contain '/'";
  else if (std::any_of(basename.begin(), basename.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20; }))
    reason = "must not contain NUL or other control characters";
  if (!reason.empty())
  {
    std::string shown;
    for (char c : basename)
      shown += static_cast<unsigned char>(c) < 0x20 ? '?' : c;
    throw MapBuilderError("invalid map file basename \"" + shown + "\": " + reason);
  }
}

namespace
{
/// writeAllMapFiles(); with `release` (the maps themselves), each map is freed once its files are written.
std::vector<std::string> writeMapFiles(const std::string& directory, const std::string& basename, const BuiltMaps& maps,
                                       BuiltMaps* release)
{
  validateMapBasename(basename);
  if (directory.empty())
    throw MapBuilderError("invalid output directory \"\": must not be empty");
  // A grid built in tiles has no dense grid, and so no .binvox.
  const GridSpec spec = maps.gridSpec();
  if (spec.cellCount() == 0 || (!maps.tiled && maps.grid.cells().size() != spec.cellCount()))
    throw MapBuilderError("cannot write the " + basename + " map files: the 3D grid has " +
                          std::to_string(maps.grid.cells().size()) + " cells, its spec " +
                          std::to_string(spec.cellCount()));
  detail::checkMap2d(basename + ".pgm", spec, maps.map2d);
  detail::checkOctomapPayload(basename + ".bt", maps.octomap, true);
  detail::checkOctomapPayload(basename + ".ot", maps.octomap, false);
  if (maps.octomap.resolution != spec.grid_size)
    throw MapBuilderError("cannot write " + basename + ".bt: the OctoMap's resolution " +
                          formatRoundTrip(maps.octomap.resolution) + " differs from the grid's " +
                          formatRoundTrip(spec.grid_size));

  std::error_code error;
  std::filesystem::create_directories(directory, error);
  if (error)
    throw MapBuilderError("cannot create output directory " + directory + ": " + error.message());
  if (!std::filesystem::is_directory(directory, error))
    throw MapBuilderError("output directory " + directory + " is not a directory");

  // The set as doc/contract.md promises it: every file, or a failure that leaves the folder as it was.
  std::vector<std::string> names = { basename + ".pgm", basename + ".yaml", basename + ".bt", basename + ".ot" };
  const bool binvox = !maps.tiled && binvoxDimension(spec) <= MAX_BINVOX_DIM;
  if (binvox)
    names.push_back(basename + ".binvox");
  names.push_back(basename + ".png");
  // Refused before anything is written (and again, under the lock, before anything is replaced).
  for (const std::string& name : names)
    detail::checkNotDirectory(directory, name);
  if (!binvox)
    detail::checkNotDirectory(directory, basename + ".binvox");

  // All files are written into a hidden staging folder beside their final place (so that renaming
  // them into it is atomic), and moved into place only when every one is complete.
  const std::string folder = directory.back() == '/' ? directory : directory + "/";
  std::string staging = folder + "." + basename + ".XXXXXX";
  if (!mkdtemp(&staging[0]))
    throw MapBuilderError("cannot write the " + basename + " map files in " + directory + ": " + std::strerror(errno));
  const std::string base = staging + "/" + basename;
  try
  {
    // Written so that the largest map, the grid, can go first.
    writeMapServerFiles(base, spec, maps.map2d);
    writePng(base + ".png", spec, maps.map2d);
    if (binvox)
      writeBinvox(base + ".binvox", maps.grid);
    if (release)
      release->grid = DenseGrid();
    writeOctomapFile(base + ".ot", maps.octomap, false);
    if (release)
      release->octomap.full.clear();
    writeOctomapFile(base + ".bt", maps.octomap, true);
    if (release)
      *release = BuiltMaps();
  }
  catch (...)
  {
    std::filesystem::remove_all(staging, error);
    throw;
  }

  // Moved in this order: a `.binvox` the set leaves out is no part of it, so an earlier build's goes
  // first; the `.yaml`, which map_server opens first, goes last, so that whoever sees the new `.yaml`
  // finds the rest of its set in place.
  std::vector<detail::FileSetEntry> entries;
  if (!binvox)
    entries.push_back({ basename + ".binvox", "" });
  for (const char* extension : { ".bt", ".ot", ".binvox", ".png", ".pgm", ".yaml" })
    if (binvox || std::string(extension) != ".binvox")
      entries.push_back({ basename + extension, base + extension });
  detail::commitFileSet(directory, basename, staging, entries);
  std::vector<std::string> written;
  for (const std::string& name : names)
    written.push_back(folder + name);
  return written;
}
}  // namespace

std::vector<std::string> writeAllMapFiles(const std::string& directory, const std::string& basename,
                                          const BuiltMaps& maps)
{
  return writeMapFiles(directory, basename, maps, nullptr);
}

std::vector<std::string> writeAllMapFiles(const std::string& directory, const std::string& basename, BuiltMaps&& maps)
{
  return writeMapFiles(directory, basename, maps, &maps);
}

}  // namespace map_builder::core