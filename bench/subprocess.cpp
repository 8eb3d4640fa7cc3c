#include "subprocess.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <stdexcept>

namespace map_builder::bench
{
bool ChildOutput::succeeded() const
{
  return WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0;
}

ChildOutput runThisExecutable(const std::vector<std::string>& args)
{
  // Everything the child needs is built before fork(): the child only calls async-signal-safe functions.
  std::vector<char*> argv;
  for (const std::string& arg : args)
  {
    argv.push_back(const_cast<char*>(arg.c_str()));
  }
  argv.push_back(nullptr);
  int fds[2];
  if (pipe(fds) != 0)
  {
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  }
  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = fork();
  if (pid < 0)
  {
    close(fds[0]);
    close(fds[1]);
    throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0)
  {
    dup2(fds[1], STDOUT_FILENO);
    close(fds[0]);
    close(fds[1]);
    execv("/proc/self/exe", argv.data());
    _exit(127);
  }
  close(fds[1]);
  ChildOutput child;
  char buffer[4096];
  ssize_t got;
  while ((got = read(fds[0], buffer, sizeof(buffer))) > 0 || (got < 0 && errno == EINTR))
  {
    if (got > 0)
    {
      child.output.append(buffer, std::size_t(got));
    }
  }
  close(fds[0]);
  while (waitpid(pid, &child.wait_status, 0) < 0 && errno == EINTR)
  {
  }
  return child;
}

}  // namespace map_builder::bench
