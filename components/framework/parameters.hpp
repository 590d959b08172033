// A component's parameters, declared as rclcpp's declare_parameter does: each
// call reads one key with its default and its check; finish() rejects every
// key no call declared, naming the component, the key and the keys it knows.
// A plug-in receives only its name and its parameters (ComponentContext): the
// container turns the run's options (--config, --seeds, --first-seed, --quick,
// --out, --algorithm, --tau, --pipelines) into overrides of the run-wide
// parameters below, which override the launch file's values.
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <set>
#include <string>

#include "framework/component.hpp"
#include "framework/lockstep.hpp"

namespace mosaic {

class Parameters {
 public:
  explicit Parameters(const ComponentContext& ctx);

  bool has(const std::string& key) const { return node_ && node_.IsMap() && node_[key].IsDefined(); }
  /// Each returns the value of `key` (or `def` when absent) after `check`
  /// (returns "" or the problem) passes; a wrong type or a failed check throws
  /// std::runtime_error "<source>: component '<name>': <key>: <problem>".
  std::string string(const std::string& key, const std::string& def);
  double number(const std::string& key, double def, const std::function<std::string(double)>& check = {});
  int integer(const std::string& key, int def, const std::function<std::string(int)>& check = {});
  bool boolean(const std::string& key, bool def);
  /// Marks `key` as known without reading it (a parameter a caller reads itself).
  void known(const std::string& key) { declared_.insert(key); }
  /// Throws naming the first key nobody declared.
  void finish() const;
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;
  const std::string& where() const { return where_; }

 private:
  YAML::Node get(const std::string& key);
  YAML::Node node_;
  std::string where_;
  std::set<std::string> declared_;
};

/// The run-wide parameters every component of a run is given (the container's
/// overrides), declared by the task's loader; a component uses the ones it needs.
struct RunParameters {
  std::string config;     // the experiment YAML (required)
  std::string run_id = "run";
  int seeds = 0;          // > 0: overrides the experiment file's seeds
  int first_seed = -1;    // >= 0: overrides its first_seed
  bool quick = false;     // the short schedule and pretraining
  std::string out_dir;    // where the run's files go
  std::string algorithm;  // "" or mosaic-mr|flat|mmrl (pendulum)
  double tau = 0.0;       // > 0: overrides the experiment file's tau [s]
  int pipeline = 0;       // this copy's pipeline; -1: made once, reads every pipeline
  int pipelines = 1;
  // Checkpoints (framework/checkpoints.hpp): the folder ("" none), every how
  // many blocks, and the cuts to resume from ("" start afresh; one "seed:block"
  // per pipeline, ";"-separated).
  std::string checkpoint_dir;
  int checkpoint_every = 10;
  std::string resume_cuts;
  // Readers outside the run (a live monitor, an rclpy or cyclonedds recorder)
  // that each plant's trial-summary writer waits for, beside the run's own
  // recorder, before step 0. Trial summaries are reliable and transient-local,
  // but a reader that has not matched the writer before the writer's process
  // ends gets nothing: a --quick run is over in half a second, sooner than a
  // Python participant on a loaded host finishes discovery. 0: wait for none.
  int observers = 0;
  // restart: rejoin (framework/journal.hpp): `journal`, every learner of this
  // process journals its inputs beside its checkpoints; `rejoin`, this process
  // was restarted alone and joins the run where it is, from its own latest
  // checkpoint and journal, instead of starting it.
  bool journal = false;
  bool rejoin = false;
};
RunParameters declare_run_parameters(Parameters& p);

/// A plant's lock-step wait (StepDeadline): `action_deadline` [s, default 5]
/// per wait, and `deadline_misses_to_fail` misses in a row [default 12, so a
/// minute] after which the run has failed.
StepDeadline declare_step_deadline(Parameters& p);

/// The override map the container adds to every component's parameters.
YAML::Node run_parameter_overrides(const RunParameters& r, bool has_config, bool has_out);

}  // namespace mosaic
