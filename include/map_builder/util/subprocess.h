#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace map_builder::core
{
/// Where a child's standard input or standard error goes (its standard output is always captured).
enum class ChildStream
{
  NULL_DEVICE,  ///< /dev/null
  INHERIT,      ///< this process's own
  PIPE,         ///< stdin: fed SubprocessOptions::input, then closed; stderr: captured into SubprocessResult::err
};

/// How runSubprocess() runs a program.
struct SubprocessOptions
{
  ChildStream stdin_mode = ChildStream::NULL_DEVICE;
  std::string input;  ///< the child's whole standard input when stdin_mode is PIPE
  ChildStream stderr_mode = ChildStream::PIPE;
  std::string working_directory;  ///< "" keeps this process's
  double timeout_s = 0.0;         ///< > 0: the child is killed (SIGKILL) once it has run this long, exited or not
  std::size_t output_limit = 0;   ///< > 0: the child is killed once stdout or stderr holds more bytes than this
  /// The child leads a process group of its own, and a kill (time-out, output limit) ends the whole group:
  /// what it started itself dies with it rather than living on, holding its pipes open.
  bool own_process_group = false;
};

/// What a finished child left.
struct SubprocessResult
{
  std::string out;      ///< its standard output (cut at the limit when output_limit_exceeded)
  std::string err;      ///< its standard error, when captured
  int wait_status = 0;  ///< as waitpid() gives it
  bool timed_out = false;
  bool output_limit_exceeded = false;
  /// its peak resident memory [KiB] (getrusage's ru_maxrss; posix_spawn's child shares this process's
  /// memory until it execs, so the peak is at least this process's own at the start)
  long max_rss_kb = 0;

  /// Whether it exited by itself (not killed by a signal, a time-out or the limit included).
  bool exited() const;
  /// Its exit status; -1 when it did not exit().
  int exitStatus() const;
  /// Whether it exited with status 0 within the time and the output limit.
  bool succeeded() const;
  /// "exit status N" or "signal N (SIGSEGV)" (a time-out and the output limit are SIGKILL).
  std::string describeEnd() const;
};

/**
 * Runs `program` (a path: no PATH search, see findOnPath()) with `argv` (argv[0] included) and the
 * environment of this process, reads its standard output (and standard error with ChildStream::PIPE) while
 * it runs, and waits for it. Nothing is printed; a child that writes to an inherited stream writes there.
 * @throws SubprocessError ("cannot run <program>: <reason>") when the pipes cannot be made or the program
 *         cannot be started (missing, not executable).
 */
SubprocessResult runSubprocess(const std::string& program, const std::vector<std::string>& argv,
                               const SubprocessOptions& options = SubprocessOptions());

/**
 * The first executable file `command` in the folders of PATH (an empty entry being the working directory,
 * as the shell has it), or "". `path_value` receives PATH ("" when unset), for messages.
 */
std::string findOnPath(const std::string& command, std::string& path_value);

}  // namespace map_builder::core
