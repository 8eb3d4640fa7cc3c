// writeAllMapFiles() as a set (doc/contract.md, save_map): a failure at any step of the move into
// place leaves the earlier set file for file (the same files, byte for byte) and nothing else; a
// directory in the way is refused; an earlier .binvox the new set leaves out goes with the set; two
// writers of one basename, in two processes or two threads, leave one writer's set whole.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "io/internal/file_set.h"
#include "map_builder/build/map_building.h"
#include "map_builder/io/map_files.h"
#include "map_builder/util/errors.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;

using test::makeSpec;
using test::readBytes;
using test::TempDir;

const std::vector<std::string> EXTENSIONS = { ".pgm", ".yaml", ".bt", ".ot", ".binvox", ".png" };

/// A 5 x 4 x 2 grid at x = origin_x with the given cells occupied, its 2D map and OctoMap.
BuiltMaps smallMaps(double origin_x, const std::vector<std::array<int, 3>>& occupied)
{
  BuiltMaps maps;
  maps.grid = DenseGrid(makeSpec(origin_x, 0.0, 0.0, 0.25, 5, 4, 2, 0));
  maps.map2d.assign(5 * 4, 0);
  for (const auto& [i, j, k] : occupied)
  {
    maps.grid.set(i, j, k, 1);
    maps.map2d[std::size_t(i + 5 * j)] = 1;
  }
  maps.octomap = serializeOctomap(maps.grid);
  return maps;
}

BuiltMaps mapsA()
{
  return smallMaps(0.0, { { 0, 0, 0 }, { 1, 2, 1 } });
}

BuiltMaps mapsB()
{
  return smallMaps(1.0, { { 4, 3, 1 } });
}

/// A grid one cell wider than a .binvox may be: its set has no .binvox.
BuiltMaps mapsWithoutBinvox()
{
  BuiltMaps maps;
  maps.grid = DenseGrid(makeSpec(0.0, 0.0, 0.0, 0.05, MAX_BINVOX_DIM + 1, 1, 1, 0));
  maps.grid.set(3, 0, 0, 1);
  maps.map2d.assign(MAX_BINVOX_DIM + 1, 0);
  maps.map2d[3] = 1;
  maps.octomap = serializeOctomap(maps.grid);
  return maps;
}

/// One entry of a folder: a file's bytes and inode, or a directory.
struct Entry
{
  bool directory = false;
  std::string bytes;
  ino_t inode = 0;
  bool operator==(const Entry& other) const
  {
    return directory == other.directory && bytes == other.bytes && inode == other.inode;
  }
};

/// Everything in `path` (hidden names included), not descending into folders.
std::map<std::string, Entry> snapshot(const std::string& path)
{
  std::map<std::string, Entry> entries;
  for (const auto& item : fs::directory_iterator(path))
  {
    Entry entry;
    struct stat st;
    EXPECT_EQ(::lstat(item.path().c_str(), &st), 0) << item.path();
    entry.directory = S_ISDIR(st.st_mode);
    entry.inode = st.st_ino;
    if (!entry.directory)
      entry.bytes = readBytes(item.path().string());
    entries[item.path().filename().string()] = entry;
  }
  return entries;
}

std::vector<std::string> names(const std::map<std::string, Entry>& entries)
{
  std::vector<std::string> result;
  for (const auto& entry : entries)
    result.push_back(entry.first);
  return result;
}

/// The six files of `basename` as writeAllMapFiles() writes `maps` (into a folder of their own).
std::map<std::string, std::string> referenceSet(const std::string& folder, const std::string& basename,
                                                const BuiltMaps& maps)
{
  std::map<std::string, std::string> files;
  for (const std::string& path : writeAllMapFiles(folder, basename, maps))
    files[fs::path(path).filename().string()] = readBytes(path);
  return files;
}

/// Resets the hooks at scope exit, whatever a test does.
struct HooksReset
{
  ~HooksReset() { detail::fileSetHooks() = detail::FileSetHooks(); }
};

/**
 * Fails step 0, 1, 2, ... of saving `next` over `folder`'s content until a save succeeds, checking
 * after each failure that the folder is exactly what it was. @returns the number of failed saves.
 */
