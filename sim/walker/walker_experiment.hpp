// The walker experiment of Section 4 on the library: pretraining of 2 reward
// and 20 forward modules on random-action data, 40 RL modules derived by LQR,
// then walking trials from random initial states under MOSAIC-MR. Each seed is
// fully determined by its number (seed_stream: 0 pretraining data, 1 EM starts,
// 2 initial states).
#pragma once

#include <random>
#include <string>
#include <vector>

#include "walker_agent.hpp"
#include "walker.hpp"

namespace mosaic {

struct WalkerPretraining {
  int episodes = 400;              // random-action episodes
  double episode_seconds = 1.0;    // each ends earlier on a fall
  double action_hold = 0.05;       // a random torque U[-limit, limit] is held this long [s]
  double angle_range = 0.6;        // both leg angles ~ U[-a, a] at the start [rad]
  double stance_rate_range = 3.0;  // stance rate ~ U[-r, r] [rad/s]
  double swing_rate_range = 6.0;   // swing rate ~ U[-r, r] [rad/s]
  int em_iterations = 40;
  int restarts = 3;
};

struct WalkerExperimentConfig {
  std::string source = "(built-in)";
  int seeds = 10, first_seed = 0;
  int trials = 10;  // walking trials per seed, each from a random initial state
  sim::WalkerParams plant;
  sim::WalkerTaskParams task;
  WalkerPretraining pretraining, quick_pretraining{80, 1.0, 0.05, 0.6, 3.0, 6.0, 20, 2};
  RewardModuleBankParams reward;
  ForwardModuleBankParams forward;
  LqrDerivation lqr;
  ArbiterParams arbiter;

  WalkerExperimentConfig();
  /// Copies shared constants into the parts (dt, action cost, module counts).
  void propagate();
};

/// Strict YAML (file:line errors); unknown keys are errors.
WalkerExperimentConfig load_walker_config(const std::string& path);

StateSpace walker_state_space();

/// One trial's plant side: the walker, its reward (Eqs 35-36) and fall rule,
/// and the strides. The library runner and the walker plant component both
/// step through this, so their numbers are the same.
class WalkerTrial {
 public:
  WalkerTrial(const sim::WalkerParams& plant, const sim::WalkerTaskParams& task, sim::WalkerState start);

  const sim::WalkerState& state() const { return s_; }
  double time() const { return t_; }
  int steps() const { return static_cast<int>(strides_.size()); }
  bool fallen() const { return fallen_; }
  /// Trial over: fallen, or trial_seconds reached.
  bool done() const;
  sim::Leg swinging() const { return sim::other(s_.stance); }

  /// Applies u for one control step; returns r(k) = R_swing(x(k), u(k)) of
  /// the step's start (Eqs 35-36, with the plant's clip).
  double apply(double u);
  /// The torque the last apply() used, after the plant's clip [N m].
  double applied_torque() const { return applied_; }
  double dt() const { return walker_.params().dt; }
  const sim::WalkerStepEvent& last_event() const { return event_; }

  struct Stride {
    double time, length;  // heel-strike time [s], distance between the feet [m]
    sim::Leg landed;
  };
  const std::vector<Stride>& strides() const { return strides_; }

 private:
  sim::Walker walker_;
  sim::WalkerTaskParams task_;
  sim::WalkerState s_;
  double t_ = 0.0, applied_ = 0.0;
  bool fallen_ = false;
  sim::WalkerStepEvent event_;
  std::vector<Stride> strides_;
};

struct WalkerModules {
  RewardModuleBank reward;
  ForwardModuleBank forward;
  LqrModuleBank rl;
  /// Mean responsibility of each module on the pretraining data by the leg
  /// that swung (row 0 left, row 1 right).
  Eigen::MatrixXd reward_by_swing, forward_by_swing;
  int samples = 0;
};

WalkerModules pretrain_walker(const WalkerExperimentConfig& c, const WalkerPretraining& p, int seed);

/// One control step of a trial, for trajectory.csv and Figures 10-11.
struct WalkerSample {
  double time;
  Eigen::Vector4d x;
  sim::Leg stance;
  double u;
  bool heel_strike;
  Eigen::VectorXd lambda_c;  // 40
  int top_reward, top_forward;
};

struct WalkerTrialRecord {
  int seed = 0, trial = 0;
  int steps = 0;
  double seconds = 0.0;
  bool fell = false;
  double stride_mean = 0.0, stride_cv = 0.0;  // over heel strikes after the first second [m]
  int strides_after_first_second = 0;
  double cumulative_reward = 0.0;             // sum r dt
  std::vector<double> sum_lambda_c;           // per RL module, over the control steps
  std::vector<double> sum_lambda_c_left_swing, sum_lambda_c_right_swing;
  int top_switches = 0, top_switches_near_contact = 0;  // changes of the top RL module; within 0.05 s of a strike
};

/// One trial's bookkeeping, shared by the library runner and the walker plant
/// component so both write the same rows: per control step, before the plant
/// applies u, `step` records lambda_c (the responsibility u was mixed with),
/// the top reward and forward modules and, after the step, the row.
class WalkerTrialBook {
 public:
  WalkerTrialBook(int seed, int trial, int rl_modules, bool keep_trajectory);
  /// Call with the trial state before run.apply(u) ...
  void before(const WalkerTrial& run, const Eigen::Ref<const Eigen::VectorXd>& lambda_c, int top_reward, int top_forward);
  /// ... and after it, with the step's reward.
  void after(const WalkerTrial& run, double r);
  WalkerTrialRecord finish(const WalkerTrial& run);
  std::vector<WalkerSample>& trajectory() { return trajectory_; }

