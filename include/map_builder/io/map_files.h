#pragma once

#include <octomap/OcTree.h>

#include <cstdint>
#include <string>
#include <vector>

#include "map_builder/geometry/dense_grid.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/octomap/octomap_conversion.h"

namespace map_builder::core
{
struct BuiltMaps;

/**
 * Writes `<base>.pgm` and `<base>.yaml` exactly as map_server's map_saver does for a map with
 * only free and occupied cells: binary P5 PGM, 254 free, 0 occupied (205 would be unknown), the
 * top image row is the grid's highest y row; the YAML names the image relative to itself, with
 * resolution g, origin [origin_x, origin_y, 0.0], negate 0, occupied_thresh 0.65,
 * free_thresh 0.196. Each file is written to a temporary name and renamed into place.
 * @param map2d NX*NY bytes, non-zero occupied, doc/contract.md section 1 row order.
 * @returns the two paths written. @throws MapBuilderError naming the file and the reason.
 */
std::vector<std::string> writeMapServerFiles(const std::string& base, const GridSpec& spec,
                                             const std::vector<std::uint8_t>& map2d);

/**
 * Writes an OctoMap file: `.bt` (binary, free/occupied) when `binary`, else `.ot` (full), to a
 * temporary name then renamed. Byte for byte what OcTree::writeBinaryConst() / write() give,
 * except that the header's `res` has full precision (OctoMap rounds it to 6 digits) and nothing
 * is printed. @throws MapBuilderError naming the file and the reason.
 */
void writeOctomapFile(const std::string& path, const octomap::OcTree& tree, bool binary);

/**
 * Writes an OctoMap file from a serialised tree (serializeOctomap()): the same header as the
 * overload above (id OcTree, size = node_count, res = resolution in full precision), then
 * `payload.binary` (`.bt`, when `binary`) or `payload.full` (`.ot`); an `.ot` of a payload without
 * `full` is written from `binary` (expandFullStream()), a piece at a time. Written atomically; the
 * bytes go to the file as they are, never gathered in memory first.
 * @throws MapBuilderError naming the file: a payload inconsistent with its node count, or a write failure.
 */
void writeOctomapFile(const std::string& path, const OctomapPayload& payload, bool binary);

/// Largest edge of the cube a `.binvox` file may have (its padding costs ~2 bytes per 255 cells).
constexpr int MAX_BINVOX_DIM = 2048;

/// The binvox cube edge D = max(NX, NY, NZ) for `spec` (binvox grids are cubic).
int binvoxDimension(const GridSpec& spec);

/**
 * Writes the dense grid as a binvox 1 file (Patrick Min's format, read by octomap's binvox2bt):
 * header `#binvox 1`, `dim D D D`, `translate` = gridMin(), `scale` = D*g, `data`, then
 * (value, count 1..255) byte pairs. Voxel (x, y, z) = cell (i, j, k) has binvox index
 * x*D*D + z*D + y (y fastest, then z, then x), so voxel (x, y, z) spans
 * translate + [x, x+1]*g etc. and one voxel is one cell. The cube is D = binvoxDimension() on
 * each side; cells beyond NX, NY or NZ are written empty. Written atomically, the runs streamed to
 * the file as they are encoded.
 * @throws MapBuilderError naming the file: D > MAX_BINVOX_DIM, or a write failure.
 */
void writeBinvox(const std::string& path, const DenseGrid& grid);

/**
 * Writes the 2D map as an 8-bit grayscale PNG with the PGM's pixels: 254 free, 0 occupied, top
 * row = highest y. Written atomically.
 * @param map2d NX*NY bytes, non-zero occupied, doc/contract.md section 1 row order.
 * @throws MapBuilderError naming the file and the reason.
 */
void writePng(const std::string& path, const GridSpec& spec, const std::vector<std::uint8_t>& map2d);

/**
 * Checks a base file name for writeAllMapFiles(): non-empty, no '/', not "." or "..", no NUL or
 * other control character. @throws MapBuilderError naming the basename and the reason.
 */
void validateMapBasename(const std::string& basename);

/**
 * Writes every map of one build into `directory` (created with its parents if missing):
 * `<basename>.pgm` + `.yaml` (map_server), `.bt` and `.ot` (OctoMap, from `maps.octomap`), `.binvox` (dense grid;
 * left out when binvoxDimension() > MAX_BINVOX_DIM or the maps were built in tiles) and `.png` (2D map).
 * All or nothing (doc/contract.md, `save_map`): everything is checked, then every file written to a hidden staging
 * folder in `directory`, then, under the lock `<directory>/.<basename>.lock` (an flock(), the file removed again),
 * the files are renamed into place; an earlier `<basename>.binvox` that the new set leaves out is removed with them.
 * If any step fails, the files of the earlier set are put back as they were and nothing of the new set or the
 * staging is left. Saves of one basename into one directory, from threads or processes, take their turns.
 * @returns the paths written, in that order.
 * @throws MapBuilderError naming the basename, the directory or the file, and the reason.
 */
std::vector<std::string> writeAllMapFiles(const std::string& directory, const std::string& basename,
                                          const BuiltMaps& maps);

/**
 * writeAllMapFiles() for maps the caller needs no more (a command-line build): each map is freed as
 * soon as its last file is written — the dense grid after the `.binvox`, then the full payload, the
 * rest once every file is staged (before the files are moved into place) — so the memory held falls
 * as the files are made. `maps` is left empty (after an exception, partly freed).
 */
std::vector<std::string> writeAllMapFiles(const std::string& directory, const std::string& basename, BuiltMaps&& maps);

}  // namespace map_builder::core