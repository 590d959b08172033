// What every lock-step component shares, whatever the task: the topic names
// of one control step, their QoS, the fields every message of step k copies
// from State(k), the pipelines' namespaces and seed shares, and the
// translation between message sequences and Eigen vectors.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "mosaic/bridge/qos.hpp"
#include "mosaic/core/control_step.hpp"
#include "mosaic/msg/Responsibility.hpp"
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

/// Input checks for messages from other processes: each returns "" when the
/// message fits the run, else why not (a component drops it and counts it).
/// How far ahead of the step a component is working on a message may be; a
/// lock-step peer is never more than one step ahead, so anything beyond this
/// is not this run's, and holding it would let input grow memory without bound.
inline constexpr uint64_t kLockstepWindow = 64;
/// "" when every value is finite.
inline std::string finite_or_why(const std::vector<double>& v, const char* field) {
  for (double x : v)
    if (!std::isfinite(x)) return std::string(field) + " is not finite";
  return "";
}
/// "" when v has `size` entries (or may be empty and is).
inline std::string size_or_why(const std::vector<double>& v, size_t size, const char* field, bool may_be_empty = false) {
  if (v.size() == size || (may_be_empty && v.empty())) return "";
  return std::string(field) + " has " + std::to_string(v.size()) + " entries, expected " + std::to_string(size);
}
/// A State of this run for a learner of an n-state, m-action task.
std::string state_misfit(const msg::State& s, const std::string& run_id, int n, int m);
/// A Responsibility of this run over `modules` modules, every value finite.
std::string responsibility_misfit(const msg::Responsibility& r, const std::string& run_id, size_t modules);
/// Messages a component dropped, with the first few reasons logged to stderr.
class DropCounter {
 public:
  explicit DropCounter(std::string component) : component_(std::move(component)) {}
  void drop(const char* topic, uint64_t step, const std::string& why);
  /// True when the message fits (`why` empty) and its step lies in
  /// [first, first + kLockstepWindow): the steps being worked on; else drops it.
  bool admit(const char* topic, uint64_t step, uint64_t first, const std::string& why);
  uint64_t count() const { return count_; }
  std::string status() const { return count_ ? "dropped " + std::to_string(count_) + " messages that did not fit the run" : ""; }

 private:
  std::string component_;
  uint64_t count_ = 0;
};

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
