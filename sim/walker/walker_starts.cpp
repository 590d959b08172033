#include "walker_starts.hpp"

#include <stdexcept>
#include <string>

#include "mosaic/task/seed_stream.hpp"

namespace mosaic {

namespace {

bool steps_under_zero_torque(WalkerTrial run, long long& sequences) {
  ++sequences;
  while (!run.done() && run.steps() == 0) run.apply(0.0);
  return run.steps() >= 1;
}

/// `run` stands at a control-step boundary from which T [N m] is applied.
/// True when T held to the end, or with a switch to -T at a later boundary
/// (recursively, `switches` of them at most), makes a first step.
bool bang_bang_steps(WalkerTrial run, double T, int switches, long long& sequences) {
  ++sequences;
  for (bool first = true; !run.done() && run.steps() == 0; first = false) {
    // A switch at this boundary: the sequence so far, then -T. Not at the
    // branch's own first boundary, where it would undo the switch just made.
    if (!first && switches > 0 && bang_bang_steps(run, -T, switches - 1, sequences)) return true;
    run.apply(T);
  }
  return run.steps() >= 1;
}

}  // namespace

FirstStepSearch search_first_step(const sim::WalkerParams& plant, const sim::WalkerTaskParams& task,
                                  const sim::WalkerState& start, int switches) {
  FirstStepSearch out;
  const WalkerTrial run(plant, task, start);
  out.zero_torque = steps_under_zero_torque(run, out.sequences);
  for (double sign : {1.0, -1.0}) {
    if (bang_bang_steps(run, sign * plant.torque_limit, switches, out.sequences)) {
      out.bang_bang = true;
      break;
    }
  }
  return out;
}

WalkerStarts walker_trial_starts(const sim::WalkerParams& plant, const sim::WalkerTaskParams& task, int trials, int seed) {
  using Distribution = sim::WalkerTaskParams::StartDistribution;
  WalkerStarts out;
  std::mt19937_64 rng = seed_stream(seed, 2);
  const long long max_draws = static_cast<long long>(kMaxStartDrawsPerTrial) * trials;
  while (static_cast<int>(out.states.size()) < trials) {
    if (out.counts.draws >= max_draws)
      throw std::runtime_error("walker: only " + std::to_string(out.states.size()) + " of " + std::to_string(trials) +
                               " trial starts with a feasible first step in " + std::to_string(out.counts.draws) +
                               " draws (seed " + std::to_string(seed) + "); widen the initial_* ranges or use "
                               "start_distribution: shipped");
    const sim::WalkerState s = sim::random_walker_state(task, plant.slope, rng);
    WalkerStartCounts& n = out.counts;
    ++n.draws;
    const FirstStepSearch f = search_first_step(plant, task, s, task.feasibility_switches);
    n.draws_feasible += f.feasible() ? 1 : 0;
    n.draws_zero_torque += f.zero_torque ? 1 : 0;
    n.draws_bang_bang += f.bang_bang ? 1 : 0;
    if (task.start_distribution == Distribution::feasible && !f.feasible()) continue;
    out.states.push_back(s);
    ++n.starts;
    n.starts_feasible += f.feasible() ? 1 : 0;
    n.starts_zero_torque += f.zero_torque ? 1 : 0;
  }
  return out;
}

}  // namespace mosaic
