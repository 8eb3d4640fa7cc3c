#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "map_builder/io/probability_archive.h"
#include "map_builder/util/errors.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;

// Offsets into SAMPLE_BYTES below.
constexpr std::size_t MONTH_OFFSET = 5;
constexpr std::size_t DAY_OFFSET = 7;
constexpr std::size_t HOUR_OFFSET = 9;
constexpr std::size_t GRID_SIZE_OFFSET = 39;
constexpr std::size_t NX_OFFSET = 47;
constexpr std::size_t PROBABILITY_OFFSET = 55;
constexpr std::size_t SAMPLE_LENGTH = 119;  // 3 name + 12 date + 32 grid + 8 counts + 8 x 8 probabilities

// The doc/contract.md section 5 bytes of sampleArchive(), written out by hand (IEEE-754 binary64, little-endian).
const unsigned char SAMPLE_BYTES[] = {
  0x61, 0x62, 0x00,                                // "ab", NUL
  0xe8, 0x07, 0x03, 0x00, 0x05, 0x00,              // 2024, 3, 5
  0x0e, 0x00, 0x07, 0x00, 0x09, 0x00,              // 14, 7, 9
  0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0x3f,  // origin_x 1.0
  0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xc0,  // origin_y -2.0
  0x9a, 0x99, 0x99, 0x99, 0x99, 0x99, 0xb9, 0x3f,  // origin_z 0.1
  0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xd0, 0x3f,  // grid_size 0.25
  0x02, 0x00, 0x02, 0x00, 0x01, 0x00, 0x01, 0x00,  // NX 2, NY 2, HI 1, LO 1
  0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // p[0] 0.0
  0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0x3f,  // p[1] 1.0
  0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe0, 0x3f,  // p[2] 0.5
  0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xd0, 0x3f,  // p[3] 0.25
  0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe8, 0x3f,  // p[4] 0.75
  0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xc0, 0x3f,  // p[5] 0.125
  0x33, 0x33, 0x33, 0x33, 0x33, 0x33, 0xd3, 0x3f,  // p[6] 0.3
  0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0x3f,  // p[7] 1.0
};

std::string sampleBytes()
{
  return std::string(reinterpret_cast<const char*>(SAMPLE_BYTES), sizeof(SAMPLE_BYTES));
}

void putDouble(std::string& bytes, std::size_t offset, const unsigned char (&le)[8])
{
  bytes.replace(offset, 8, reinterpret_cast<const char*>(le), 8);
}

ArchiveTime sampleTime()
{
  ArchiveTime time;
  time.year = 2024;
  time.month = 3;
  time.day = 5;
  time.hour = 14;
  time.minute = 7;
  time.second = 9;
  return time;
}

ProbabilityArchive sampleArchive()
{
  ProbabilityArchive archive;
  archive.model_name = "ab";
  archive.time = sampleTime();
  archive.spec.origin_x = 1.0;
  archive.spec.origin_y = -2.0;
  archive.spec.origin_z = 0.1;
  archive.spec.grid_size = 0.25;
  archive.spec.grid_number_x = 2;
  archive.spec.grid_number_y = 2;
  archive.spec.grid_number_z_hi = 1;
  archive.spec.grid_number_z_lo = 1;
  archive.probability = { 0.0, 1.0, 0.5, 0.25, 0.75, 0.125, 0.3, 1.0 };
  return archive;
}

std::string hex(const std::string& bytes)
{
  std::string out;
  char byte[4];
  for (unsigned char c : bytes)
  {
    std::snprintf(byte, sizeof(byte), "%02x ", c);
    out += byte;
  }
  return out;
}