int failEveryStep(const std::string& folder, const BuiltMaps& next, const std::string& what)
{
  HooksReset reset;
  const std::map<std::string, Entry> before = snapshot(folder);
  for (int fail_at = 0;; ++fail_at)
  {
    bool injected = false;
    detail::fileSetHooks().before_step = [&](int step)
    {
      injected = injected || step == fail_at;
      return step == fail_at ? EIO : 0;
    };
    try
    {
      writeAllMapFiles(folder, "lab", next);
      EXPECT_FALSE(injected) << what << ": step " << fail_at << " failed and the save succeeded";
      return fail_at;
    }
    catch (const MapBuilderError& e)
    {
      EXPECT_TRUE(injected) << what << ": " << e.what();
      const std::string message = e.what();
      EXPECT_NE(message.find(folder + "/lab."), std::string::npos) << what << ": " << message;
      EXPECT_NE(message.find(std::strerror(EIO)), std::string::npos) << what << ": " << message;
      EXPECT_NE(message.find("(the lab map files in " + folder + " are left as they were)"), std::string::npos)
          << what << ": " << message;
    }
    const std::map<std::string, Entry> after = snapshot(folder);
    EXPECT_EQ(names(after), names(before)) << what << ", failed at step " << fail_at;
    EXPECT_TRUE(after == before) << what << ", failed at step " << fail_at << ": a file's bytes or inode changed";
    if (fail_at > 100)
    {
      ADD_FAILURE() << what << ": no save succeeded";
      return fail_at;
    }
  }
}

void expectSet(const std::string& folder, const std::map<std::string, std::string>& expected,
               const std::vector<std::string>& others)
{
  std::vector<std::string> expected_names = others;
  for (const auto& file : expected)
    expected_names.push_back(file.first);
  std::sort(expected_names.begin(), expected_names.end());
  EXPECT_EQ(names(snapshot(folder)), expected_names);
  for (const auto& [name, bytes] : expected)
    EXPECT_EQ(readBytes(folder + "/" + name), bytes) << name;
}

class MapFileSets : public ::testing::TestWithParam<bool>
{
protected:
  void SetUp() override { detail::fileSetHooks().no_hard_links = GetParam(); }
  void TearDown() override { detail::fileSetHooks() = detail::FileSetHooks(); }

  TempDir dir_;
};

INSTANTIATE_TEST_SUITE_P(Links, MapFileSets, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "RenameAside" : "HardLinks"; });

TEST_P(MapFileSets, AFailureAtAnyStepLeavesTheEarlierSet)
{
  const std::string out = dir_.file("out");
  writeAllMapFiles(out, "lab", mapsA());
  std::ofstream(out + "/notes.txt") << "not a map";
  // A save over six files: six backups (a hard link each, or a rename aside just before the new
  // file's rename) and six renames.
  EXPECT_EQ(failEveryStep(out, mapsB(), "over a whole set"), 12);
  expectSet(out, referenceSet(dir_.file("b"), "lab", mapsB()), { "notes.txt" });
}

TEST_P(MapFileSets, AFailureRemovesTheNewFilesTheFolderDidNotHave)
{
  // map_saver's pair only: a failure must remove the .bt, .ot, .binvox and .png it put there.
  const std::string out = dir_.file("out");
  fs::create_directories(out);
  writeMapServerFiles(out + "/lab", mapsA().grid.spec(), mapsA().map2d);
  EXPECT_EQ(failEveryStep(out, mapsB(), "over a .pgm and .yaml"), 2 + 6);
  expectSet(out, referenceSet(dir_.file("b"), "lab", mapsB()), {});
}

TEST_P(MapFileSets, AnEarlierBinvoxTheNewSetLeavesOutGoesWithTheSet)
{
  const std::string out = dir_.file("out");
  writeAllMapFiles(out, "lab", mapsA());
  // Five backups and five renames, and the .binvox moved aside.
  EXPECT_EQ(failEveryStep(out, mapsWithoutBinvox(), "without a .binvox"), 5 + 5 + 1);
  const std::map<std::string, std::string> expected = referenceSet(dir_.file("long"), "lab", mapsWithoutBinvox());
  EXPECT_EQ(expected.count("lab.binvox"), 0u);
  expectSet(out, expected, {});
}

