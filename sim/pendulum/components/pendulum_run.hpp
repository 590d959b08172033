// What every pendulum component reads from its parameters: the experiment
// file (the same launch_scripts/pendulum.yaml the library runner uses), with
// --quick and --seeds applied, and the topic names of one control step.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "framework/component.hpp"
#include "framework/lockstep.hpp"
#include "framework/parameters.hpp"
#include "pendulum_experiment.hpp"

namespace mosaic {

struct PendulumRun {
  RunParameters params;  // as given (seeds and first_seed below are this pipeline's share)
  PendulumExperimentConfig config;
  Schedule schedule;
  PretrainingParams pretraining;
  std::string run_id;
};

/// Parameters: config (path, required unless the container's --config),
/// run_id (default "run"), algorithm and tau (else the container's
/// --algorithm / --tau, else the experiment file's). With
/// --pipelines J, a pipeline's copy gets its contiguous share of the seeds
/// (seeds are dealt in order, the first N mod J pipelines one more); an
/// aggregating component (pipeline -1) gets them all.
/// Declares the run parameters on `p` (the caller declares its own and calls
/// p.finish()).
PendulumRun load_pendulum_run(Parameters& p);

/// For the components that are MOSAIC-MR's parts (reward, forward, rl,
/// arbiter): throws, naming the way out, when the run asks for another algorithm.
void require_mosaic_mr(const PendulumRun& run);

/// How many RL modules the run's learner reports (Responsibility and
/// TrialSummary sizes): flat RL one, MMRL one per forward module, MOSAIC-MR its own.
size_t reported_rl_modules(const PendulumRun& run);

/// Seed `seed`'s reward and forward banks after Section 3.1's pretraining
/// (seed stream 1): the same modules the library runner builds.
const PretrainedModules& pretrained_modules(const PendulumRun& run, int seed);

/// Pretrains every seed of the run (one thread per core) into the process's
/// cache. Components call it in configure(), before the lock-step run starts,
/// so no Action deadline ever covers a pretraining (1.4 s per seed; ten
/// distributed runs on 2 cores used to miss the first Action's 5 s deadline).
void pretrain_all(const PendulumRun& run);

}  // namespace mosaic
