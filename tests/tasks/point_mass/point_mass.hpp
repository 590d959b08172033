// A point mass on a line: the third task, written only against the public
// task interface (components/core, components/task, and for its plug-ins
// components/framework) to show that a new task is one folder (README
// "Adding your own plant").
//
// State x = [p, v]: position p [m] and velocity v [m/s], neither periodic.
// Action u: force [N], clipped to |u| <= force_limit.
// Dynamics (two "dynamics": the frictions mu_1, mu_2 [N s/m]), one Euler step
// of dt [s], no noise:
//     a = (u - mu v) / m,   p' = p + dt v,   v' = v + dt a
// Reward (two "reward functions": the targets p*_1, p*_2 [m]):
//     r = -(p - p*)^2 - 1/2 c u^2
// Only + - * / in this order, no libm: a plant in another language (the
// Python plant beside this file) gets the same doubles bit for bit.
//
// Sub-environment e = 0..3 is (target e / 2, friction e % 2); block b of the
// schedule (1-based) runs sub-environment (b - 1) % 4. Trial n of a seed
// (0-based over the run) starts from initial_state(seed, n), a documented
// stateless generator (splitmix64) that any plant can implement.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "mosaic/core/arbiter.hpp"
#include "mosaic/core/forward_module_bank.hpp"
#include "mosaic/core/reward_module_bank.hpp"
#include "mosaic/core/rl_module_bank.hpp"
#include "mosaic/core/state_space.hpp"

namespace mosaic::point_mass {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Config {
  std::string source;  // the experiment file ("" : built-in values)
  int seeds = 2, first_seed = 0;
  // plant
  double mass = 1.0;                          // m [kg]
  std::array<double, 2> frictions{2.0, 6.0};  // mu_1, mu_2 [N s/m]
  double force_limit = 4.0;                   // |u| <= limit [N]
  double dt = 0.05;                           // Euler step = control step [s]
  // task
  std::array<double, 2> targets{-0.5, 0.5};  // p*_1, p*_2 [m]
  double action_cost = 0.1;                  // c of 1/2 c u^2 [reward / N^2]
  double trial_seconds = 4.0;
  double initial_position_range = 1.5;  // p(0) ~ U[-range, range) [m]
  double initial_velocity_range = 0.5;  // v(0) ~ U[-range, range) [m/s]
  // schedule
  int blocks = 16, trials_per_block = 10;
  // pretraining (random actions, Section 3.1's recipe)
  int pretraining_trials = 200;
  double pretraining_trial_seconds = 2.0;
  int em_iterations = 20, em_restarts = 3;
  // learners
  RewardModuleBankParams reward;
  ForwardModuleBankParams forward;
  RLModuleBankParams rl;
  ArbiterParams arbiter;

  Config();
  /// Copies the plant's and the task's numbers into the learners' parameters.
  void propagate();
  int steps_per_trial() const;
  int trials() const { return blocks * trials_per_block; }
};

/// Reads an experiment file (`task: point_mass`) strictly; errors name file:line.
Config load_config(const std::string& path);

StateSpace state_space();  // [p, v], no periodic coordinate

constexpr int kSubEnvironments = 4;
int target_of(int env);
int friction_of(int env);
/// "target<i>-friction<j>" (1-based), the trials.csv label.
std::string sub_environment_name(int env);
/// Sub-environment of block b (1-based).
int sub_environment_of_block(int block);

double clip_force(const Config& c, double u);
/// One Euler step under force u (already clipped) and friction mu.
Eigen::Vector2d step(const Config& c, const Eigen::Vector2d& x, double u, double mu);
double reward(const Config& c, int env, const Eigen::Vector2d& x, double u);

/// splitmix64 (Steele, Lea, Flood 2014): z += 0x9e3779b97f4a7c15;
/// z = (z ^ z >> 30) * 0xbf58476d1ce4e5b9; z = (z ^ z >> 27) * 0x94d049bb133111eb; z ^ z >> 31.
std::uint64_t splitmix64(std::uint64_t z);
/// Trial n's (0-based within the seed) start: with h_i = splitmix64(seed * 2^32 + 2 n + i)
/// and w_i = (h_i >> 11) * 2^-53 in [0, 1),  p = P (2 w_0 - 1),  v = V (2 w_1 - 1).
Eigen::Vector2d initial_state(const Config& c, int seed, int n);

/// Seed `seed`'s pretrained reward and forward banks: batch EM (Eqs 7-9) on
/// random-action episodes in random sub-environments, all drawn from seed stream 1.
struct Modules {
  RewardModuleBank reward;
  ForwardModuleBank forward;
};
Modules pretrain(const Config& c, int seed);
/// Seed `seed`'s NGNet value modules (initial weights from seed stream 2).
RLModuleBank value_modules(const Config& c, int seed);
/// "A", "B", ... for the RL modules.
std::vector<std::string> rl_module_ids(const Config& c);

/// One row of trials.csv.
struct TrialRecord {
  int seed = 0, block = 0, trial = 0, env = 0, steps = 0;
  double cumulative_reward = 0.0;      // sum of r dt over the trial
  std::vector<double> mean_lambda_c;   // over the trial's action steps
};
/// trials.csv: seed,block,trial,sub_environment,cumulative_reward,steps,lambda_c_A,...
/// (17 significant digits, %.17g), written beside its name and renamed into place.
void write_trials(const std::filesystem::path& dir, const Config& c, const std::vector<TrialRecord>& trials);

/// The library reference: seed `seed` through the schedule with core::MosaicMrLearner, no DDS.
std::vector<TrialRecord> run_seed(const Config& c, int seed);

}  // namespace mosaic::point_mass
