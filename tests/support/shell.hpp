// What the tests that drive whole programs share: read a file, make a fresh
// temporary folder, run a shell command for its exit status, count running
// processes by pattern (every test checks it leaves none behind), write the
// two-process launch file of the fused-learner tests.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "scratch.hpp"

namespace mosaic::test {

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// An empty folder <gtest temp>/<prefix>-<pid>-<name>, made anew (and removed if the test passes).
inline std::filesystem::path temp(const std::string& prefix, const std::string& name) {
  const std::filesystem::path p =
      scratch(std::filesystem::path(::testing::TempDir()) / (prefix + "-" + std::to_string(::getpid()) + "-" + name));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

/// The command's exit status (-1 when a signal ended it).
inline int sh(const std::string& cmd) {
  const int raw = std::system(cmd.c_str());
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

inline int count_processes(const std::string& pattern) {
  FILE* f = ::popen(("pgrep -fc -- '" + pattern + "'").c_str(), "r");
  int n = 0;
  if (f) {
    if (std::fscanf(f, "%d", &n) != 1) n = 0;
    ::pclose(f);
  }
  return n;
}

/// A launch file at `file` with two processes, the pendulum's plant and
/// recorder in `plant` and its four learners in `learners` (which fuse
/// them, framework/fused_step.hpp), on the shipped experiment and QoS files
/// of `source`; `plant_parameters` (a YAML map, or "") goes to the plant.
inline void write_fused_learners_launch(const std::filesystem::path& file, const std::string& source,
                                        const std::string& plant_parameters = "") {
  std::ofstream(file) << "run:\n  namespace: pendulum\n  dds: cyclonedds\n  transport: loopback\n  parameters: " << source
                      << "/launch_scripts/pendulum.yaml\n  qos: " << source << "/launch_scripts/qos.yaml\n"
                      << "processes:\n"
                         "  - name: plant\n    components:\n"
                         "      - {plugin: mosaic::PendulumPlant, name: plant"
                      << (plant_parameters.empty() ? "" : ", ros__parameters: " + plant_parameters)
                      << "}\n"
                         "      - {plugin: mosaic::Recorder, name: recorder}\n"
                         "  - name: learners\n    components:\n"
                         "      - {plugin: mosaic::RewardModules, name: reward}\n"
                         "      - {plugin: mosaic::ForwardModules, name: forward}\n"
                         "      - {plugin: mosaic::RlModules, name: rl}\n"
                         "      - {plugin: mosaic::Arbiter, name: arbiter}\n";
}

}  // namespace mosaic::test
