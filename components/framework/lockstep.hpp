// What every lock-step component shares, whatever the task: the topic names
// of one control step, their QoS, the fields every message of step k copies
// from State(k), the pipelines' namespaces and seed shares, and the
// translation between message sequences and Eigen vectors.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <utility>
#include <vector>

#include "mosaic/bridge/qos.hpp"
#include "mosaic/core/control_step.hpp"
#include "mosaic/msg/State.hpp"
#include "mosaic/topics.hpp"  // topics::state etc., generated from idl/topics.yaml

namespace mosaic {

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

/// Pipeline j's share [first, first + count) of `seeds` seeds from `first_seed` over J pipelines.
std::pair<int, int> pipeline_seeds(int first_seed, int seeds, int j, int pipelines);

/// The topic `name` of pipeline j as seen from the run's namespace ("p<j>/name"), or `name` without pipelines.
std::string pipeline_topic(const std::string& name, int j, int pipelines);

inline Eigen::Map<const Eigen::VectorXd> as_vector(const std::vector<double>& v) {
  return {v.data(), static_cast<Eigen::Index>(v.size())};
}
inline std::vector<double> to_std(const Eigen::Ref<const Eigen::VectorXd>& v) { return {v.data(), v.data() + v.size()}; }

/// A learner's view of a State message (core Observation): x(k) and, after a
/// trial's first state, the transition k-1 -> k: x(k-1), u(k-1) as applied, r(k-1);
/// an action is wanted except at a trial's last state.
inline Observation observation_of(const msg::State& s) {
  Observation o;
  o.x = as_vector(s.x);
  o.has_transition = !s.trial_start;
  o.wants_action = !s.trial_end;
  if (o.has_transition) {
    o.x_prev = as_vector(s.x_prev);
    o.u_prev = as_vector(s.u_prev);
    o.r_prev = s.r_prev;
  }
  return o;
}

}  // namespace mosaic