void writeFile(const std::string& path, const std::string& bytes)
{
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

bool contains(const std::string& text, const std::string& part)
{
  return text.find(part) != std::string::npos;
}

void expectSameArchive(const ProbabilityArchive& expected, const ProbabilityArchive& actual)
{
  EXPECT_EQ(expected.model_name, actual.model_name);
  EXPECT_EQ(expected.time.toString(), actual.time.toString());
  EXPECT_TRUE(expected.spec == actual.spec) << expected.spec.toString() << " vs " << actual.spec.toString();
  EXPECT_EQ(expected.probability, actual.probability);
}

/// Sets TZ for one scope (mktime/localtime follow it after tzset()).
class ScopedTimeZone
{
public:
  explicit ScopedTimeZone(const char* tz)
  {
    const char* old = std::getenv("TZ");
    had_old_ = old != nullptr;
    if (had_old_)
      old_ = old;
    setenv("TZ", tz, 1);
    tzset();
  }
  ~ScopedTimeZone()
  {
    if (had_old_)
      setenv("TZ", old_.c_str(), 1);
    else
      unsetenv("TZ");
    tzset();
  }

private:
  bool had_old_ = false;
  std::string old_;
};

class ProbabilityArchiveTest : public ::testing::Test
{
protected:
  /// Every entry directly in `dir`, hidden ones included.
  static std::vector<std::string> entries(const std::string& dir)
  {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir))
      names.push_back(entry.path().filename().string());
    return names;
  }

  /// Stores `bytes` as `name` and checks that both readArchive() and decodeArchive() refuse it with
  /// a message naming the file and containing every one of `parts`.
  void expectRejected(const std::string& bytes, const std::string& name, const std::vector<std::string>& parts)
  {
    const std::string path = dir_ + "/" + name;
    writeFile(path, bytes);
    expectFault([&] { readArchive(path); }, path, parts);
    expectFault([&] { decodeArchive(bytes, name); }, name, parts);
  }

  static void expectFault(const std::function<void()>& call, const std::string& source,
                          const std::vector<std::string>& parts)
  {
    std::string message;
    try
    {
      call();
      ADD_FAILURE() << "accepted, expected a fault naming " << source;
      return;
    }
    catch (const ArchiveError& e)
    {
      message = e.what();
    }
    EXPECT_TRUE(contains(message, "'" + source + "'")) << "the message does not name " << source << ": " << message;
    for (const std::string& part : parts)
      EXPECT_TRUE(contains(message, part)) << "expected \"" << part << "\" in: " << message;
  }

  const test::TempDir temp_{ "map_builder_archive_test" };
  const std::string dir_ = temp_.path();
};

TEST_F(ProbabilityArchiveTest, EncodesTheSpecByteLayout)
{
  ASSERT_EQ(sizeof(SAMPLE_BYTES), SAMPLE_LENGTH);
  EXPECT_EQ(hex(encodeArchive(sampleArchive())), hex(sampleBytes()));
}

TEST_F(ProbabilityArchiveTest, WritesNamedFileWithTheSpecBytesCreatingParents)
{
  const std::string dir = dir_ + "/MapData/nested";
  const std::string path = writeArchive(dir, sampleArchive());
  EXPECT_EQ(path, dir + "/ab_20240305_140709.map");
  EXPECT_EQ(hex(test::readBytes(path)), hex(sampleBytes()));
  // Nothing else, in particular no temporary file, is left behind.
  EXPECT_EQ(entries(dir), std::vector<std::string>{ "ab_20240305_140709.map" });

  // A trailing slash, as in the default `MapData/`, gives a clean path.
  EXPECT_EQ(writeArchive(dir + "/", sampleArchive()), dir + "/ab_20240305_140709_1.map");
}

TEST_F(ProbabilityArchiveTest, ReadBackEqualsWritten)
{
  const std::string path = writeArchive(dir_, sampleArchive());
  expectSameArchive(sampleArchive(), readArchive(path));
  expectSameArchive(sampleArchive(), decodeArchive(sampleBytes(), "memory"));
}

TEST_F(ProbabilityArchiveTest, SameTimeGetsSuffixAndNeverOverwrites)
{
  const std::string first = writeArchive(dir_, sampleArchive());
  const std::string second = writeArchive(dir_, sampleArchive());
  EXPECT_EQ(first, dir_ + "/ab_20240305_140709.map");
  EXPECT_EQ(second, dir_ + "/ab_20240305_140709_1.map");
  EXPECT_EQ(hex(test::readBytes(first)), hex(sampleBytes()));
  EXPECT_EQ(hex(test::readBytes(second)), hex(sampleBytes()));

  // A foreign file holding the next name is skipped, not replaced.
  writeFile(dir_ + "/ab_20240305_140709_2.map", "not mine");
  const std::string third = writeArchive(dir_, sampleArchive());
  EXPECT_EQ(third, dir_ + "/ab_20240305_140709_3.map");
  EXPECT_EQ(test::readBytes(dir_ + "/ab_20240305_140709_2.map"), "not mine");
  EXPECT_EQ(hex(test::readBytes(third)), hex(sampleBytes()));
  EXPECT_EQ(entries(dir_).size(), 4u);
}

