// The fused in-process control step (README "Speed and memory", issue 12
// target 1). When one process hosts a pipeline's four learner components
// (reward, forward, rl, arbiter: the generic plug-ins of components/), the
// container gives them one FusedStep. The reward component then takes
// State(k) and, in the same call, each stage runs on the numbers the stages
// before it left in the step's StepFrame (core types, passed by reference):
// reward_stage, forward_stage, rl_stage, arbiter_stage, then learn_stage
// with lambda_c(k), in the order MosaicMrLearner::step runs them, so the
// numbers are those of the library learner and of a distributed run, byte
// for byte.
//
// Each component stays its own plug-in with its own checkpoints, seeds and
// parameters, and keeps every topic it publishes. A message a lock-step
// peer waits for (the plant's Action and RL responsibility, the walker
// plant's reward and forward responsibilities: readers the component
// required at the start) is built on every step, so a resend of State(k)
// replays it as on the message path; any other only while it has a reader
// (Publisher::has_readers: a live monitor, from the step it matches on).
// What no longer runs per step is what carried the numbers between the four
// components inside the process: their messages, three of the four State
// deliveries, checks and observations, the inboxes. The forward, rl and arbiter components still read State with
// a matching subscription (bridge Node::create_matching_subscription), so
// a plant, ours or another's (README "The lock-step protocol"), sees its
// four learners' readers as before.
//
// The container fuses a pipeline only when all four are in the process,
// in-process delivery is on, and the process does not journal (a rejoin
// replays one component's inputs as messages); `--learner-step messages`
// keeps the message path. The four share the pipeline's executor lane
// (one thread at a time), so the step touches each component on the thread
// that runs its strand.
//
// A plant that opts in (FusedPlant) and is in the same process takes the
// step itself (`--learner-step fused`, the default; `learners` leaves the
// plant on messages): it publishes State(k) for readers elsewhere, hands it
// to FusedStep::take, and reads u(k), lambda_c(k) and delta(k) from the
// frame in the same call. Then the arbiter's Action and RL responsibility
// (and the reward and forward responsibilities the walker's plant reads)
// have no lock-step reader left in the process and are built only while
// someone else reads them, as the other learner topics; the plant's own
// readers of them, and the reward component's of State, are matching
// subscriptions, so the graph a DDS tool sees does not change. The plant
// shares the learners' lane too (it is replicated per pipeline as they are).
#pragma once

#include <Eigen/Dense>
#include <array>
#include <memory>

#include "mosaic/core/control_step.hpp"
#include "mosaic/msg/State.hpp"

namespace mosaic {

/// One control step's numbers, passed between the stages of a fused step.
/// Filled in stage order; the pointers point into each component's own
/// stage outputs and stay valid until the component's next step.
struct StepFrame {
  const msg::State* state = nullptr;   // State(k), alive for the whole step
  Observation obs;                     // observe(State(k)), once for all stages
  RewardStageOutput reward;            // lambda^r, r_hat (Eqs 1-5, 21)
  const ForwardStage* forward = nullptr;  // lambda^f, xdot_hat, J (Eqs 11-16, 22)
  RlStageOutput rl;                    // TD errors, greedy actions (Eqs 20, 28)
  const Eigen::VectorXd* lambda_c = nullptr;  // Eqs 17, 19, 23, 24
  const Eigen::VectorXd* u = nullptr;         // u(k) (Eq 29); null at a trial's last state
};

/// A learner component's side of a fused step.
class FusedStage {
 public:
  enum Role { reward, forward, rl, arbiter, roles };
  virtual ~FusedStage();
  virtual Role role() const = 0;
  /// Step k: this stage on `f` (the stages before it have run), its results into `f`.
  virtual void fused_step(StepFrame& f) = 0;
  /// After every stage of step k (the rl component learns with lambda_c(k)).
  virtual void fused_after(StepFrame&) {}
  /// State(k) came again (the plant lost an answer): publish once more
  /// what this stage published for step k.
  virtual void publish_again() = 0;
  /// The head of the step (the reward stage) takes State(k) from a plant
  /// that drives the step (FusedStep::take) and runs it; the other stages
  /// never get this call.
  virtual void take_state(const msg::State&) {}
};

/// A plant component that can drive its pipeline's fused step (see the top
/// of this file). The container hands it the pipeline's FusedStep in its
/// ComponentContext only when the four learners are fused in the same
/// process; otherwise it runs the lock-step protocol on messages. Its
/// contract: when it drives, it reads every learner number it waits for on
/// the message path from the frame (u and lambda_c; the walker's plant also
/// lambda_r and lambda_f), so the learners require no lock-step reader of
/// their messages and build them only for readers elsewhere.
class FusedPlant {
 public:
  virtual ~FusedPlant();
};

/// A pipeline's fused step: the container makes one per pipeline and hands
/// it to the four components in their ComponentContext; each joins it in
/// configure. The reward component, which takes the State, runs the rest.
class FusedStep {
 public:
  void join(FusedStage& stage) { stages_[stage.role()] = &stage; }
  /// Set by the container before any component is configured: the
  /// pipeline's plant takes the step (take), so the learners do not wait
  /// for their State or the plant for its Action and RL responsibility.
  void drive_by_plant() { plant_drives_ = true; }
  bool plant_drives() const { return plant_drives_; }
  bool complete() const {
    for (const FusedStage* s : stages_)
      if (!s) return false;
    return true;
  }
  /// The frame the reward stage fills for State(k).
  StepFrame& frame() { return frame_; }
  /// The forward, rl and arbiter stages of the frame's step, then the rl
  /// component's learning (called by the reward stage after its own).
  void run_after_reward() {
    for (int r = FusedStage::forward; r < FusedStage::roles; ++r) stages_[r]->fused_step(frame_);
    for (FusedStage* s : stages_) s->fused_after(frame_);
  }
  void replay() {
    for (FusedStage* s : stages_) s->publish_again();
  }
  /// The plant's call: State(k) (its own published sample, alive until it
  /// publishes the next) through the four stages; the frame with their
  /// answers (lambda_c, u, the TD errors), or null when the head refused
  /// the State (then it has counted and logged why). What a stage throws
  /// goes up the plant's call: the container ends the run naming the plant,
  /// with the stage's message.
  const StepFrame* take(const msg::State& s) {
    frame_.state = nullptr;
    frame_.lambda_c = nullptr;
    stages_[FusedStage::reward]->take_state(s);
    return frame_.state == &s && frame_.lambda_c ? &frame_ : nullptr;
  }

 private:
  bool plant_drives_ = false;
  std::array<FusedStage*, FusedStage::roles> stages_{};
  StepFrame frame_;
};

}  // namespace mosaic