TEST_P(MapFileSets, ADirectoryInTheWayIsRefusedBeforeAnythingChanges)
{
  const std::string out = dir_.file("out");
  writeAllMapFiles(out, "lab", mapsA());
  for (const std::string& extension : EXTENSIONS)
  {
    fs::remove(out + "/lab" + extension);
    fs::create_directory(out + "/lab" + extension);
    std::ofstream(out + "/lab" + extension + "/inside") << "kept";
    const std::map<std::string, Entry> before = snapshot(out);
    try
    {
      writeAllMapFiles(out, "lab", mapsB());
      ADD_FAILURE() << "no exception with a directory lab" << extension;
    }
    catch (const MapBuilderError& e)
    {
      EXPECT_NE(std::string(e.what()).find("cannot write " + out + "/lab" + extension + ": it is a directory"),
                std::string::npos)
          << e.what();
    }
    EXPECT_TRUE(snapshot(out) == before) << extension;
    EXPECT_EQ(readBytes(out + "/lab" + extension + "/inside"), "kept");
    fs::remove_all(out + "/lab" + extension);
    writeAllMapFiles(out, "lab", mapsA());
  }
  // A directory in place of the .binvox a set leaves out is no stale file to remove either.
  fs::remove(out + "/lab.binvox");
  fs::create_directory(out + "/lab.binvox");
  EXPECT_THROW(writeAllMapFiles(out, "lab", mapsWithoutBinvox()), MapBuilderError);
  EXPECT_TRUE(fs::is_directory(out + "/lab.binvox"));
}

TEST_P(MapFileSets, ARenameThatFailsPutsTheEarlierSetBack)
{
  // Not injected: a directory that appears once the set is staged and its .png checked (at the
  // first step of the move) makes the .png's rename fail (EISDIR), after the .bt, .ot and .binvox
  // are in place; those three, which the folder did not have, are removed again.
  const std::string out = dir_.file("out");
  fs::create_directories(out);
  writeMapServerFiles(out + "/lab", mapsA().grid.spec(), mapsA().map2d);
  HooksReset reset;
  int steps = 0;
  detail::fileSetHooks().before_step = [&](int step)
  {
    ++steps;
    if (step == 0)
      fs::create_directory(out + "/lab.png");
    return 0;
  };
  const std::map<std::string, Entry> pair = snapshot(out);
  try
  {
    writeAllMapFiles(out, "lab", mapsB());
    ADD_FAILURE() << "no exception";
  }
  catch (const MapBuilderError& e)
  {
    EXPECT_NE(
        std::string(e.what()).find("cannot move the new " + out + "/lab.png into place: " + std::strerror(EISDIR) +
                                   " (the lab map files in " + out + " are left as they were)"),
        std::string::npos)
        << e.what();
  }
  // Two backups (or none, renaming aside), then the .bt, .ot, .binvox and .png renames.
  EXPECT_EQ(steps, GetParam() ? 4 : 6);
  std::map<std::string, Entry> after = snapshot(out);
  EXPECT_TRUE(after.at("lab.png").directory);
  after.erase("lab.png");
  EXPECT_TRUE(after == pair);
}

TEST(MapFileSetsRestore, AFailedRestoreNamesTheFolderThatKeepsTheEarlierFiles)
{
  TempDir dir;
  const std::string out = dir.file("out");
  writeAllMapFiles(out, "lab", mapsA());
  HooksReset reset;
  // The last rename (the .yaml, after six hard links and five renames) fails, and so does putting back
  // the first file restored (the .pgm, renamed just before).
  detail::fileSetHooks().before_step = [](int step) { return step == 11 ? EIO : 0; };
  detail::fileSetHooks().before_restore = [](int step) { return step == 0 ? EACCES : 0; };
  std::string message;
  try
  {
    writeAllMapFiles(out, "lab", mapsB());
  }
  catch (const MapBuilderError& e)
  {
    message = e.what();
  }
  const std::size_t kept = message.find("the earlier files are kept in " + out + "/.lab.");
  ASSERT_NE(kept, std::string::npos) << message;
  EXPECT_NE(message.find("cannot move the new " + out + "/lab.yaml into place: " + std::strerror(EIO)),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("putting back the lab map files in " + out + " failed too (cannot move "), std::string::npos)
      << message;
  const std::string staging = message.substr(kept + std::string("the earlier files are kept in ").size());
  const std::map<std::string, std::string> a = referenceSet(dir.file("a"), "lab", mapsA());
  EXPECT_EQ(readBytes(staging + "/lab.pgm.old"), a.at("lab.pgm"));
  EXPECT_EQ(readBytes(out + "/lab.pgm"), referenceSet(dir.file("b"), "lab", mapsB()).at("lab.pgm"));
  for (const char* name : { "lab.yaml", "lab.bt", "lab.ot", "lab.binvox", "lab.png" })
    EXPECT_EQ(readBytes(out + "/" + name), a.at(name)) << name;  // the .yaml never replaced, the others put back
}

