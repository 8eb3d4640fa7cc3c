// src/util: parallelFor, the text helpers, secondsSince and runSubprocess (through /bin/sh).

#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "map_builder/util/errors.h"
#include "map_builder/util/parallel_for.h"
#include "map_builder/util/subprocess.h"
#include "map_builder/util/text.h"
#include "map_builder/util/timing.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
TEST(ParallelFor, RunsEveryItemOnceOnTheThreadsAsked)
{
  EXPECT_EQ(resolveThreads(3), 3);
  EXPECT_GE(resolveThreads(0), 1);
  for (int threads : { 1, 2, 7, 0 })
  {
    std::vector<std::atomic<int>> runs(1000);
    std::vector<double> progress;
    const std::thread::id caller = std::this_thread::get_id();
    bool progress_off_caller = false;
    parallelFor(
        int(runs.size()), threads, [&](int item) { ++runs[std::size_t(item)]; },
        [&](double fraction)
        {
          progress_off_caller = progress_off_caller || std::this_thread::get_id() != caller;
          progress.push_back(fraction);
        });
    for (const std::atomic<int>& count : runs)
      ASSERT_EQ(count.load(), 1) << threads << " threads";
    EXPECT_FALSE(progress_off_caller);
    // Other threads may finish every item before the calling thread takes one; alone, it reports each.
    for (std::size_t p = 1; p < progress.size(); ++p)
    {
      EXPECT_LT(progress[p - 1], progress[p]);
    }
    if (!progress.empty())
    {
      EXPECT_LE(progress.back(), 1.0);
    }
    if (threads == 1)
    {
      ASSERT_EQ(progress.size(), runs.size());
      EXPECT_EQ(progress.back(), 1.0);
    }
  }
  int ran = 0;
  parallelFor(0, 4, [&](int) { ++ran; });
  EXPECT_EQ(ran, 0);
}

TEST(ParallelFor, RethrowsTheFirstFailureAfterEveryThreadStopped)
{
  std::atomic<int> started(0);
  EXPECT_THROW(parallelFor(100000, 4,
                           [&](int item)
                           {
                             ++started;
                             if (item == 10)
                               throw std::runtime_error("item 10");
                           }),
               std::runtime_error);
  // No new item starts after the failure (a few already running on other threads may finish).
  EXPECT_LT(started.load(), 100000);
}

TEST(Text, LowerCaseIsAsciiOnly)
{
  EXPECT_EQ(toLower("World.SDF"), "world.sdf");
  EXPECT_EQ(toLower("MODEL://Crate"), "model://crate");
  EXPECT_EQ(toLower("\xC3\x84.DAE"), "\xC3\x84.dae");  // UTF-8 bytes as they are
  EXPECT_EQ(toLower(""), "");
}

TEST(Text, EndsWithComparesBytes)
{
  EXPECT_TRUE(endsWith("robot.urdf.xacro", ".xacro"));
  EXPECT_TRUE(endsWith("a.map", ".map"));
  EXPECT_TRUE(endsWith(".map", ".map"));
  EXPECT_TRUE(endsWith("x", ""));
  EXPECT_FALSE(endsWith("map", ".map"));
  EXPECT_FALSE(endsWith("a.MAP", ".map"));
  EXPECT_FALSE(endsWith("", "a"));
}

TEST(Text, SplitNonEmptyDropsEmptyPieces)
{
  EXPECT_EQ(splitNonEmpty("/opt/ros/share::/ws/src:", ':'), (std::vector<std::string>{ "/opt/ros/share", "/ws/src" }));
  EXPECT_EQ(splitNonEmpty("world/model//link", '/'), (std::vector<std::string>{ "world", "model", "link" }));
  EXPECT_TRUE(splitNonEmpty("", ':').empty());
  EXPECT_TRUE(splitNonEmpty(":::", ':').empty());
  EXPECT_EQ(splitNonEmpty("one", ':'), std::vector<std::string>{ "one" });
}

TEST(Text, DirectoryAndFileNameOfAPath)
{
  EXPECT_EQ(directoryOf("/maps/room.pgm"), "/maps");
  EXPECT_EQ(directoryOf("maps/room.map"), "maps");
  EXPECT_EQ(directoryOf("room.map"), ".");
  EXPECT_EQ(directoryOf("/room.map"), "/");
  EXPECT_EQ(fileNameOf("/maps/room.pgm"), "room.pgm");
  EXPECT_EQ(fileNameOf("room"), "room");
  EXPECT_EQ(fileNameOf("maps/"), "");
}

