#include "map_builder/util/subprocess.h"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <thread>

#include "map_builder/util/errors.h"

extern char** environ;

namespace map_builder::core
{
namespace
{
/// The pipes of one child; every end still open is closed on destruction.
struct Pipes
{
  int in[2] = { -1, -1 };
  int out[2] = { -1, -1 };
  int err[2] = { -1, -1 };

  ~Pipes()
  {
    for (int* pipe : { in, out, err })
      for (int e = 0; e < 2; ++e)
        closeEnd(pipe[e]);
  }
  static void closeEnd(int& fd)
  {
    if (fd >= 0)
      ::close(fd);
    fd = -1;
  }
};

/// posix_spawn's file actions, destroyed on every path.
struct FileActions
{
  posix_spawn_file_actions_t actions;
  FileActions() { posix_spawn_file_actions_init(&actions); }
  ~FileActions() { posix_spawn_file_actions_destroy(&actions); }
  FileActions(const FileActions&) = delete;
  FileActions& operator=(const FileActions&) = delete;
};

[[noreturn]] void cannotRun(const std::string& program, int error)
{
  throw SubprocessError("cannot run " + program + ": " + std::strerror(error));
}

/**
 * write() to a pipe whose reader may have gone: that raises SIGPIPE, which would end this whole process.
 * The signal is blocked on this thread for the call and, if the write raised it, taken back.
 */
ssize_t writeWithoutSigpipe(int fd, const char* data, std::size_t size)
{
  sigset_t pipe_only, previous, pending;
  sigemptyset(&pipe_only);
  sigaddset(&pipe_only, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_only, &previous);
  sigpending(&pending);
  const bool already_pending = sigismember(&pending, SIGPIPE) == 1;
  const ssize_t written = ::write(fd, data, size);
  const int error = errno;
  if (written < 0 && error == EPIPE && !already_pending)
  {
    const timespec no_wait = { 0, 0 };
    while (sigtimedwait(&pipe_only, nullptr, &no_wait) < 0 && errno == EINTR)
    {
    }
  }
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  errno = error;
  return written;
}
}  // namespace

bool SubprocessResult::exited() const
{
  return WIFEXITED(wait_status);
}

int SubprocessResult::exitStatus() const
{
  return exited() ? WEXITSTATUS(wait_status) : -1;
}

bool SubprocessResult::succeeded() const
{
  return !timed_out && !output_limit_exceeded && exitStatus() == 0;
}

std::string SubprocessResult::describeEnd() const
{
  if (exited())
    return "exit status " + std::to_string(exitStatus());
  const int signal = WTERMSIG(wait_status);
  const char* abbreviation = sigabbrev_np(signal);
  return "signal " + std::to_string(signal) + (abbreviation ? std::string(" (SIG") + abbreviation + ")" : "");
}

SubprocessResult runSubprocess(const std::string& program, const std::vector<std::string>& argv,
                               const SubprocessOptions& options)
{
  Pipes pipes;
  if (pipe2(pipes.out, O_CLOEXEC) != 0 ||
      (options.stderr_mode == ChildStream::PIPE && pipe2(pipes.err, O_CLOEXEC) != 0) ||
      (options.stdin_mode == ChildStream::PIPE && pipe2(pipes.in, O_CLOEXEC) != 0))
    cannotRun(program, errno);

  FileActions file_actions;
  posix_spawn_file_actions_t* actions = &file_actions.actions;
  if (options.stdin_mode == ChildStream::NULL_DEVICE)
    posix_spawn_file_actions_addopen(actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  else if (options.stdin_mode == ChildStream::PIPE)
    posix_spawn_file_actions_adddup2(actions, pipes.in[0], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(actions, pipes.out[1], STDOUT_FILENO);
  if (options.stderr_mode == ChildStream::NULL_DEVICE)
    posix_spawn_file_actions_addopen(actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  else if (options.stderr_mode == ChildStream::PIPE)
    posix_spawn_file_actions_adddup2(actions, pipes.err[1], STDERR_FILENO);
  if (!options.working_directory.empty())
    posix_spawn_file_actions_addchdir_np(actions, options.working_directory.c_str());
  std::vector<std::string> args = argv;
  std::vector<char*> arg_pointers;
  for (std::string& arg : args)
    arg_pointers.push_back(arg.data());
  arg_pointers.push_back(nullptr);

  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  if (options.own_process_group)
  {
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attributes, 0);
  }
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, program.c_str(), actions, &attributes, arg_pointers.data(), environ);
  posix_spawnattr_destroy(&attributes);
  // The child holds its ends now; ours must go, or the reads below would never see the end of its output.
  Pipes::closeEnd(pipes.in[0]);
  Pipes::closeEnd(pipes.out[1]);
  Pipes::closeEnd(pipes.err[1]);
  if (spawned != 0)
    cannotRun(program, spawned);
  if (pipes.in[1] >= 0)
  {
    // A child that does not read its input must not stall the reading of its output.
    ::fcntl(pipes.in[1], F_SETFL, ::fcntl(pipes.in[1], F_GETFL) | O_NONBLOCK);
    if (options.input.empty())
      Pipes::closeEnd(pipes.in[1]);
  }

  SubprocessResult result;
  std::string* sinks[3] = { &result.out, &result.err, nullptr };
  pollfd fds[3] = { { pipes.out[0], POLLIN, 0 }, { pipes.err[0], POLLIN, 0 }, { pipes.in[1], POLLOUT, 0 } };
  int* ends[3] = { &pipes.out[0], &pipes.err[0], &pipes.in[1] };
  std::size_t input_written = 0;
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(options.timeout_s));
  bool killed = false;
  for (;;)
  {
    bool open = false;
    for (int f = 0; f < 3; ++f)
    {
      fds[f].fd = *ends[f];
      open = open || fds[f].fd >= 0;
    }
    if (!open)
      break;
    int wait_ms = -1;
    if (options.timeout_s > 0.0)
    {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
      if (left <= 0)
      {
        result.timed_out = true;
        break;
      }
      wait_ms = int(std::min<long long>(left, 1000));
    }
    const int ready = poll(fds, 3, wait_ms);
    if (ready < 0 && errno != EINTR)
      break;
    for (int f = 0; f < 3 && ready > 0; ++f)
    {
      if (fds[f].fd < 0 || fds[f].revents == 0)
        continue;
      if (sinks[f] == nullptr)
      {
        const ssize_t n =
            writeWithoutSigpipe(fds[f].fd, options.input.data() + input_written, options.input.size() - input_written);
        if (n > 0)
          input_written += std::size_t(n);
        // A child that exits without reading everything (EPIPE) ends its input; so does the last byte.
        if ((n < 0 && errno != EINTR && errno != EAGAIN) || input_written == options.input.size())
          Pipes::closeEnd(*ends[f]);
        continue;
      }
      char buffer[65536];
      const ssize_t n = ::read(fds[f].fd, buffer, sizeof(buffer));
      if (n > 0)
        sinks[f]->append(buffer, std::size_t(n));
      else if (n == 0 || errno != EINTR)
        Pipes::closeEnd(*ends[f]);
      if (options.output_limit > 0 && sinks[f]->size() > options.output_limit)
      {
        sinks[f]->resize(options.output_limit);
        result.output_limit_exceeded = true;
        killed = true;
      }
    }
    if (killed)
      break;
  }
  for (int* end : ends)
    Pipes::closeEnd(*end);
  const auto killChild = [&]() { ::kill(options.own_process_group ? -pid : pid, SIGKILL); };
  rusage usage{};
  bool reaped = false;
  if (result.timed_out || result.output_limit_exceeded)
    killChild();
  else if (options.timeout_s > 0.0)
  {
    // Its output has ended, but it may still run: the time-out holds until it exits.
    auto pause = std::chrono::milliseconds(1);
    for (;;)
    {
      const pid_t done = wait4(pid, &result.wait_status, WNOHANG, &usage);
      if (done == pid || (done < 0 && errno != EINTR))
      {
        reaped = done == pid;
        break;
      }
      if (std::chrono::steady_clock::now() >= deadline)
      {
        result.timed_out = true;
        killChild();
        break;
      }
      std::this_thread::sleep_for(pause);
      pause = std::min(pause * 2, std::chrono::milliseconds(50));
    }
  }
  while (!reaped && wait4(pid, &result.wait_status, 0, &usage) < 0 && errno == EINTR)
  {
  }
  result.max_rss_kb = usage.ru_maxrss;
  return result;
}

std::string findOnPath(const std::string& command, std::string& path_value)
{
  const char* value = std::getenv("PATH");
  path_value = value == nullptr ? "" : value;
  std::istringstream dirs(path_value);
  for (std::string dir; std::getline(dirs, dir, ':');)
  {
    const std::filesystem::path candidate = std::filesystem::path(dir.empty() ? "." : dir) / command;
    std::error_code error;
    if (std::filesystem::is_regular_file(candidate, error) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate.string();
  }
  return "";
}

}  // namespace map_builder::core
