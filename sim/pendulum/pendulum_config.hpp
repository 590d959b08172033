// Configuration of the pendulum experiment (Section 3): every constant of the
// paper is a named parameter here, defaulting to the paper's value, and can be
// set from a YAML file (launch_scripts/pendulum.yaml lists them all).
#pragma once

#include <string>

#include "pendulum_agents.hpp"
#include "pendulum.hpp"

namespace mosaic {

/// Block schedule (Figure 2c, footnote 2). Block numbers are 1-based.
/// Part 1 cycles purple, cyan, blue, green; part 2 alternates purple, cyan;
/// part 3 alternates blue, green.
struct Schedule {
  int part1_blocks = 40;
  int part2_blocks = 20;
  int part3_blocks = 20;
  int trials_per_block = 100;

  int blocks() const { return part1_blocks + part2_blocks + part3_blocks; }
  sim::SubEnvironment at(int block) const;
  /// The last block of sub-environment s: the paper's comparison block (59, 60, 79, 80).
  int compare_block(sim::SubEnvironment s) const;
};

struct PretrainingParams {
  int trials = 1000;        // random-action trials, each in a random sub-environment
  /// Length of a random-action trial [s]. Short trials from uniform initial
  /// states cover the state space evenly; long ones mostly see the pendulum
  /// hanging down, where RL never needs the models to be good.
  double trial_seconds = 1.0;
  int em_iterations = 20;   // batch EM iterations (Eqs 7-9)
  int restarts = 3;         // EM starts; the one with the highest log evidence is kept
};

struct PendulumExperimentConfig {
  std::string source = "(defaults)";  // where the values came from, for messages
  sim::PendulumParams plant;
  sim::PendulumTaskParams task;
  Schedule schedule;
  Schedule quick_schedule{4, 2, 2, 10};
  PretrainingParams pretraining;
  PretrainingParams quick_pretraining{200, 1.0, 10, 2};
  RewardModuleBankParams reward;
  ForwardModuleBankParams forward;
  PendulumAgentSetup agent;
  int seeds = 10;
  int first_seed = 0;

  PendulumExperimentConfig();
  /// Values that depend on others (dt, torque limit, action cost) are copied
  /// into the module parameters; call after any change.
  void propagate();
};

/// Reads a YAML experiment file over the defaults. Throws ConfigError with
/// "file:line: message" on an unknown key, a wrong type or a bad value.
PendulumExperimentConfig load_pendulum_config(const std::string& path);

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace mosaic