 private:
  WalkerTrialRecord rec_;
  bool keep_;
  int top_prev_ = -1;
  std::vector<double> switch_times_;
  std::vector<WalkerSample> trajectory_;
  WalkerSample pending_{};
};

/// How one seed's trial starts came about (walker_starts.hpp): draws of the
/// shipped random start examined, and how many of them, and of the starts
/// used, have a feasible first step under the search (and under zero torque).
struct WalkerStartCounts {
  int draws = 0, draws_feasible = 0, draws_zero_torque = 0, draws_bang_bang = 0;
  int starts = 0, starts_feasible = 0, starts_zero_torque = 0;
};

struct WalkerSeedResult {
  int seed = 0;
  WalkerStartCounts starts;
  WalkerModules modules;
  std::vector<WalkerTrialRecord> trials;
  std::vector<WalkerSample> trajectory;  // the seed's first trial
  long long control_steps = 0;
};

struct SeedCheckpointing;  // mosaic/task/checkpoint.hpp
/// With `checkpoints` (may be null) the seed writes a checkpoint after every
/// checkpoints->every trials (and its last) and, resuming, continues from its
/// last one (walker_checkpoint.hpp; the numbers are those of an
/// uninterrupted run); throws CheckpointError for a file that does not fit.
WalkerSeedResult run_walker_seed(const WalkerExperimentConfig& c, const WalkerPretraining& p, int seed,
                                 const SeedCheckpointing* checkpoints = nullptr);

/// Where the oracle linearises the plant's equations, with zero rates: at each
/// phase's goal posture of Eqs 35-36, or with both legs upright (mid-stance,
/// where the stance leg falls fastest).
/// every_step: at the current state and torque 0, anew at every control step
/// (the LQR re-solved each step). stand: not a walker: an LQR that holds the
/// static-balance posture on the stance leg (walker_stand_posture), from
/// trials started there; it tells how Eqs 35-36 rate standing still.
enum class OracleLinearization { goal, upright, every_step, stand };

/// The static-balance posture of left stance closest to Eqs 35-36's goal
/// (least squared posture error) whose holding torque stays within
/// `torque_share` of the torque limit: x = [theta_L, theta_R, 0, 0] with the
/// whole robot's centre of mass above the stance foot and the swing leg held
/// by the hip torque `torque` [N m].
struct WalkerStandPosture {
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  double torque = 0.0;
  double posture_error = 0.0;  // (theta_L - stance goal)^2 + (theta_R - swing goal)^2 [rad^2]
};
/// Share of the torque limit the standing controller's holding torque may use
/// (ours): the rest is its margin to catch deviations.
inline constexpr double kStandTorqueShare = 0.8;
WalkerStandPosture walker_stand_posture(const sim::WalkerParams& plant, const sim::WalkerTaskParams& task,
                                        double torque_share);

/// A control experiment, not MOSAIC-MR: the same trials driven by two LQR
/// controllers derived from the plant's own equations (linearised at `at`)
/// and the true reward, chosen by the true stance leg. It tells whether the
/// controller class can walk at all, apart from learning and selection. Fills
/// trials only (no modules).
WalkerSeedResult run_walker_oracle_seed(const WalkerExperimentConfig& c, int seed,
                                        OracleLinearization at = OracleLinearization::goal);

/// How many of the modules, largest first, carry `share` of the summed responsibility.
int modules_carrying(const std::vector<double>& sum_lambda, double share);

struct WalkerSummary {
  std::string controller = "mosaic-mr";  // or "oracle-lqr-goal" / "oracle-lqr-upright" (run_walker_oracle_seed)
  int seeds = 0, trials = 0;
  double mean_steps = 0;
  int min_steps = 0, falls = 0;
  int rl_modules_used_95 = 0;             // median over seeds
  std::vector<int> rl_modules_used_95_per_seed;
  int rl_modules_used_95_left = 0, rl_modules_used_95_right = 0;  // median, while that leg swings
  double stride_cv = 0, stride_cv_max = 0;  // mean and max over trials with >= 2 strides after 1 s
  double top_switch_near_contact = 0;      // fraction of top-module changes within 0.05 s of a heel strike
  double wall_seconds = 0, peak_rss_mb = 0;
  long long control_steps = 0;
  WalkerStartCounts starts;               // summed over seeds
  /// Mean of cumulative_reward / seconds over the trials, and over those that
  /// ran trial_seconds without a fall ([1/s]; NaN when there is none):
  /// -(mean posture error of Eqs 35-36) - mean S(u).
  double reward_rate = 0, reward_rate_no_fall = 0;
  int trials_no_fall = 0;
  int deadline_misses = 0;                 // component runs: Actions that missed the plant's deadline
};

WalkerSummary summarize_walker(const std::vector<WalkerSeedResult>& seeds);

/// trials.csv, trajectory.csv, modules.json, summary.json, each atomically
/// (an oracle run has no modules: trials.csv and summary.json only).
void write_walker_outputs(const std::string& dir, const WalkerExperimentConfig& c,
                          const std::vector<WalkerSeedResult>& seeds, const WalkerSummary& s);

}  // namespace mosaic
