// Trial starts of the walker (Section 4) and whether a first step can be made
// from them at all.
//
// The shipped random starts (just after a left heel strike, stance rate
// 2.5-3.5 rad/s from 8-16 deg) leave the stance leg too slow to vault over its
// foot in about half of them, whatever the hip does (issue 13 item 5). A trial
// from such a start measures the start, not the controller. The first-step
// search decides, per start, whether some torque sequence of a stated class
// makes a first step; by default the trials start only from starts where one
// does (sim::WalkerTaskParams::start_distribution).
//
// "A first step" is what the runner counts as one (WalkerTrial::steps() >= 1):
// a heel strike of the swing foot under the scuffing rule before the trial
// ends (a fall, or trial_seconds).
#pragma once

#include <vector>

#include "walker_experiment.hpp"

namespace mosaic {

/// The outcome of the first-step search from one start.
struct FirstStepSearch {
  bool zero_torque = false;  // T = 0 throughout makes a first step
  bool bang_bang = false;    // some bang-bang sequence of the class makes one
  bool feasible() const { return zero_torque || bang_bang; }
  long long sequences = 0;   // torque sequences simulated (each to a step, a fall or the trial's end)
};

/// The search over torque sequences from `start`: T = 0 throughout, then
/// every bang-bang sequence T(t) = +-torque_limit that changes sign at most
/// `switches` times, at control-step boundaries (both first signs; a switch
/// at any step k >= 1 before the run ends). It stops at the first sequence
/// that steps. Sequences share their common prefix (a trial is copied at each
/// switch), which gives the same states as simulating each from the start.
FirstStepSearch search_first_step(const sim::WalkerParams& plant, const sim::WalkerTaskParams& task,
                                  const sim::WalkerState& start, int switches);

/// One seed's trial starts; counts: the search's verdict on the draws behind
/// them (WalkerStartCounts, walker_experiment.hpp).
struct WalkerStarts {
  std::vector<sim::WalkerState> states;  // one per trial, in trial order
  WalkerStartCounts counts;
};

/// Upper bound on draws per trial under the feasible distribution: a plant or
/// start range with (almost) no feasible start is an error, not a hang.
inline constexpr int kMaxStartDrawsPerTrial = 1000;

/// Seed `seed`'s `trials` starts: draws of random_walker_state from seed
/// stream 2, all of them (shipped) or, in the order drawn, those with a
/// feasible first step (feasible). Deterministic per (plant, task, seed), so
/// the library runner, the walker plant and the recorder agree. Throws
/// std::runtime_error when kMaxStartDrawsPerTrial * trials draws give too few.
WalkerStarts walker_trial_starts(const sim::WalkerParams& plant, const sim::WalkerTaskParams& task, int trials, int seed);

}  // namespace mosaic
