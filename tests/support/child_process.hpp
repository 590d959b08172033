// Child processes for the multi-process tests: start one with its output in a
// file, wait for it with a timeout (killing it then), read its output.
// Every test ends every process it starts.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace mosaic::testing {

struct ChildProcess {
  pid_t pid = -1;
  std::string out_file;  // stdout and stderr
};

/// args[0] is the executable's path. pid is -1 when it cannot be started.
inline ChildProcess spawn(const std::vector<std::string>& args, const std::string& out_file) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ChildProcess p;
  p.out_file = out_file;
  if (posix_spawn(&p.pid, argv[0], &fa, nullptr, argv.data(), environ) != 0) p.pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return p;
}

/// Exit status, or -1 after killing the process at the timeout.
inline int wait_for(ChildProcess& p, double seconds) {
  if (p.pid <= 0) return -1;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (std::chrono::steady_clock::now() < end) {
    if (waitpid(p.pid, &status, WNOHANG) == p.pid) {
      p.pid = -1;
      return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(p.pid, SIGKILL);
  waitpid(p.pid, &status, 0);
  p.pid = -1;
  return -1;
}

/// Ends the process (SIGTERM, then SIGKILL after `grace` seconds).
inline void stop(ChildProcess& p, double grace = 2.0) {
  if (p.pid <= 0) return;
  kill(p.pid, SIGTERM);
  wait_for(p, grace);
}

inline std::string slurp(const std::string& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace mosaic::testing
