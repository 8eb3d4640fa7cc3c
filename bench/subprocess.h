#pragma once
// map_builder_bench's one way of starting a process: this executable again, its stdout captured.

#include <string>
#include <vector>

namespace map_builder::bench
{
/// What a child printed on stdout, and how it ended (waitpid()'s status).
struct ChildOutput
{
  std::string output;
  int wait_status = 0;

  /// Exited on its own with status 0.
  bool succeeded() const;
};

/**
 * Runs this executable (/proc/self/exe) with `args` (args[0] is the name it sees) and waits for it;
 * its stderr is the bench's own. @throws std::runtime_error when it cannot be started.
 */
ChildOutput runThisExecutable(const std::vector<std::string>& args);

}  // namespace map_builder::bench