TEST_F(ProbabilityArchiveTest, FileNameIsSanitisedButStoredNameIsKept)
{
  ProbabilityArchive archive = sampleArchive();
  archive.model_name = "my model/v1:x";
  const std::string path = writeArchive(dir_, archive);
  EXPECT_EQ(path, dir_ + "/my_model_v1_x_20240305_140709.map");
  EXPECT_EQ(readArchive(path).model_name, "my model/v1:x");
}

TEST_F(ProbabilityArchiveTest, LongestNameIsWrittenWithShortenedFileName)
{
  ProbabilityArchive archive = sampleArchive();
  archive.model_name = std::string(255, 'm');  // the NUL is then byte 256, the last allowed
  const std::string path = writeArchive(dir_, archive);
  EXPECT_EQ(path, dir_ + "/" + std::string(200, 'm') + "_20240305_140709.map");
  const std::string bytes = test::readBytes(path);
  ASSERT_EQ(bytes.size(), 255 + SAMPLE_LENGTH - 2);
  EXPECT_EQ(bytes[255], '\0');
  EXPECT_EQ(readArchive(path).model_name, archive.model_name);
}

TEST_F(ProbabilityArchiveTest, SanitizeModelName)
{
  EXPECT_EQ(sanitizeModelName("EnvSample-1_a.b"), "EnvSample-1_a.b");
  EXPECT_EQ(sanitizeModelName("my model/v2\\x"), "my_model_v2_x");
  EXPECT_EQ(sanitizeModelName("caf\xc3\xa9"), "caf__");  // each non-ASCII byte becomes one '_'
  EXPECT_EQ(sanitizeModelName(std::string("a\0b", 3)), "a_b");
  EXPECT_EQ(sanitizeModelName("../up"), ".._up");
  EXPECT_EQ(sanitizeModelName(""), "");
}