TEST(Text, ClippedQuotesAtMostTheBoundAndSaysTheSize)
{
  EXPECT_EQ(clipped("model://table"), "model://table");
  const std::string longest(MAX_QUOTED_BYTES, 'a');
  EXPECT_EQ(clipped(longest), longest);
  // One byte more: the first 128 bytes and the full size.
  EXPECT_EQ(clipped(longest + "b"), std::string(128, 'a') + "... (257 bytes)");
  EXPECT_EQ(clipped(std::string(1 << 20, '7')), std::string(128, '7') + "... (1048576 bytes)");
  // The cut never splits a UTF-8 sequence: "é" is 0xC3 0xA9, and byte 128 would be its second byte.
  std::string utf8 = std::string(127, 'a');
  for (int i = 0; i < 100; ++i)
    utf8 += "\xC3\xA9";
  EXPECT_EQ(clipped(utf8), std::string(127, 'a') + "... (327 bytes)");
}

TEST(Text, ClippedMessageCutsEachQuotedValueAndTheWhole)
{
  // sdformat's words for a value it cannot read quote the value whole.
  const std::string value(600000, '9');
  const std::string message = "Invalid argument. Unable to set value [" + value + "] for key [pose].";
  EXPECT_EQ(clippedMessage(message),
            "Invalid argument. Unable to set value [" + std::string(128, '9') + "... (600000 bytes)] for key [pose].");
  EXPECT_EQ(clippedMessage("link 'a' is not unique."), "link 'a' is not unique.");
  // Many short parts: the whole is cut after 1024 bytes.
  std::string many;
  for (int i = 0; i < 300; ++i)
    many += "[x] ";
  const std::string cut = clippedMessage(many);
  EXPECT_EQ(cut, many.substr(0, 1024) + "... (1200 bytes)");
}

TEST(Timing, SecondsSinceCountsTheSteadyClock)
{
  const auto start = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double seconds = secondsSince(start);
  EXPECT_GE(seconds, 0.02);
  EXPECT_LT(seconds, 10.0);
}

std::string shell()
{
  std::string path;
  return findOnPath("sh", path);
}

TEST(Subprocess, CapturesOutputErrorsAndExitStatus)
{
  ASSERT_FALSE(shell().empty());
  const SubprocessResult result = runSubprocess(shell(), { "sh", "-c", "printf out; printf err >&2; exit 3" });
  EXPECT_EQ(result.out, "out");
  EXPECT_EQ(result.err, "err");
  EXPECT_TRUE(result.exited());
  EXPECT_EQ(result.exitStatus(), 3);
  EXPECT_FALSE(result.succeeded());
  EXPECT_EQ(result.describeEnd(), "exit status 3");
  EXPECT_TRUE(runSubprocess(shell(), { "sh", "-c", "exit 0" }).succeeded());
}

TEST(Subprocess, StandardStreamsAndFolderAsAsked)
{
  SubprocessOptions options;
  // Nothing to read by default: /dev/null.
  EXPECT_EQ(runSubprocess(shell(), { "sh", "-c", "cat; printf end" }, options).out, "end");
  options.stderr_mode = ChildStream::NULL_DEVICE;
  EXPECT_EQ(runSubprocess(shell(), { "sh", "-c", "printf err >&2" }, options).err, "");
  test::TempDir dir;
  options.working_directory = dir.path();
  EXPECT_EQ(runSubprocess(shell(), { "sh", "-c", "pwd" }, options).out, dir.path() + "\n");
}

TEST(Subprocess, FeedsInputWhileReadingOutput)
{
  // Far more than a pipe holds (64 KiB) both ways: the input must be written while the output is read.
  SubprocessOptions options;
  options.stdin_mode = ChildStream::PIPE;
  for (int i = 0; i < 100000; ++i)
    options.input += "line " + std::to_string(i) + "\n";
  const SubprocessResult echoed = runSubprocess(shell(), { "sh", "-c", "cat" }, options);
  EXPECT_TRUE(echoed.succeeded()) << echoed.describeEnd();
  EXPECT_EQ(echoed.out, options.input);
  // A child that reads none of it: the write fails (EPIPE) without a SIGPIPE for this process.
  const SubprocessResult ignored = runSubprocess(shell(), { "sh", "-c", "exit 0" }, options);
  EXPECT_TRUE(ignored.succeeded()) << ignored.describeEnd();
}

