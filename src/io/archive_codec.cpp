// The probability archive's byte layout (doc/contract.md section 5): encoding, decoding and every
// check of a field. The file operations (names, listing, the atomic write) are archive_files.cpp.

#include "io/internal/archive_codec.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <limits>
#include <new>
#include <sstream>

#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"

namespace map_builder::core
{
namespace
{
// The GridSpec counts are int16; the archive stores them as uint16.
constexpr unsigned MAX_GRID_COUNT = std::numeric_limits<std::int16_t>::max();

std::string byteCount(std::uint64_t count)
{
  return std::to_string(count) + (count == 1 ? " byte" : " bytes");
}

void putU16(std::string& out, std::uint16_t value)
{
  out.push_back(char(value & 0xff));
  out.push_back(char(value >> 8));
}

/// putF64() appended to `out`.
void appendF64(std::string& out, double value)
{
  unsigned char bytes[8];
  detail::putF64(bytes, value);
  out.append(reinterpret_cast<const char*>(bytes), 8);
}

std::uint16_t getU16(const unsigned char* in)
{
  return std::uint16_t(in[0] | (unsigned(in[1]) << 8));
}

double getF64(const unsigned char* in)
{
  std::uint64_t bits = 0;
  for (int b = 0; b < 8; ++b)
    bits |= std::uint64_t(in[b]) << (8 * b);
  double value;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

bool isLeapYear(unsigned year)
{
  return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
}

unsigned daysInMonth(unsigned year, unsigned month)
{
  static const unsigned DAYS[] = { 31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31 };
  return month == 2 && isLeapYear(year) ? 29 : DAYS[month - 1];
}

/// The first date field out of range, described, or "" when the date is valid.
std::string timeFault(const ArchiveTime& time)
{
  auto fault = [](const char* field, unsigned value, unsigned low, unsigned high)
  {
    return std::string(field) + " = " + std::to_string(value) + " is out of range " + std::to_string(low) + ".." +
           std::to_string(high);
  };
  if (time.month < 1 || time.month > 12)
    return fault("month", time.month, 1, 12);
  const unsigned last_day = daysInMonth(time.year, time.month);
  if (time.day < 1 || time.day > last_day)
    return fault("day", time.day, 1, last_day) + " (year " + std::to_string(time.year) + ", month " +
           std::to_string(time.month) + ")";
  if (time.hour > 23)
    return fault("hour", time.hour, 0, 23);
  if (time.minute > 59)
    return fault("minute", time.minute, 0, 59);
  if (time.second > 60)  // 60: a leap second
    return fault("second", time.second, 0, 60);
  return "";
}

/// Why probability `index` is not acceptable, or "" when it is finite and in [0, 1].
std::string probabilityFault(const GridSpec& spec, std::uint64_t index, double value)
{
  if (std::isfinite(value) && value >= 0.0 && value <= 1.0)
    return "";
  const std::uint64_t layer = spec.layerCellCount();
  std::ostringstream out;
  out << "probability[" << index << "] (cell " << index % spec.nx() << ", " << (index % layer) / spec.nx() << ", "
      << index / layer << ") = " << formatFullPrecision(value)
      << (std::isfinite(value) ? " is outside [0, 1]" : " is not a finite number");
  return out.str();
}

/// GridSpec::validate() without a cell limit beyond the format's own, as an ArchiveError.
void validateSpec(const GridSpec& spec, const std::string& context)
{
  try
  {
    spec.validate(std::numeric_limits<std::uint64_t>::max());
  }
  catch (const GridSpecError& e)
  {
    throw ArchiveError(context + ": " + e.what());
  }
}

}  // namespace

namespace detail
{
void putF64(unsigned char* out, double value)
{
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  for (int b = 0; b < 8; ++b)
    out[b] = static_cast<unsigned char>(bits >> (8 * b));
}

void validateContent(const ProbabilityArchive& archive, const std::string& context)
{
  const std::string& name = archive.model_name;
  if (name.size() >= ARCHIVE_NAME_FIELD_LIMIT)
    throw ArchiveError(context + ": model name is " + std::to_string(name.size()) + " bytes long, at most " +
                       std::to_string(ARCHIVE_NAME_FIELD_LIMIT - 1) + " fit the archive format");
  for (std::size_t p = 0; p < name.size(); ++p)
  {
    const unsigned char byte = static_cast<unsigned char>(name[p]);
    if (byte == 0 || byte > 0x7f)
    {
      char hex[8];
      std::snprintf(hex, sizeof(hex), "0x%02x", byte);
      throw ArchiveError(context + ": model name byte " + std::to_string(p) + " is " + hex +
                         (byte == 0 ? ", a NUL (it would end the name early)" : ", not ASCII"));
    }
  }
  const std::string time_fault = timeFault(archive.time);
  if (!time_fault.empty())
    throw ArchiveError(context + ": archive time " + time_fault);
  validateSpec(archive.spec, context);
  if (archive.probability.size() != archive.spec.cellCount())
    throw ArchiveError(context + ": " + std::to_string(archive.probability.size()) + " probabilities for a grid of " +
                       std::to_string(archive.spec.cellCount()) + " cells");
  for (std::size_t index = 0; index < archive.probability.size(); ++index)
  {
    const std::string fault = probabilityFault(archive.spec, index, archive.probability[index]);
    if (!fault.empty())
      throw ArchiveError(context + ": " + fault);
  }
}

std::string encodeHeader(const ProbabilityArchive& archive)
{
  std::string out = archive.model_name;
  out.push_back('\0');
  const ArchiveTime& t = archive.time;
  for (std::uint16_t field : { t.year, t.month, t.day, t.hour, t.minute, t.second })
    putU16(out, field);
  const GridSpec& s = archive.spec;
  for (double field : { s.origin_x, s.origin_y, s.origin_z, s.grid_size })
    appendF64(out, field);
  for (std::int16_t field : { s.grid_number_x, s.grid_number_y, s.grid_number_z_hi, s.grid_number_z_lo })
    putU16(out, std::uint16_t(field));  // validated non-negative
  return out;
}

ArchiveHeader decodeHeader(const unsigned char* data, std::uint64_t file_bytes, const std::string& source)
{
  const std::string context = inQuotes(source);
  if (file_bytes == 0)
    throw ArchiveError(context + ": the file is empty (0 bytes), not a probability archive");
  const std::size_t available = std::size_t(std::min<std::uint64_t>(file_bytes, ARCHIVE_MAX_HEADER_BYTES));
  const std::size_t name_window = std::min(available, ARCHIVE_NAME_FIELD_LIMIT);
  const void* nul = std::memchr(data, 0, name_window);
  if (nul == nullptr)
  {
    if (name_window == ARCHIVE_NAME_FIELD_LIMIT)
      throw ArchiveError(context + ": the model name is not terminated within " +
                         std::to_string(ARCHIVE_NAME_FIELD_LIMIT) + " bytes (no 0x00 among the first " +
                         std::to_string(ARCHIVE_NAME_FIELD_LIMIT) + " bytes)");
    throw ArchiveError(context + ": incomplete header: the file ends after " + byteCount(file_bytes) +
                       " inside the model name (no terminating 0x00)");
  }
  ArchiveHeader header;
  const std::size_t name_bytes = std::size_t(static_cast<const unsigned char*>(nul) - data);
  header.header_bytes = name_bytes + 1 + ARCHIVE_FIXED_HEADER_BYTES;
  if (file_bytes < header.header_bytes)
    throw ArchiveError(context + ": incomplete header: the file has " + byteCount(file_bytes) + ", its header needs " +
                       std::to_string(header.header_bytes) + " (a " + std::to_string(name_bytes) +
                       "-byte model name, its 0x00 and " + std::to_string(ARCHIVE_FIXED_HEADER_BYTES) +
                       " bytes of date and grid)");

  ProbabilityArchive& archive = header.archive;
  archive.model_name.assign(reinterpret_cast<const char*>(data), name_bytes);
  const unsigned char* p = data + name_bytes + 1;
  std::uint16_t* time_fields[] = { &archive.time.year, &archive.time.month,  &archive.time.day,
                                   &archive.time.hour, &archive.time.minute, &archive.time.second };
  for (std::uint16_t* field : time_fields)
  {
    *field = getU16(p);
    p += 2;
  }
  const std::string time_fault = timeFault(archive.time);
  if (!time_fault.empty())
    throw ArchiveError(context + ": invalid date in header: " + time_fault);

  GridSpec& spec = archive.spec;
  for (double* field : { &spec.origin_x, &spec.origin_y, &spec.origin_z, &spec.grid_size })
  {
    *field = getF64(p);
    p += 8;
  }
  const std::pair<const char*, std::int16_t*> counts[] = { { "grid_number_x", &spec.grid_number_x },
                                                           { "grid_number_y", &spec.grid_number_y },
                                                           { "grid_number_z_hi", &spec.grid_number_z_hi },
                                                           { "grid_number_z_lo", &spec.grid_number_z_lo } };
  for (const auto& count : counts)
  {
    const std::uint16_t stored = getU16(p);
    p += 2;
    if (stored > MAX_GRID_COUNT)
      throw ArchiveError(context + ": invalid grid: " + count.first + " = " + std::to_string(stored) +
                         ": larger than " + std::to_string(MAX_GRID_COUNT) + ", the largest SetGrid count (int16)");
    *count.second = std::int16_t(stored);
  }
  validateSpec(spec, context);

  header.cells = spec.cellCount();
  const std::uint64_t expected = header.header_bytes + 8 * header.cells;
  if (file_bytes != expected)
  {
    const std::uint64_t diff = file_bytes < expected ? expected - file_bytes : file_bytes - expected;
    throw ArchiveError(context + ": wrong file length: " + byteCount(file_bytes) + ", expected " +
                       std::to_string(expected) + " (" + std::to_string(header.header_bytes) + " header bytes + 8 x " +
                       std::to_string(header.cells) + " cells of a " + std::to_string(spec.nx()) + " x " +
                       std::to_string(spec.ny()) + " x " + std::to_string(spec.nz()) + " grid): " + byteCount(diff) +
                       (file_bytes < expected ? " missing" : " too many"));
  }
  return header;
}

void decodeProbabilities(const unsigned char* data, std::size_t count, std::uint64_t first, const GridSpec& spec,
                         double* out, const std::string& source)
{
  for (std::size_t n = 0; n < count; ++n)
  {
    const double value = getF64(data + 8 * n);
    if (!(value >= 0.0 && value <= 1.0))  // also catches NaN
      throw ArchiveError(inQuotes(source) + ": " + probabilityFault(spec, first + n, value));
    out[n] = value;
  }
}

std::vector<double> allocateProbabilities(std::uint64_t cells, const std::string& source)
{
  try
  {
    return std::vector<double>(std::size_t(cells));
  }
  catch (const std::bad_alloc&)
  {
    throw ArchiveError(inQuotes(source) + ": not enough memory for " + std::to_string(cells) + " probabilities");
  }
}
}  // namespace detail

std::string ArchiveTime::toString() const
{
  char text[48];
  std::snprintf(text, sizeof(text), "%04u-%02u-%02u %02u:%02u:%02u", unsigned(year), unsigned(month), unsigned(day),
                unsigned(hour), unsigned(minute), unsigned(second));
  return text;
}

double ArchiveTime::toUnixSeconds() const
{
  std::tm local{};
  local.tm_year = int(year) - 1900;
  local.tm_mon = int(month) - 1;
  local.tm_mday = day;
  local.tm_hour = hour;
  local.tm_min = minute;
  local.tm_sec = second;
  local.tm_isdst = -1;  // let the time zone rules decide whether DST applied at that time
  return double(std::mktime(&local));
}

ArchiveTime archiveTimeNow()
{
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  ArchiveTime time;
  time.year = std::uint16_t(local.tm_year + 1900);
  time.month = std::uint16_t(local.tm_mon + 1);
  time.day = std::uint16_t(local.tm_mday);
  time.hour = std::uint16_t(local.tm_hour);
  time.minute = std::uint16_t(local.tm_min);
  time.second = std::uint16_t(local.tm_sec);
  return time;
}

std::string encodeArchive(const ProbabilityArchive& archive)
{
  detail::validateContent(archive,
                          "cannot encode the probability archive of model " + detail::inQuotes(archive.model_name));
  std::string out = detail::encodeHeader(archive);
  const std::size_t header_bytes = out.size();
  out.resize(header_bytes + 8 * archive.probability.size());
  unsigned char* p = reinterpret_cast<unsigned char*>(&out[header_bytes]);
  for (double value : archive.probability)
  {
    detail::putF64(p, value);
    p += 8;
  }
  return out;
}

ProbabilityArchive decodeArchive(const std::string& bytes, const std::string& source)
{
  const unsigned char* data = reinterpret_cast<const unsigned char*>(bytes.data());
  detail::ArchiveHeader header = detail::decodeHeader(data, bytes.size(), source);
  header.archive.probability = detail::allocateProbabilities(header.cells, source);
  detail::decodeProbabilities(data + header.header_bytes, header.archive.probability.size(), 0, header.archive.spec,
                              header.archive.probability.data(), source);
  return std::move(header.archive);
}

}  // namespace map_builder::core
