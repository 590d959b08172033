// What the walker components read from their parameters: the experiment file
// (launch_scripts/walker.yaml, the one the library runner uses) with the
// container's --config, --seeds, --first-seed and --quick applied.
#pragma once

#include <string>

#include "framework/component.hpp"
#include "framework/parameters.hpp"
#include "walker_experiment.hpp"
#include "walker_starts.hpp"

namespace mosaic {

struct WalkerRun {
  RunParameters params;  // as given (config.seeds and first_seed are this pipeline's share)
  WalkerExperimentConfig config;
  WalkerPretraining pretraining;
  std::string run_id;
  std::string out_dir;
  int pipeline = 0;   // this copy's pipeline; -1: made once, reads every pipeline (the recorder)
  int pipelines = 1;
};

/// Declares the run parameters on `p` (framework/parameters.hpp); the caller
/// declares its own and calls p.finish(). With --pipelines J, pipeline j's
/// copy gets its seed share (pipeline_seeds); a component made once
/// (pipeline -1) keeps every seed.
WalkerRun load_walker_run(Parameters& p);

/// Seed `seed`'s pretrained modules (reward and forward banks, LQR modules),
/// the same the library runner builds; cached per process, so a component
/// that needs them in configure() and at the end pays once.
const WalkerModules& walker_modules(const WalkerRun& run, int seed);

/// Seed `seed`'s trial starts (walker_trial_starts: the library runner's),
/// cached per process: the plant draws them at the seed's start and the
/// recorder counts them at the end, and the search for a feasible first step
/// behind each start (walker_starts.hpp) is worth paying once. The starts
/// depend only on the experiment file (plant, task, trials) and the seed.
const WalkerStarts& walker_run_starts(const WalkerRun& run, int seed);

/// Pretrains every seed of the run into the process's cache, one thread per
/// core: called in configure(), before the lock-step run (no Action deadline
/// covers it), and by the plant before it writes modules.json.
void pretrain_all(const WalkerRun& run);

}  // namespace mosaic
