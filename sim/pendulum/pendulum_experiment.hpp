// The pendulum experiment of Section 3, run directly on the library (no
// middleware): pretraining of the reward and forward modules on random-action
// data (Section 3.1), then RL learning over the block schedule (Section 3.2).
// Each seed is fully determined by its number: three independent random
// streams (pretraining data, RL initial weights, plant initial states + noise).
#pragma once

#include <atomic>
#include <random>
#include <stdexcept>
#include <vector>

#include "mosaic/task/seed_stream.hpp"
#include "pendulum_config.hpp"

namespace mosaic {

/// One trial's outcome: one row of trials.csv.
struct TrialRecord {
  int seed = 0, block = 0, trial = 0;
  sim::SubEnvironment sub_environment = sim::SubEnvironment::purple;
  double cumulative_reward = 0.0;  // sum r dt, minus the over-rotation penalty
  bool over_rotated = false;
  int steps = 0;
  std::vector<double> mean_lambda_c;  // per RL module, over the trial's control steps
  std::vector<double> mean_td2;       // per RL module, over the trial's transitions
};

/// Reward and forward banks after Section 3.1's pretraining, with the data of
/// Figure 3b/3d: mean responsibility of each module per reward function
/// (row 0 R_l, row 1 R_r) and per dynamics (row 0 F_nowind, row 1 F_wind).
struct PretrainedModules {
  RewardModuleBank reward;
  ForwardModuleBank forward;
  Eigen::MatrixXd reward_responsibility;   // 2 x reward modules
  Eigen::MatrixXd forward_responsibility;  // 2 x forward modules
  double reward_log_evidence = 0.0, forward_log_evidence = 0.0;
  int samples = 0;
};

/// Figure 8's data for one sub-environment (library runner only: the value
/// modules live in the rl component on the container path): at the end of
/// the sub-environment's comparison block, the value function V_k of the RL
/// module k with the highest mean lambda_c over that block, on a grid over
/// (theta, theta_dot), and the block's last trial (theta, theta_dot per
/// step, the last entry its end point).
struct ValueFunctionPanel {
  sim::SubEnvironment sub_environment = sim::SubEnvironment::purple;
  int block = 0, module = 0;
  double module_lambda = 0.0;                 // its mean lambda_c over the block
  std::vector<double> theta, theta_dot;       // grid axes [rad], [rad/s]
  Eigen::MatrixXd value;                      // theta_dot x theta
  std::vector<Eigen::Vector2d> trajectory;    // the block's last trial
};

struct SeedResult {
  int seed = 0;
  std::vector<TrialRecord> trials;
  PretrainedModules modules;
  long long control_steps = 0;
  std::vector<ValueFunctionPanel> value_panels;  // purple and blue (Figure 8), when run on the library
};

/// A NaN or infinity appeared in the plant state: the seed stops here.
struct NonFiniteState : std::runtime_error {
  using std::runtime_error::runtime_error;
};

StateSpace pendulum_state_space();

/// theta(0) ~ U[-a, a] (wrapped), theta_dot(0) ~ U[-b, b] (Section 3.2). The
/// library runner and the plant component both draw through this, so their
/// random streams stay identical.
Eigen::Vector2d random_initial_state(const sim::PendulumTaskParams& task, std::mt19937_64& rng);

/// Over-rotation as terminal TD steps (Doya's "-1 for 1 s"): the reward rate
/// and the number of steps at the final state (see RLModuleBank::terminal_update).
using OverRotationTerminal = TerminalReward;
OverRotationTerminal over_rotation_terminal(const sim::PendulumTaskParams& task, double dt);

PretrainedModules pretrain_pendulum_modules(const PendulumExperimentConfig& config, const PretrainingParams& pretraining,
                                            std::mt19937_64& rng);

struct SeedCheckpointing;  // mosaic/task/checkpoint.hpp

/// Runs one seed. blocks_done (may be null) is incremented after each block.
/// With `checkpoints` (may be null) the seed writes a checkpoint at block
/// boundaries and, when resuming, continues from its last one (the numbers
/// are those of an uninterrupted run); throws CheckpointError for a file that
/// does not fit.
SeedResult run_pendulum_seed(const PendulumExperimentConfig& config, const Schedule& schedule,
                             const PretrainingParams& pretraining, int seed, std::atomic<int>* blocks_done = nullptr,
                             const SeedCheckpointing* checkpoints = nullptr);

}  // namespace mosaic