TEST(Subprocess, TimeOutAndOutputLimitKillTheChild)
{
  SubprocessOptions options;
  options.timeout_s = 0.2;
  const auto start = std::chrono::steady_clock::now();
  const SubprocessResult slow = runSubprocess(shell(), { "sh", "-c", "exec sleep 30" }, options);
  EXPECT_LT(secondsSince(start), 10.0);
  EXPECT_TRUE(slow.timed_out);
  EXPECT_FALSE(slow.succeeded());
  EXPECT_EQ(slow.describeEnd(), "signal 9 (SIGKILL)");

  SubprocessOptions limited;
  limited.output_limit = 1000;
  const SubprocessResult endless = runSubprocess(shell(), { "sh", "-c", "while :; do echo y; done" }, limited);
  EXPECT_TRUE(endless.output_limit_exceeded);
  EXPECT_EQ(endless.out.size(), 1000u);
  EXPECT_FALSE(endless.succeeded());
}

TEST(Subprocess, TheTimeOutHoldsAfterTheChildClosesItsOutput)
{
  SubprocessOptions options;
  options.timeout_s = 0.3;
  const auto start = std::chrono::steady_clock::now();
  const SubprocessResult result =
      runSubprocess(shell(), { "sh", "-c", "exec >/dev/null 2>&1; exec sleep 30" }, options);
  EXPECT_LT(secondsSince(start), 10.0);
  EXPECT_TRUE(result.timed_out);
  EXPECT_EQ(result.describeEnd(), "signal 9 (SIGKILL)");
}

TEST(Subprocess, AKilledGroupTakesTheChildsOwnChildrenWithIt)
{
  // The child starts a grandchild that holds the output pipe open and writes its pid; the group
  // kill must end it too, or it would outlive the time-out.
  const std::string pid_file = testing::TempDir() + "/map_builder_grandchild.pid";
  std::remove(pid_file.c_str());
  SubprocessOptions options;
  options.timeout_s = 0.5;
  options.own_process_group = true;
  const std::string script = "sleep 60 & echo $! > '" + pid_file + "'; wait";
  const auto start = std::chrono::steady_clock::now();
  const SubprocessResult result = runSubprocess(shell(), { "sh", "-c", script }, options);
  EXPECT_LT(secondsSince(start), 10.0);
  EXPECT_TRUE(result.timed_out);
  std::ifstream in(pid_file);
  long grandchild = 0;
  ASSERT_TRUE(in >> grandchild);
  // Killed, and reaped by init in a moment: poll until it is gone.
  bool gone = false;
  for (int tries = 0; tries < 200 && !gone; ++tries)
  {
    gone = ::kill(pid_t(grandchild), 0) != 0;
    if (!gone)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(gone) << "the grandchild " << grandchild << " outlived the group kill";
  std::remove(pid_file.c_str());
}

TEST(Subprocess, TheChildsPeakMemoryIsReported)
{
  // A shell that holds about 40 MiB: its peak resident memory must show at least that.
  const SubprocessResult result =
      runSubprocess(shell(), { "sh", "-c", "x=$(head -c 41943040 /dev/zero | tr '\\0' a); echo ${#x}" });
  ASSERT_TRUE(result.succeeded()) << result.describeEnd();
  EXPECT_EQ(result.out, "41943040\n");
  EXPECT_GE(result.max_rss_kb, 40 * 1024);
}

TEST(Subprocess, AProgramThatCannotStartThrows)
{
  try
  {
    runSubprocess("/nonexistent/program", { "program" });
    FAIL() << "no exception";
  }
  catch (const SubprocessError& e)
  {
    EXPECT_EQ(std::string(e.what()), "cannot run /nonexistent/program: No such file or directory");
  }
}

TEST(Subprocess, FindOnPathSearchesTheFoldersInOrder)
{
  std::string path_value;
  const std::string sh = findOnPath("sh", path_value);
  EXPECT_FALSE(path_value.empty());
  EXPECT_TRUE(endsWith(sh, "/sh")) << sh;
  EXPECT_EQ(findOnPath("no_such_command_anywhere", path_value), "");
}

}  // namespace
}  // namespace map_builder::core
