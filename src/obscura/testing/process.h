#pragma once

#include <string>
#include <vector>

namespace obscura::testing {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs `command` through /bin/sh and captures its output (for end-to-end CLI tests).
CommandResult run_command(const std::string& command);

// Runs `argv` (argv[0] the program path, output discarded) and SIGKILLs it once `seconds`
// have passed, unless it ended before. For crash-safety tests.
struct KilledRun {
  bool killed = false;   // true: it was still running and got SIGKILL
  int exit_code = -1;    // when it ended by itself
  double seconds = 0;    // how long it ran
};
KilledRun run_and_kill_after(const std::vector<std::string>& argv, double seconds);

// Quotes one argument for /bin/sh.
std::string shell_quote(const std::string& argument);

}  // namespace obscura::testing