TEST(MapFileSetsLock, ASaveWaitsForTheLockAndGivesUpNamingIt)
{
  TempDir dir;
  const std::string out = dir.file("out");
  writeAllMapFiles(out, "lab", mapsA());
  const std::map<std::string, Entry> before = snapshot(out);
  HooksReset reset;
  detail::fileSetHooks().lock_timeout_seconds = 0.3;
  {
    const detail::FileSetLock held(out, "lab");
    const auto start = std::chrono::steady_clock::now();
    try
    {
      writeAllMapFiles(out, "lab", mapsB());
      ADD_FAILURE() << "no exception";
    }
    catch (const MapBuilderError& e)
    {
      EXPECT_NE(std::string(e.what()).find("cannot lock " + out + "/.lab.lock: another save has held it for 0.3 s" +
                                           " (a process stopped while saving?) (the lab map files in " + out +
                                           " are left as they were)"),
                std::string::npos)
          << e.what();
    }
    EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0.3);
    std::map<std::string, Entry> during = snapshot(out);
    EXPECT_EQ(during.count(".lab.lock"), 1u);
    during.erase(".lab.lock");
    EXPECT_TRUE(during == before);  // no staging folder left either
    // Another basename has a lock of its own.
    EXPECT_NO_THROW(writeAllMapFiles(out, "other", mapsB()));
  }
  EXPECT_EQ(snapshot(out).count(".lab.lock"), 0u);  // removed with the lock
  writeAllMapFiles(out, "lab", mapsB());
  EXPECT_EQ(readBytes(out + "/lab.bt"), readBytes(out + "/other.bt"));
}

// ------------------------------------------------------------------ two writers at once

/// How many rounds the race tests run: MAP_BUILDER_SAVE_RACE_ROUNDS, else `fallback`.
int raceRounds(int fallback)
{
  const char* text = std::getenv("MAP_BUILDER_SAVE_RACE_ROUNDS");
  return text && *text ? std::max(1, std::atoi(text)) : fallback;
}

/// Tallies what the folder holds after a round: writer A's set, B's, or a mix.
struct RaceTally
{
  std::map<std::string, std::string> a, b;
  int rounds = 0, won_by_a = 0, won_by_b = 0, mixed = 0, strays = 0;

  void check(const std::string& folder)
  {
    ++rounds;
    std::map<std::string, Entry> found = snapshot(folder);
    bool all_a = true, all_b = true;
    for (const auto& [name, bytes] : a)
    {
      const auto file = found.find(name);
      const bool present = file != found.end() && !file->second.directory;
      all_a = all_a && present && file->second.bytes == bytes;
      all_b = all_b && present && file->second.bytes == b.at(name);
      if (file != found.end())
        found.erase(file);
    }
    won_by_a += all_a;
    won_by_b += all_b;
    mixed += !all_a && !all_b;
    strays += !found.empty();
    if (!found.empty() && strays == 1)
      ADD_FAILURE() << "round " << rounds << " left " << found.begin()->first;
  }

  void report(const char* what)
  {
    std::cout << "[ race     ] " << what << ": " << rounds << " rounds, " << mixed << " mixed sets, " << strays
              << " with stray files; the set on disk was A's " << won_by_a << " times, B's " << won_by_b << " times"
              << std::endl;
    EXPECT_EQ(mixed, 0);
    EXPECT_EQ(strays, 0);
    EXPECT_EQ(won_by_a + won_by_b, rounds);
  }
};

RaceTally raceTally(const TempDir& dir)
{
  RaceTally tally;
  tally.a = referenceSet(dir.file("ref_a"), "race", mapsA());
  tally.b = referenceSet(dir.file("ref_b"), "race", mapsB());
  EXPECT_EQ(tally.a.size(), EXTENSIONS.size());
  for (const auto& [name, bytes] : tally.a)
    EXPECT_NE(bytes, tally.b.at(name)) << name << ": the writers' files must differ to tell them apart";
  return tally;
}

/**
 * How writer `w` (0 or 1) moves its files in round `round`: the writers meet just before the lock,
 * then one takes 300 us before each step (3.6 ms for its 12), the other 50 us, after waiting 0 to
 * 3.6 ms, so that it starts anywhere in the first's move: without the lock, whenever it starts
 * among the first's renames (about half the rounds), the sets mix.
 */
