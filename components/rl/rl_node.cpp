// RL component: the task's value modules (Eqs 20, 25-28; NGNet learned by TD
// or LQR-derived, components/core/value_modules.hpp).
//
// Ports (lock-step QoS):
//   subscribes state, reward/estimate, forward/prediction   (step k)
//              rl/responsibility                            lambda_c(k) from the arbiter
//   publishes  rl/candidates   mosaic_msgs/RlCandidates     delta_k(k-1 -> k), u_k at x(k)
// Parameters: config, run_id, task (else the experiment file's).
//
// Step k is taken once State(k), RewardEstimate(k) and ForwardPrediction(k)
// are here and step k-1's learning (learn_stage with lambda_c(k-1)) is done:
// the core's rl_stage, then learn_stage, in the order the library learner
// runs them. In a fused step (framework/fused_step.hpp) the same stages run
// on the step's frame: rl_stage after the forward stage, learn_stage after
// the arbiter's, and rl/candidates goes out only to a reader that wants it.
#include <algorithm>
#include <cmath>

#include "framework/checkpoints.hpp"
#include "framework/journal.hpp"
#include "framework/component.hpp"
#include "framework/fused_step.hpp"
#include "framework/learner_task.hpp"
#include "framework/lockstep.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class RlNode final : public Component, public FusedStage {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    task_ = make_learner_task(ctx);
    terminal_ = task_->terminal_reward();
    n_ = task_->state_space().dim();
    m_ = task_->action_dim();
    K_ = static_cast<int>(task_->rl_module_ids().size());
    run_id_ = task_->run_id();
    pub_ = Replayable<msg::RlCandidates>(node.create_publisher<msg::RlCandidates>(topics::rl_candidates, lockstep_qos()));
    auto q = lockstep_qos();
    fused_ = ctx.fused;
    if (fused_) {
      // The step's frame brings State(k), r_hat, xdot_hat, J and lambda_c(k)
      // (framework/fused_step.hpp); the State reader is there for the plant to see.
      s1_ = node.create_matching_subscription<msg::State>(topics::state, q);
      require_writers(s1_);
      fused_->join(*this);
    } else {
      subscribe(node);
    }
    // Resuming: the value modules of the cut's seed as they were at the cut's end.
    ckpt_ = ComponentCheckpoints(ctx.name, task_->name(), task_->run_parameters());
    resume_at_cut(blocks_, ckpt_, journal_, {&pub_}, [&](const Checkpoint& c, ResumeCut cut) {
      seed_ = cut.seed;
      rl_ = task_->value_modules(seed_);
      restore_value_modules(c, "rl", *rl_);
      next_step_ = static_cast<uint64_t>(c.integer("next_step"));
    });
  }
  bool done() const override { return done_; }
  std::string status() const override { return drops_.status(); }
  bool can_rejoin() const override { return true; }

  Role role() const override { return FusedStage::rl; }
  void fused_step(StepFrame& f) override {
    const msg::State& s = *f.state;
    begin_step(s);
    f.rl = rl_stage(*rl_, f.obs, f.reward.r_hat, f.forward->xdot_hat, f.forward->J);  // Eqs 20, 28
    sent_ = pub_.publisher()->has_readers();
    if (sent_) publish_candidates(s, f.rl);
  }
  void fused_after(StepFrame& f) override {
    const msg::State& s = *f.state;
    learn_stage(*rl_, f.obs, *f.lambda_c);  // Eqs 25-27
    if (s.trial_end && s.terminal) rl_->terminal(as_vector(s.x), terminal_, *f.lambda_c);
    if (s.run_end) done_ = true;
  }
  void publish_again() override {
    if (sent_) pub_.replay();
  }

 private:
  /// The message path: the four inputs, each from its topic.
  void subscribe(bridge::Node& node) {
    const bridge::Qos q = lockstep_qos();
    // Every message is input from another process: checked (misfit), then held
    // until its step is taken, within kLockstepWindow steps of it (shared, not copied).
    using Owner = std::shared_ptr<const void>;
    // (The callbacks are also the journal's: a rejoin replays the inputs through them.)
    const auto on_state = [this](const msg::State& m, const Owner& owner) {
      // State(k) seen before: the plant lost an answer of step k or k-1 (lockstep.hpp Replayable).
      if (m.step < next_state_ && same_text(m.run_id, run_id_)) return pub_.replay();
      if (accept("state", m.step, state_misfit(m, run_id_, n_, m_))) {
        states_.put(m.step, m, owner);
        next_state_ = std::max(next_state_, m.step + 1);
      }
      pump();
    };
    const auto on_reward = [this](const msg::RewardEstimate& m, const Owner& owner) {
      const char* why = !same_text(m.run_id, run_id_) ? "another run's" : std::isfinite(m.r_hat) ? "" : "r_hat is not finite";
      if (accept("reward/estimate", m.step, why)) rewards_.put(m.step, m, owner);
      pump();
    };
    const auto on_prediction = [this](const msg::ForwardPrediction& m, const Owner& owner) {
      if (accept("forward/prediction", m.step, prediction_misfit(m))) preds_.put(m.step, m, owner);
      pump();
    };
    const auto on_responsibility = [this](const msg::Responsibility& m, const Owner& owner) {
      const std::string why = responsibility_misfit(m, run_id_, static_cast<size_t>(K_));
      if (accept("rl/responsibility", m.step, why)) resps_.put(m.step, m, owner);
      pump();
    };
    s1_ = node.create_shared_subscription<msg::State>(topics::state, q, on_state);
    s2_ = node.create_shared_subscription<msg::RewardEstimate>(topics::reward_estimate, q, on_reward);
    s3_ = node.create_shared_subscription<msg::ForwardPrediction>(topics::forward_prediction, q, on_prediction);
    s4_ = node.create_shared_subscription<msg::Responsibility>(topics::rl_responsibility, q, on_responsibility);
    tags_ = {journal_.topic<msg::State>(on_state), journal_.topic<msg::RewardEstimate>(on_reward),
             journal_.topic<msg::ForwardPrediction>(on_prediction), journal_.topic<msg::Responsibility>(on_responsibility)};
    require_readers(pub_.publisher(), 1);
    require_writers(s1_);
    require_writers(s2_);
    require_writers(s3_);
    require_writers(s4_);
  }
  /// Held when it fits and its step is the one being taken or within the window after it.
  bool accept(const char* topic, uint64_t step, const std::string& why) {
    return drops_.admit(topic, step, learning_pending_ ? pending_.step : next_step_, why);
  }
  /// "" when a ForwardPrediction fits the run (the reason is built only when it does not).
  std::string prediction_misfit(const msg::ForwardPrediction& m) const {
    const size_t n = static_cast<size_t>(n_), nm = static_cast<size_t>(n_ * m_);
    const bool dims = m.state_dim == static_cast<uint32_t>(n_) && m.action_dim == static_cast<uint32_t>(m_);
    if (same_text(m.run_id, run_id_) && has_size(m.xdot_hat, n, true) && has_size(m.input_jacobian, nm, true) && dims &&
        all_finite(m.xdot_hat) && all_finite(m.input_jacobian)) [[likely]]
      return {};
    return why_prediction_misfits(m);
  }
  /// Why a ForwardPrediction does not fit (out of the control step's code: cold).
  [[gnu::noinline, gnu::cold]] std::string why_prediction_misfits(const msg::ForwardPrediction& m) const {
    const size_t n = static_cast<size_t>(n_), nm = static_cast<size_t>(n_ * m_);
    const bool dims = m.state_dim == static_cast<uint32_t>(n_) && m.action_dim == static_cast<uint32_t>(m_);
    if (m.run_id != run_id_) return "another run's";
    std::string why = size_or_why(m.xdot_hat, n, "xdot_hat", true);
    if (why.empty()) why = size_or_why(m.input_jacobian, nm, "input_jacobian", true);
    if (why.empty() && !dims)
      why = "state_dim x action_dim " + std::to_string(m.state_dim) + " x " + std::to_string(m.action_dim) + ", expected " +
            std::to_string(n_) + " x " + std::to_string(m_);
    if (why.empty()) why = finite_or_why(m.xdot_hat, "xdot_hat");
    if (why.empty()) why = finite_or_why(m.input_jacobian, "input_jacobian");
    return why;
  }
  void pump() {
    for (;;) {
      if (learning_pending_) {
        const msg::Responsibility* resp = resps_.find(pending_.step);
        if (!resp) return;
        journal_.used(tags_.responsibility, *resp);
        lambda_c_ = as_vector(resp->responsibility);
        learn_stage(*rl_, pending_obs_, lambda_c_);  // Eqs 25-27
        if (pending_.trial_end && pending_.terminal) rl_->terminal(as_vector(pending_x_), terminal_, lambda_c_);
        resps_.drop_through(pending_.step);
        learning_pending_ = false;
        if (pending_.run_end) done_ = true;
      }
      if (states_.empty()) return;
      const uint64_t k = states_.first_step();
      const msg::RewardEstimate* r = rewards_.find(k);
      const msg::ForwardPrediction* p = preds_.find(k);
      if (!r || !p) return;
      step(states_.first(), *r, *p);
      next_step_ = k + 1;
      states_.drop_through(k);
      rewards_.drop_through(k);
      preds_.drop_through(k);
    }
  }

  /// Step k begins: a block that has ended (its last learning, and any
  /// terminal update, done) is the cut's model; a new seed's modules.
  void begin_step(const msg::State& s) {
    checkpoint_at_block_end(blocks_, ckpt_, journal_, static_cast<int>(s.seed), static_cast<int>(s.block), s.step, [&](Checkpoint& c) {
      put_value_modules(c, "rl", *rl_);
    });
    if (!rl_ || static_cast<int>(s.seed) != seed_) {
      seed_ = static_cast<int>(s.seed);
      rl_ = task_->value_modules(seed_);
    }
  }
  /// RlCandidates(k) from the stage's outputs, in a pooled sample (no allocation per step).
  void publish_candidates(const msg::State& s, const RlStageOutput& out) {
    msg::RlCandidates& c = pub_.next();
    stamp(c, s);
    c.action_dim = static_cast<uint32_t>(task_->action_dim());
    if (out.td_errors) assign(c.td_error, *out.td_errors);
    if (out.actions) c.actions.assign(out.actions->data(), out.actions->data() + out.actions->size());  // module-major
    journal_.commit();  // before anything computed from this step's inputs leaves
    pub_.publish_next();
  }

  void step(const msg::State& s, const msg::RewardEstimate& r, const msg::ForwardPrediction& p) {
    begin_step(s);
    journal_.used(tags_.state, s);
    journal_.used(tags_.reward, r);
    journal_.used(tags_.prediction, p);
    Observation& o = pending_obs_;  // learnt from once lambda_c(k) is here
    observe(s, o);
    xdot_hat_ = as_vector(p.xdot_hat);
    // J arrives row-major n x m.
    const Eigen::Index n = static_cast<Eigen::Index>(p.state_dim), m = static_cast<Eigen::Index>(p.action_dim);
    J_.resize(p.input_jacobian.empty() ? 0 : n, p.input_jacobian.empty() ? 0 : m);
    for (Eigen::Index i = 0; i < J_.rows(); ++i)
      for (Eigen::Index j = 0; j < J_.cols(); ++j) J_(i, j) = p.input_jacobian.at(static_cast<size_t>(i * m + j));
    publish_candidates(s, rl_stage(*rl_, o, r.r_hat, xdot_hat_, J_));  // Eqs 20, 28
    pending_.step = s.step;
    pending_.trial_end = s.trial_end;
    pending_.terminal = s.terminal;
    pending_.run_end = s.run_end;
    pending_x_ = s.x;
    learning_pending_ = true;
  }

  ComponentCheckpoints ckpt_;
  BlockTracker blocks_;
  InputJournal journal_;
  struct {
    int state, reward, prediction, responsibility;
  } tags_{};
  std::unique_ptr<LearnerTask> task_;
  std::unique_ptr<ValueModules> rl_;
  TerminalReward terminal_;
  int seed_ = -1, n_ = 0, m_ = 0, K_ = 0;
  bool done_ = false, learning_pending_ = false;
  std::shared_ptr<FusedStep> fused_;  // null: the inputs come as messages
  bool sent_ = false;                 // a fused step published RlCandidates for its last step
  uint64_t next_step_ = 0, next_state_ = 0;  // the step to take; one past the newest State held or taken
  std::string run_id_;
  DropCounter drops_{"rl"};
  struct Pending {  // the step taken and not learnt from yet
    uint64_t step = 0;
    bool trial_end = false, terminal = false, run_end = false;
  } pending_;
  std::vector<double> pending_x_;  // its x(k) (a terminal state is learnt at it)
  Observation pending_obs_;
  Eigen::VectorXd xdot_hat_, lambda_c_;
  Eigen::MatrixXd J_;
  StepInbox<msg::State> states_;
  StepInbox<msg::RewardEstimate> rewards_;
  StepInbox<msg::ForwardPrediction> preds_;
  StepInbox<msg::Responsibility> resps_;
  Replayable<msg::RlCandidates> pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> s1_;
  std::shared_ptr<bridge::Subscription<msg::RewardEstimate>> s2_;
  std::shared_ptr<bridge::Subscription<msg::ForwardPrediction>> s3_;
  std::shared_ptr<bridge::Subscription<msg::Responsibility>> s4_;
};

}  // namespace mosaic

using mosaic::RlNode;
MOSAIC_REGISTER_COMPONENT(RlNode, "mosaic::RlModules")
