// Checkpoints of the walker experiment (mosaic/task/checkpoint.hpp): what one
// seed of the library runner, or one walker component, needs to continue
// from a trial boundary bit for bit. The walker has no block schedule: each
// trial is a block of its own (State.block the 1-based trial, State.trial 1), so
// `--checkpoint-every N` counts trials.
#pragma once

#include <string>
#include <vector>

#include "mosaic/task/checkpoint.hpp"
#include "walker_experiment.hpp"

namespace mosaic {

/// The content key of a library-runner walker run's checkpoints: the
/// experiment file's bytes (none: the built-in values) and every option that
/// changes a seed's numbers as the runner applies them (quick pretraining,
/// trials, tau bit for bit, the tau rule and kappa, the start distribution).
/// Throws CheckpointError naming the file if it cannot be read.
std::string walker_checkpoint_key(const std::string& config_path, const WalkerExperimentConfig& c, bool quick);

/// Section 4's pretrained modules: the reward and forward banks, their
/// responsibilities by swing leg and the sample count. The LQR-derived value
/// modules carry nothing learned: restore_walker_modules derives them again
/// from the restored banks, as a modules file's loader does (walker_run.cpp).
void put_walker_modules(Checkpoint& c, const WalkerModules& m);
/// Into `m`, made here with the run's bank parameters; all or nothing.
WalkerModules restore_walker_modules(const Checkpoint& c, const WalkerExperimentConfig& config);

/// A trial record as one row of numbers, with the trial's control steps and
/// its trajectory samples (trial 0 of a seed has them) for the recorder:
/// seed, trial, steps, seconds, fell, stride mean, stride CV, strides after
/// 1 s, cumulative reward, top switches, near contact, control steps,
/// samples, then sum lambda_c, its left-swing and right-swing parts (K each).
struct WalkerTrialRow {
  WalkerTrialRecord record;
  long long control_steps = 0, samples = 0;
};
std::vector<double> walker_trial_row(const WalkerTrialRow& t);
/// Throws CheckpointError "<source>: row <i>: ..." when a field is out of range.
WalkerTrialRow walker_trial_from_row(const std::vector<double>& row, int rl_modules, const std::string& source, size_t index);
inline size_t walker_trial_row_width(int rl_modules) { return 13 + 3 * static_cast<size_t>(rl_modules); }

/// One sample of a seed's first trial (trajectory.csv) as a row: seed, its
/// index, time, x (4), stance (0 left, 1 right), u, heel strike, top reward
/// and forward modules, lambda_c (K).
struct WalkerSampleRow {
  int seed = 0;
  long long index = 0;
  WalkerSample sample;
};
std::vector<double> walker_sample_row(const WalkerSampleRow& s);
WalkerSampleRow walker_sample_from_row(const std::vector<double>& row, int rl_modules, const std::string& source, size_t index);
inline size_t walker_sample_row_width(int rl_modules) { return 12 + static_cast<size_t>(rl_modules); }

}  // namespace mosaic
