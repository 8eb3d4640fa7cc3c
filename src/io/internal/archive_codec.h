#pragma once

// Private to src/io: the byte layout of the probability archive (doc/contract.md section 5) and its
// validation, for the file operations in archive_files.cpp, which read and write it a piece at a time.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "map_builder/io/probability_archive.h"

namespace map_builder::core
{
namespace detail
{
/// The NUL that ends the model name must lie among the first 256 bytes (doc/contract.md section 5).
constexpr std::size_t ARCHIVE_NAME_FIELD_LIMIT = 256;
/// Six uint16 date fields, four float64 grid values, four uint16 counts.
constexpr std::size_t ARCHIVE_FIXED_HEADER_BYTES = 6 * 2 + 4 * 8 + 4 * 2;
/// The longest header: the whole name field and the fixed part.
constexpr std::size_t ARCHIVE_MAX_HEADER_BYTES = ARCHIVE_NAME_FIELD_LIMIT + ARCHIVE_FIXED_HEADER_BYTES;

/// `'path'`, as archive messages name files.
inline std::string inQuotes(const std::string& path)
{
  return "'" + path + "'";
}

/// Stores `value` as 8 little-endian bytes, whatever the host's byte order.
void putF64(unsigned char* out, double value);

/// Everything encodeArchive() and writeArchive() refuse, checked before any byte is produced.
/// @throws ArchiveError "<context>: <the first fault>".
void validateContent(const ProbabilityArchive& archive, const std::string& context);

/// The header bytes of a valid archive: name, NUL, date, grid.
std::string encodeHeader(const ProbabilityArchive& archive);

/// An archive header and where the probabilities start.
struct ArchiveHeader
{
  ProbabilityArchive archive;  ///< probability left empty
  std::size_t header_bytes = 0;
  std::uint64_t cells = 0;
};

/**
 * Parses and validates everything but the probabilities, in the reader's order: name, header
 * completeness, date, grid, file length.
 * @param data the file's first min(file_bytes, ARCHIVE_MAX_HEADER_BYTES) bytes.
 * @param file_bytes the whole file's length.
 * @throws ArchiveError naming `source` and the first fault.
 */
ArchiveHeader decodeHeader(const unsigned char* data, std::uint64_t file_bytes, const std::string& source);

/// Decodes `count` probabilities starting with index `first` into `out`, validating each.
/// @throws ArchiveError naming `source`, the index and the value.
void decodeProbabilities(const unsigned char* data, std::size_t count, std::uint64_t first, const GridSpec& spec,
                         double* out, const std::string& source);

/// `cells` zeros. @throws ArchiveError naming `source` when there is not enough memory.
std::vector<double> allocateProbabilities(std::uint64_t cells, const std::string& source);

}  // namespace detail
}  // namespace map_builder::core
