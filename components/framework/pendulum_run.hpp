// What every pendulum component reads from its parameters: the experiment
// file (the same launch_scripts/pendulum.yaml the library runner uses), with
// --quick and --seeds applied, and the topic names of one control step.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "component.hpp"
#include "experiment/pendulum_experiment.hpp"
#include "mosaic/msg/State.hpp"
#include "mosaic/topics.hpp"  // topics::state etc., generated from idl/topics.yaml

namespace mosaic {

struct PendulumRun {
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
PendulumRun load_pendulum_run(const ComponentContext& context);

/// For the components that are MOSAIC-MR's parts (reward, forward, rl,
/// arbiter): throws, naming the way out, when the run asks for another algorithm.
void require_mosaic_mr(const PendulumRun& run, const ComponentContext& context);

/// Pipeline j's share [first, first + count) of `seeds` seeds from `first_seed` over J pipelines.
std::pair<int, int> pipeline_seeds(int first_seed, int seeds, int j, int pipelines);

/// The topic `name` of pipeline j as seen from the run's namespace ("p<j>/name"), or `name` without pipelines.
std::string pipeline_topic(const std::string& name, int j, int pipelines);

/// Seed `seed`'s reward and forward banks after Section 3.1's pretraining
/// (seed stream 1): the same modules the library runner builds.
PretrainedModules pretrained_modules(const PendulumRun& run, int seed);

/// Pretrains every seed of the run (one thread per core) into the process's
/// cache. Components call it in configure(), before the lock-step run starts,
/// so no Action deadline ever covers a pretraining (1.4 s per seed; ten
/// distributed runs on 2 cores used to miss the first Action's 5 s deadline).
void pretrain_all(const PendulumRun& run);

/// The fields every message of step k carries, copied from State(k).
template <class M>
void stamp(M& m, const msg::State& s) {
  m.run_id = s.run_id;
  m.step = s.step;
  m.sim_time = s.sim_time;
}

/// The lock-step topics: profile "lockstep" (reliable, volatile, keep-all, no deadline; a QoS file may redefine it).
bridge::Qos lockstep_qos();
/// trial_summary: profile "lockstep_log" (reliable, transient-local, keep-last 1000: late joiners get the last 1000 trials).
bridge::Qos trial_summary_qos();

inline Eigen::Map<const Eigen::VectorXd> as_vector(const std::vector<double>& v) {
  return {v.data(), static_cast<Eigen::Index>(v.size())};
}
inline std::vector<double> to_std(const Eigen::Ref<const Eigen::VectorXd>& v) { return {v.data(), v.data() + v.size()}; }

/// A learner's view of a State message: x(k) and, after a trial's first
/// state, the transition k-1 -> k: x(k-1), u(k-1) as applied [N m], r(k-1).
/// Observation is AgentObservation (pendulum) or WalkerObservation.
template <class Observation>
Observation observation_of(const msg::State& s) {
  Observation o;
  o.x = as_vector(s.x);
  o.has_transition = !s.trial_start;
  if (o.has_transition) {
    o.x_prev = as_vector(s.x_prev);
    o.u_prev = s.u_prev.at(0);
    o.r_prev = s.r_prev;
  }
  return o;
}

}  // namespace mosaic
