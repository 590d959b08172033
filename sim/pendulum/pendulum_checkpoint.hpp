// Checkpoints of the pendulum experiment (mosaic/task/checkpoint.hpp): what
// one seed of the library runner, or one pendulum component, needs to
// continue from a block boundary bit for bit.
#pragma once

#include <string>
#include <vector>

#include "mosaic/task/checkpoint.hpp"
#include "pendulum_experiment.hpp"

namespace mosaic {

/// The content key of a pendulum run's checkpoints: the experiment file's
/// bytes (none: the built-in values), the algorithm, tau (bit for bit) and
/// whether the quick schedule and pretraining are in use. Throws
/// CheckpointError naming the file if it cannot be read.
std::string pendulum_checkpoint_key(const std::string& config_path, Algorithm algorithm, double tau, bool quick);

/// Section 3.1's pretrained modules (banks, Figure 3's tables, log evidences, samples).
void put_pretrained(Checkpoint& c, const PretrainedModules& m);
/// Into `m`, whose banks are built with the run's parameters; all or nothing.
void restore_pretrained(const Checkpoint& c, PretrainedModules& m);

/// A trial record as one row of numbers (seed, block, trial, sub-environment,
/// cumulative reward, over-rotated, steps, mean lambda_c..., mean td2...) and back.
std::vector<double> trial_row(const TrialRecord& t);
/// Throws CheckpointError "<source>: row <i>: ..." when a field is out of range.
TrialRecord trial_from_row(const std::vector<double>& row, int rl_modules, const std::string& source, size_t index);
inline size_t trial_row_width(int rl_modules) { return 7 + 2 * static_cast<size_t>(rl_modules); }

}  // namespace mosaic
