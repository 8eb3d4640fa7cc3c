#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "map_builder/geometry/grid_spec.h"

namespace map_builder::core
{
/// Local calendar time stored in an archive header (doc/contract.md section 5).
struct ArchiveTime
{
  std::uint16_t year = 1970, month = 1, day = 1, hour = 0, minute = 0, second = 0;
  /// "YYYY-MM-DD HH:MM:SS".
  std::string toString() const;
  /// Seconds since the Unix epoch, interpreting the fields as local time.
  double toUnixSeconds() const;
};

/// The local system time now.
ArchiveTime archiveTimeNow();

/// One `.map` file's content (doc/contract.md section 5).
struct ProbabilityArchive
{
  std::string model_name;  ///< ASCII, no NUL, shorter than 256 bytes
  ArchiveTime time;
  GridSpec spec;
  std::vector<double> probability;  ///< spec.cellCount() values in [0, 1], doc/contract.md section 1 order
};

/// `<name>` with every byte outside A-Z a-z 0-9 - _ . replaced by '_' (doc/contract.md section 5).
std::string sanitizeModelName(const std::string& name);

/// Serialises to the exact byte layout of doc/contract.md section 5 (little-endian on any host).
/// @throws ArchiveError if the content is not valid (name, grid, count, probability range).
std::string encodeArchive(const ProbabilityArchive& archive);

/**
 * Parses and validates bytes in the doc/contract.md section 5 layout.
 * @param source the file name used in error messages.
 * @throws ArchiveError naming `source` and the first fault: unterminated name, date out of
 *         range, invalid grid, wrong length (with expected and actual), non-finite or
 *         out-of-range probability (with its index).
 */
ProbabilityArchive decodeArchive(const std::string& bytes, const std::string& source);

/**
 * Writes a new archive into `directory` (created if missing) as
 * `<sanitised model>_<YYYYMMDD>_<HHMMSS>[_N].map`, never overwriting an existing file: the bytes
 * go to a temporary file in the same directory, are flushed and fsync'ed, then linked into place
 * under the first free name. A crash leaves either the whole file or none.
 * @returns the path of the new file.
 * @throws ArchiveError naming the directory or file and the reason (no partial file remains).
 */
std::string writeArchive(const std::string& directory, const ProbabilityArchive& archive);

/// Reads and validates one archive file. @throws ArchiveError naming the file and the first fault.
ProbabilityArchive readArchive(const std::string& path);

/// The `.map` files directly in `directory`, sorted by name. @throws ArchiveError if unreadable.
std::vector<std::string> listArchives(const std::string& directory);

}  // namespace map_builder::core