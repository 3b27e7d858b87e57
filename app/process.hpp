// Running another program without a shell: an argument vector, no quoting,
// no word splitting, so a path with spaces or quotes is passed as it is.
#pragma once

#include <string>
#include <vector>

namespace pfmc::app {

/// How a child process ended.
struct ProcessStatus {
  bool started = false;  ///< false: it could not be run at all (not found, not executable)
  int exit_code = -1;    ///< its exit status when it exited
  int signal = 0;        ///< the signal that ended it, or 0
  bool ok() const { return started && signal == 0 && exit_code == 0; }
  /// "exited with status 1", "was killed by signal 9", "could not be started (…)".
  std::string describe() const;
  std::string start_error;
};

/// Runs argv[0] (looked up on PATH when it has no slash) with argv and waits.
/// Its stdout (and, with quiet_stderr, its stderr) goes to /dev/null.
ProcessStatus run_process(const std::vector<std::string>& argv, bool quiet_stderr);

/// The command as one line for messages: arguments with spaces are quoted.
std::string command_line(const std::vector<std::string>& argv);

}  // namespace pfmc::app