struct Pacing
{
  std::chrono::microseconds offset, step;
};
Pacing pacing(int round, int w)
{
  if (w == round % 2)
    return { std::chrono::microseconds(0), std::chrono::microseconds(300) };
  return { std::chrono::microseconds(100 * ((round * 7919) % 37)), std::chrono::microseconds(50) };
}

TEST(MapFileSetsRace, TwoProcessesSavingOneBasenameLeaveOneWholeSet)
{
  // Each round, two processes save together, and meet again just before taking the lock, to move
  // their files into place at moments pacing() spreads over the other's move.
  TempDir dir;
  RaceTally tally = raceTally(dir);
  const std::string out = dir.file("out");
  fs::create_directories(out);
  const BuiltMaps writers[2] = { mapsA(), mapsB() };
  const int rounds = raceRounds(100);
  for (int round = 0; round < rounds && !HasFailure(); ++round)
  {
    int go[2], at_lock[2][2];
    ASSERT_EQ(pipe(go), 0);
    ASSERT_EQ(pipe(at_lock[0]), 0);
    ASSERT_EQ(pipe(at_lock[1]), 0);
    pid_t children[2];
    for (int w = 0; w < 2; ++w)
    {
      children[w] = fork();
      ASSERT_GE(children[w], 0);
      if (children[w] == 0)
      {
        const auto wait_for = [](int fd)
        {
          char byte;
          while (::read(fd, &byte, 1) < 0 && errno == EINTR)
          {
          }
        };
        ::close(go[1]);
        ::close(at_lock[w][0]);
        ::close(at_lock[1 - w][1]);
        const Pacing pace = pacing(round, w);
        detail::fileSetHooks().before_step = [pace](int)
        {
          std::this_thread::sleep_for(pace.step);
          return 0;
        };
        detail::fileSetHooks().before_lock = [&]
        {
          // Tell the other writer, wait for it (or for its end: EOF).
          const char byte = 1;
          if (::write(at_lock[w][1], &byte, 1) != 1)
            _exit(2);
          wait_for(at_lock[1 - w][0]);
          std::this_thread::sleep_for(pace.offset);
        };
        wait_for(go[0]);  // both start together: when the parent closes the pipe
        int code = 0;
        try
        {
          writeAllMapFiles(out, "race", writers[w]);
        }
        catch (...)
        {
          code = 1;
        }
        _exit(code);
      }
    }
    for (int fd : { go[0], go[1], at_lock[0][0], at_lock[0][1], at_lock[1][0], at_lock[1][1] })
      ::close(fd);
    for (pid_t child : children)
    {
      int status = 0;
      ASSERT_EQ(waitpid(child, &status, 0), child);
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "a writer failed in round " << round;
    }
    tally.check(out);
  }
  tally.report("two processes");
}

TEST(MapFileSetsRace, TwoThreadsSavingOneBasenameLeaveOneWholeSet)
{
  // As above, with two threads of one process meeting before the lock.
  TempDir dir;
  RaceTally tally = raceTally(dir);
  const std::string out = dir.file("out");
  const BuiltMaps writers[2] = { mapsA(), mapsB() };
  HooksReset reset;
  static thread_local int writer = 0;
  const int rounds = raceRounds(33);
  for (int round = 0; round < rounds && !HasFailure(); ++round)
  {
    std::atomic<int> started(0), at_lock(0), failed(0);
    detail::fileSetHooks().before_step = [round](int)
    {
      std::this_thread::sleep_for(pacing(round, writer).step);
      return 0;
    };
    detail::fileSetHooks().before_lock = [&, round]
    {
      for (++at_lock; at_lock < 2;)
        std::this_thread::yield();
      std::this_thread::sleep_for(pacing(round, writer).offset);
    };
    std::vector<std::thread> threads;
    for (int w = 0; w < 2; ++w)
      threads.emplace_back(
          [&, w]
          {
            writer = w;
            for (++started; started < 2;)
              std::this_thread::yield();
            try
            {
              writeAllMapFiles(out, "race", writers[w]);
            }
            catch (...)
            {
              ++failed;
              ++at_lock;  // the other need not wait for this one
            }
          });
    for (std::thread& thread : threads)
      thread.join();
    EXPECT_EQ(failed, 0) << "round " << round;
    tally.check(out);
  }
  tally.report("two threads");
}

}  // namespace
}  // namespace map_builder::core