TEST_F(ProbabilityArchiveTest, WriterRejectsInvalidContentWithoutLeavingFiles)
{
  struct Case
  {
    const char* what;
    std::function<void(ProbabilityArchive&)> damage;
    std::string fault;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Case> cases = {
    { "NUL in name", [](ProbabilityArchive& a) { a.model_name = std::string("a\0b", 3); }, "NUL" },
    { "non-ASCII name", [](ProbabilityArchive& a) { a.model_name = "caf\xc3\xa9"; }, "byte 3 is 0xc3, not ASCII" },
    { "256-byte name", [](ProbabilityArchive& a) { a.model_name = std::string(256, 'x'); }, "256 bytes" },
    { "month 13", [](ProbabilityArchive& a) { a.time.month = 13; }, "month = 13" },
    { "30 February", [](ProbabilityArchive& a) { a.time.month = 2, a.time.day = 30; }, "day = 30" },
    { "minute 60", [](ProbabilityArchive& a) { a.time.minute = 60; }, "minute = 60" },
    { "grid size 0", [](ProbabilityArchive& a) { a.spec.grid_size = 0.0; }, "grid_size" },
    { "negative count", [](ProbabilityArchive& a) { a.spec.grid_number_y = -2; }, "grid_number_y" },
    { "NaN origin", [&](ProbabilityArchive& a) { a.spec.origin_z = nan; }, "origin_z" },
    { "too few values", [](ProbabilityArchive& a) { a.probability.pop_back(); }, "7 probabilities for a grid of 8" },
    { "too many values", [](ProbabilityArchive& a) { a.probability.push_back(0.0); }, "9 probabilities" },
    { "NaN value", [&](ProbabilityArchive& a) { a.probability[2] = nan; }, "probability[2]" },
    { "infinite value", [&](ProbabilityArchive& a) { a.probability[4] = inf; }, "probability[4]" },
    { "negative value", [](ProbabilityArchive& a) { a.probability[5] = -0.125; }, "probability[5]" },
    { "value 1.5", [](ProbabilityArchive& a) { a.probability[7] = 1.5; }, "probability[7] (cell 1, 1, 1) = 1.5" },
  };
  for (const Case& c : cases)
  {
    SCOPED_TRACE(c.what);
    ProbabilityArchive archive = sampleArchive();
    c.damage(archive);
    const std::string target = dir_ + "/out";
    expectFault([&] { writeArchive(target, archive); }, target, { c.fault });
    EXPECT_THROW(encodeArchive(archive), ArchiveError);
    EXPECT_TRUE(entries(dir_).empty()) << "a refused archive left " << entries(dir_).front();
  }
}

TEST_F(ProbabilityArchiveTest, WriteFailureRemovesTheTemporaryFile)
{
  // A file size limit makes the real write() fail half-way (EFBIG), as a full disk would.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0)
  {
    signal(SIGXFSZ, SIG_IGN);
    struct rlimit limit = { 4096, 4096 };
    setrlimit(RLIMIT_FSIZE, &limit);
    ProbabilityArchive archive = sampleArchive();
    archive.spec.grid_number_x = 100;
    archive.spec.grid_number_y = 10;
    archive.probability.assign(2000, 0.5);  // 16 kB of values
    try
    {
      writeArchive(dir_, archive);
    }
    catch (const ArchiveError& e)
    {
      const std::string message = e.what();
      // The file being written is unnamed (O_TMPFILE) or a hidden temporary one; either way it is named.
      _exit(contains(message, "ab_20240305_140709.") && contains(message, "File too large") ? 0 : 2);
    }
    _exit(1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: the write did not fail, 2: the message did not name the temp file and errno";
  EXPECT_TRUE(entries(dir_).empty()) << "left " << entries(dir_).front();
}

TEST_F(ProbabilityArchiveTest, WriterRefusesADirectoryThatIsAFile)
{
  const std::string plain = dir_ + "/plain";
  writeFile(plain, "x");
  expectFault([&] { writeArchive(plain, sampleArchive()); }, plain, { "not a directory" });
  expectFault([&] { writeArchive(plain + "/sub", sampleArchive()); }, plain + "/sub", { "cannot create" });
  EXPECT_EQ(test::readBytes(plain), "x");
  EXPECT_EQ(entries(dir_), std::vector<std::string>{ "plain" });
}

TEST_F(ProbabilityArchiveTest, ReaderRejectsTruncatedByOneByte)
{
  expectRejected(sampleBytes().substr(0, SAMPLE_LENGTH - 1), "short.map",
                 { "118 bytes, expected 119", "1 byte missing" });
}

TEST_F(ProbabilityArchiveTest, ReaderRejectsOneExtraByte)
{
  expectRejected(sampleBytes() + '\0', "long.map", { "120 bytes, expected 119", "1 byte too many" });
}

TEST_F(ProbabilityArchiveTest, ReaderRejectsIncompleteHeader)
{
  expectRejected(sampleBytes().substr(0, 40), "header.map", { "incomplete header", "40 bytes", "needs 55" });
  expectRejected("abc", "in_name.map", { "incomplete header", "inside the model name" });
}

TEST_F(ProbabilityArchiveTest, ReaderRejectsUnterminatedName)
{
  expectRejected(std::string(300, 'a') + sampleBytes().substr(2), "unterminated.map",
                 { "not terminated within 256 bytes" });
  // The NUL as byte 257 is one too far; as byte 256 it is accepted.
  expectRejected(std::string(256, 'a') + sampleBytes().substr(2), "name256.map", { "not terminated within 256" });
  const std::string path = dir_ + "/name255.map";
  writeFile(path, std::string(255, 'a') + sampleBytes().substr(2));
  EXPECT_EQ(readArchive(path).model_name, std::string(255, 'a'));
}

TEST_F(ProbabilityArchiveTest, ReaderRejectsMonth13)
{
  std::string bytes = sampleBytes();
  bytes[MONTH_OFFSET] = 13;
  expectRejected(bytes, "month.map", { "month = 13 is out of range 1..12" });
}

TEST_F(ProbabilityArchiveTest, ReaderChecksDaysPerMonthAndTimeOfDay)
{
  std::string bytes = sampleBytes();
  bytes[MONTH_OFFSET] = 4;
  bytes[DAY_OFFSET] = 31;
  expectRejected(bytes, "april31.map", { "day = 31 is out of range 1..30" });

  bytes = sampleBytes();
  bytes[3] = char(0xe7);  // 2023, not a leap year
  bytes[MONTH_OFFSET] = 2;
  bytes[DAY_OFFSET] = 29;
  expectRejected(bytes, "feb29_2023.map", { "day = 29 is out of range 1..28" });
  bytes[3] = char(0xe8);  // 2024 is a leap year
  writeFile(dir_ + "/feb29_2024.map", bytes);
  EXPECT_EQ(readArchive(dir_ + "/feb29_2024.map").time.toString(), "2024-02-29 14:07:09");

  bytes = sampleBytes();
  bytes[HOUR_OFFSET] = 24;
  expectRejected(bytes, "hour.map", { "hour = 24" });
  bytes = sampleBytes();
  bytes[DAY_OFFSET] = 0;
  expectRejected(bytes, "day0.map", { "day = 0" });
}

TEST_F(ProbabilityArchiveTest, ReaderRejectsGridSizeZero)
{
  std::string bytes = sampleBytes();
  putDouble(bytes, GRID_SIZE_OFFSET, { 0, 0, 0, 0, 0, 0, 0, 0 });
  expectRejected(bytes, "size0.map", { "invalid grid", "grid_size" });
}

TEST_F(ProbabilityArchiveTest, ReaderRejectsBadGridCounts)
{
  std::string bytes = sampleBytes();
  bytes[NX_OFFSET] = 0;
  bytes[NX_OFFSET + 1] = char(0x80);  // 32768 does not fit the int16 SetGrid field
  expectRejected(bytes, "nx32768.map", { "grid_number_x = 32768" });
  bytes[NX_OFFSET + 1] = 0;  // NX = 0
  expectRejected(bytes, "nx0.map", { "invalid grid", "grid_number_x" });
}

TEST_F(ProbabilityArchiveTest, ReaderRejectsNaNProbability)
{
  std::string bytes = sampleBytes();
  putDouble(bytes, PROBABILITY_OFFSET + 3 * 8, { 0, 0, 0, 0, 0, 0, 0xf8, 0x7f });
  expectRejected(bytes, "nan.map", { "probability[3] (cell 1, 1, 0) = nan", "not a finite number" });
}

TEST_F(ProbabilityArchiveTest, ReaderRejectsProbabilityAboveOne)
{
  std::string bytes = sampleBytes();
  putDouble(bytes, PROBABILITY_OFFSET + 6 * 8, { 0, 0, 0, 0, 0, 0, 0xf8, 0x3f });
  expectRejected(bytes, "p15.map", { "probability[6] (cell 0, 1, 1) = 1.5", "outside [0, 1]" });
}

TEST_F(ProbabilityArchiveTest, ReaderRejectsEmptyFile)
{
  expectRejected("", "empty.map", { "empty" });
}

TEST_F(ProbabilityArchiveTest, ReaderRejectsDirectoryAndMissingFile)
{
  const std::string sub = dir_ + "/folder.map";
  fs::create_directory(sub);
  expectFault([&] { readArchive(sub); }, sub, { "is a directory" });
  expectFault([&] { readArchive(dir_ + "/missing.map"); }, dir_ + "/missing.map", { "No such file" });
}

TEST_F(ProbabilityArchiveTest, ReaderReportsTheFirstFault)
{
  // Month 13, grid size 0 and a NaN at once: the date comes first.
  std::string bytes = sampleBytes();
  bytes[MONTH_OFFSET] = 13;
  putDouble(bytes, GRID_SIZE_OFFSET, { 0, 0, 0, 0, 0, 0, 0, 0 });
  putDouble(bytes, PROBABILITY_OFFSET, { 0, 0, 0, 0, 0, 0, 0xf8, 0x7f });
  const std::string path = dir_ + "/many.map";
  writeFile(path, bytes + "xx");
  try
  {
    readArchive(path);
    FAIL() << "accepted";
  }
  catch (const ArchiveError& e)
  {
    EXPECT_TRUE(contains(e.what(), "month = 13")) << e.what();
    EXPECT_FALSE(contains(e.what(), "grid_size")) << e.what();
    EXPECT_FALSE(contains(e.what(), "length")) << e.what();
  }
}

TEST_F(ProbabilityArchiveTest, ListArchivesFiltersAndSorts)
{
  writeFile(dir_ + "/b_20240101_000000.map", "b");
  writeFile(dir_ + "/a_20240101_000000.map", "a");
  writeFile(dir_ + "/.a_20240101_000000.Xy12Ab.tmp", "temp");
  writeFile(dir_ + "/notes.txt", "n");
  writeFile(dir_ + "/old.map.bak", "o");
  fs::create_directory(dir_ + "/dir.map");
  const std::vector<std::string> expected = { dir_ + "/a_20240101_000000.map", dir_ + "/b_20240101_000000.map" };
  EXPECT_EQ(listArchives(dir_), expected);
  expectFault([&] { listArchives(dir_ + "/none"); }, dir_ + "/none", { "cannot list" });
}

TEST_F(ProbabilityArchiveTest, KilledWriterLeavesNoArchive)
{
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0)
  {
    ProbabilityArchive big = sampleArchive();
    big.model_name = "big";
    big.spec.grid_size = 0.1;
    big.spec.grid_number_x = 1000;
    big.spec.grid_number_y = 1000;
    big.spec.grid_number_z_hi = 15;
    big.spec.grid_number_z_lo = 15;
    big.probability.assign(30000000, 0.25);  // 240 MB to write
    try
    {
      writeArchive(dir_, big);
    }
    catch (...)
    {
      _exit(3);
    }
    _exit(0);
  }

  // Kill the writer as soon as it holds a file in dir_ open (an unnamed O_TMPFILE shows in /proc as
  // "<dir>/#<inode> (deleted)") or, with a broken writer, any file appears there.
  const auto writing = [&]
  {
    std::error_code error;
    for (const auto& fd : fs::directory_iterator("/proc/" + std::to_string(child) + "/fd", error))
    {
      const std::string target = fs::read_symlink(fd.path(), error).string();
      if (!error && target.compare(0, dir_.size() + 1, dir_ + "/") == 0)
        return true;
    }
    return !entries(dir_).empty();
  };
  bool saw_file = false;
  bool exited = false;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!saw_file && std::chrono::steady_clock::now() < deadline)
  {
    saw_file = writing();
    if (!saw_file && waitpid(child, &status, WNOHANG) == child)
    {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  if (!exited)
  {
    kill(child, SIGKILL);
    ASSERT_EQ(waitpid(child, &status, 0), child);
  }
  ASSERT_TRUE(saw_file) << "the writer created no file";
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the writer finished before it was killed";

  // Nothing at all with O_TMPFILE; at most a hidden temporary file where the filesystem lacks it.
  for (const std::string& name : entries(dir_))
  {
    EXPECT_NE(name.substr(name.size() - 4), ".map") << "a killed write left " << name;
    EXPECT_EQ(name.front(), '.') << name;
    EXPECT_EQ(name.substr(name.size() - 4), ".tmp") << name;
  }
  EXPECT_TRUE(listArchives(dir_).empty());

  const std::string path = writeArchive(dir_, sampleArchive());
  EXPECT_EQ(hex(test::readBytes(path)), hex(sampleBytes()));
  EXPECT_EQ(listArchives(dir_), std::vector<std::string>{ path });
  expectSameArchive(sampleArchive(), readArchive(path));
}

TEST_F(ProbabilityArchiveTest, TimeToString)
{
  EXPECT_EQ(sampleTime().toString(), "2024-03-05 14:07:09");
  EXPECT_EQ(ArchiveTime().toString(), "1970-01-01 00:00:00");
}

TEST_F(ProbabilityArchiveTest, TimeToUnixSecondsIsLocalTime)
{
  {
    ScopedTimeZone utc("UTC0");
    EXPECT_EQ(sampleTime().toUnixSeconds(), 1709647629.0);  // 19787 days * 86400 + 14:07:09
  }
  {
    // Central European time: +1 h in January, +2 h (DST) in July.
    ScopedTimeZone cet("CET-1CEST,M3.5.0,M10.5.0/3");
    ArchiveTime winter;
    winter.year = 2024, winter.month = 1, winter.day = 15, winter.hour = 12;
    EXPECT_EQ(winter.toUnixSeconds(), 1705316400.0);  // 2024-01-15 11:00:00 UTC
    ArchiveTime summer;
    summer.year = 2024, summer.month = 7, summer.day = 1, summer.hour = 12;
    EXPECT_EQ(summer.toUnixSeconds(), 1719828000.0);  // 2024-07-01 10:00:00 UTC
  }
}

TEST_F(ProbabilityArchiveTest, TimeNowIsTheLocalClock)
{
  ScopedTimeZone plus5("XYZ-5");  // UTC+5 without DST: local differs from UTC and is never ambiguous
  const double before = double(std::time(nullptr));
  const ArchiveTime now = archiveTimeNow();
  const double after = double(std::time(nullptr));
  EXPECT_GE(now.toUnixSeconds(), before);
  EXPECT_LE(now.toUnixSeconds(), after);
}

}  // namespace
}  // namespace map_builder::core