#include "app/process.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstring>

extern char** environ;

namespace pfmc::app {

std::string ProcessStatus::describe() const {
  if (!started) return "could not be started (" + start_error + ")";
  if (signal) return "was killed by signal " + std::to_string(signal);
  return "exited with status " + std::to_string(exit_code);
}

ProcessStatus run_process(const std::vector<std::string>& argv, bool quiet_stderr) {
  ProcessStatus st;
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  if (quiet_stderr) posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    st.start_error = std::strerror(rc);
    return st;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) {
      st.start_error = std::strerror(errno);
      return st;
    }
  st.started = true;
  if (WIFSIGNALED(status)) st.signal = WTERMSIG(status);
  else if (WIFEXITED(status)) st.exit_code = WEXITSTATUS(status);
  return st;
}

std::string command_line(const std::vector<std::string>& argv) {
  std::string s;
  for (const std::string& a : argv) {
    if (!s.empty()) s += ' ';
    s += a.find_first_of(" \t'\"") == std::string::npos ? a : "'" + a + "'";
  }
  return s;
}

}  // namespace pfmc::app
