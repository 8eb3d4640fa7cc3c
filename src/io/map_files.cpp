// The file set of one build (writeAllMapFiles()): every file checked first, all written into a
// staging folder, then moved into place together. Each format has its own file: pgm_yaml.cpp,
// png_writer.cpp, binvox_writer.cpp, octree_files.cpp.

#include "map_builder/io/map_files.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>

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

  // All files are written into a hidden staging folder beside their final place, then renamed
  // into place only when every one is complete: a failure (a full disk, a file-size limit) leaves
  // the directory as it was, including any earlier files of the same name.
  const std::string folder = directory.back() == '/' ? directory : directory + "/";
  std::string staging = folder + "." + basename + ".XXXXXX";
  if (!mkdtemp(&staging[0]))
    throw MapBuilderError("cannot write the " + basename + " map files in " + directory + ": " + std::strerror(errno));
  const std::string base = staging + "/" + basename;
  // Listed in this order; written so that the largest map, the grid, can go first.
  std::vector<std::string> names = { basename + ".pgm", basename + ".yaml", basename + ".bt", basename + ".ot" };
  const bool binvox = !maps.tiled && binvoxDimension(spec) <= MAX_BINVOX_DIM;
  if (binvox)
    names.push_back(basename + ".binvox");
  names.push_back(basename + ".png");
  try
  {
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
  }
  catch (...)
  {
    std::filesystem::remove_all(staging, error);
    throw;
  }
  std::vector<std::string> written;
  for (const std::string& name : names)
  {
    if (std::rename((staging + "/" + name).c_str(), (folder + name).c_str()) != 0)
    {
      const int rename_error = errno;
      std::filesystem::remove_all(staging, error);
      throw MapBuilderError("cannot move " + name + " into " + directory + ": " + std::strerror(rename_error));
    }
    written.push_back(folder + name);
  }
  std::filesystem::remove(staging, error);
  if (release)
    *release = BuiltMaps();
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