// Arbiter component: lambda_c and the mixed action (Eqs 17, 19, 23, 24, 29),
// for any task.
//
// Ports (lock-step QoS):
//   subscribes state, rl/candidates, reward/responsibility, forward/responsibility (step k)
//   publishes  action             mosaic_msgs/Action          u(k) (not on a trial's last state)
//              rl/responsibility  mosaic_msgs/Responsibility  lambda_c, prior, log-likelihood, delta
// Parameters: config, run_id, task (else the experiment file's). Runs the
// core's arbiter_stage (control_step.hpp), the one the library learner runs;
// in a fused step (framework/fused_step.hpp) on the step's frame, after the
// rl stage; either way it publishes the action and the RL responsibility.
#include <algorithm>

#include "framework/checkpoints.hpp"
#include "framework/journal.hpp"
#include "framework/component.hpp"
#include "framework/fused_step.hpp"
#include "framework/learner_task.hpp"
#include "framework/lockstep.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class ArbiterNode final : public Component, public FusedStage {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    task_ = make_learner_task(ctx);
    ids_ = task_->rl_module_ids();
    run_id_ = task_->run_id();
    n_ = task_->state_space().dim();
    m_ = task_->action_dim();
    const ArbiterParams a = task_->arbiter();
    R_ = a.reward_modules;
    F_ = a.forward_modules;
    action_pub_ = Replayable<msg::Action>(node.create_publisher<msg::Action>(topics::action, lockstep_qos()));
    resp_pub_ = Replayable<msg::Responsibility>(node.create_publisher<msg::Responsibility>(topics::rl_responsibility, lockstep_qos()));
    fused_ = ctx.fused;
    // The lock-step readers: the plant of both (unless it drives the fused
    // step: then it reads them in the frame) and, unless fused, the rl
    // component of the RL responsibility.
    const int plant = fused_ && fused_->plant_drives() ? 0 : 1;
    action_readers_ = plant;
    resp_readers_ = plant + (fused_ ? 0 : 1);
    require_readers(action_pub_.publisher(), action_readers_);
    require_readers(resp_pub_.publisher(), resp_readers_);
    if (fused_) {
      // The step's frame brings State(k), lambda^r, lambda^f, the TD errors
      // and the candidates (framework/fused_step.hpp); the State reader is
      // there for the plant to see.
      s1_ = node.create_matching_subscription<msg::State>(topics::state, lockstep_qos());
      require_writers(s1_);
      fused_->join(*this);
    } else {
      subscribe(node);
    }
    // Resuming: the cut's selection counts (and E^c).
    ckpt_ = ComponentCheckpoints(ctx.name, task_->name(), task_->run_parameters());
    resume_at_cut(blocks_, ckpt_, journal_, {&action_pub_, &resp_pub_}, [&](const Checkpoint& c, ResumeCut cut) {
      seed_ = cut.seed;
      arbiter_ = std::make_unique<Arbiter>(task_->arbiter());
      restore_arbiter(c, "arbiter", *arbiter_);
      next_step_ = static_cast<uint64_t>(c.integer("next_step"));
    });
  }
  bool done() const override { return done_; }
  std::string status() const override { return drops_.status(); }
  bool can_rejoin() const override { return true; }

  Role role() const override { return FusedStage::arbiter; }
  void fused_step(StepFrame& f) override {
    const msg::State& s = *f.state;
    begin_step(s);
    static const Eigen::VectorXd kNone;  // no TD errors at a trial's first state
    const Eigen::VectorXd& td = f.rl.td_errors ? *f.rl.td_errors : kNone;
    const Eigen::VectorXd& lambda_c = arbiter_stage(*arbiter_, f.obs, td, *f.reward.lambda, *f.forward->lambda,
                                                    f.obs.wants_action ? f.rl.actions : nullptr, u_);
    f.lambda_c = &lambda_c;
    f.u = f.obs.wants_action ? &u_ : nullptr;
    // A plant on messages waits for both: built on every step, as on the
    // message path, so a resend of State(k) replays them even after the
    // plant's readers were away past their lease. A plant that drives the
    // step has them in the frame: then only for readers elsewhere.
    action_sent_ = f.obs.wants_action && (action_readers_ > 0 || action_pub_.publisher()->has_readers());
    resp_sent_ = resp_readers_ > 0 || resp_pub_.publisher()->has_readers();
    publish(s, f.obs, lambda_c, td);
  }
  void publish_again() override {
    if (action_sent_) action_pub_.replay();
    if (resp_sent_) resp_pub_.replay();
  }

 private:
  /// The message path: the four inputs, each from its topic.
  void subscribe(bridge::Node& node) {
    const bridge::Qos q = lockstep_qos();
    // Every message is input from another process: checked, then held until
    // its step is taken, within kLockstepWindow steps of it (shared, not copied).
    using Owner = std::shared_ptr<const void>;
    // (The callbacks are also the journal's: a rejoin replays the inputs through them.)
    const auto on_state = [this](const msg::State& m, const Owner& owner) {
      // State(k) seen before: the plant lost an answer of step k or k-1 (lockstep.hpp Replayable).
      if (m.step < next_state_ && same_text(m.run_id, run_id_)) {
        action_pub_.replay();
        resp_pub_.replay();
        return;
      }
      if (accept("state", m.step, state_misfit(m, run_id_, n_, m_))) {
        states_.put(m.step, m, owner);
        next_state_ = std::max(next_state_, m.step + 1);
      }
      pump();
    };
    const auto on_candidates = [this](const msg::RlCandidates& m, const Owner& owner) {
      if (accept("rl/candidates", m.step, candidates_misfit(m))) cands_.put(m.step, m, owner);
      pump();
    };
    const auto on_reward = [this](const msg::Responsibility& m, const Owner& owner) {
      if (accept("reward/responsibility", m.step, responsibility_misfit(m, run_id_, static_cast<size_t>(R_)))) lr_.put(m.step, m, owner);
      pump();
    };
    const auto on_forward = [this](const msg::Responsibility& m, const Owner& owner) {
      if (accept("forward/responsibility", m.step, responsibility_misfit(m, run_id_, static_cast<size_t>(F_)))) lf_.put(m.step, m, owner);
      pump();
    };
    s1_ = node.create_shared_subscription<msg::State>(topics::state, q, on_state);
    s2_ = node.create_shared_subscription<msg::RlCandidates>(topics::rl_candidates, q, on_candidates);
    s3_ = node.create_shared_subscription<msg::Responsibility>(topics::reward_responsibility, q, on_reward);
    s4_ = node.create_shared_subscription<msg::Responsibility>(topics::forward_responsibility, q, on_forward);
    tags_ = {journal_.topic<msg::State>(on_state), journal_.topic<msg::RlCandidates>(on_candidates),
             journal_.topic<msg::Responsibility>(on_reward), journal_.topic<msg::Responsibility>(on_forward)};
    require_writers(s1_);
    require_writers(s2_);
    require_writers(s3_);
    require_writers(s4_);
  }
  /// Held when it fits and its step is the next one or within the window after it.
  bool accept(const char* topic, uint64_t step, const std::string& why) { return drops_.admit(topic, step, next_step_, why); }
  /// "" when RlCandidates fit the run (the reason is built only when they do not).
  std::string candidates_misfit(const msg::RlCandidates& m) const {
    const size_t K = ids_.size(), Km = K * static_cast<size_t>(m_);
    if (same_text(m.run_id, run_id_) && has_size(m.td_error, K, true) && has_size(m.actions, Km, true) &&
        m.action_dim == static_cast<uint32_t>(m_) && all_finite(m.td_error) && all_finite(m.actions)) [[likely]]
      return {};
    return why_candidates_misfit(m);
  }
  /// Why RlCandidates do not fit (out of the control step's code: cold).
  [[gnu::noinline, gnu::cold]] std::string why_candidates_misfit(const msg::RlCandidates& m) const {
    const size_t K = ids_.size(), Km = K * static_cast<size_t>(m_);
    std::string why = m.run_id != run_id_ ? "another run's" : size_or_why(m.td_error, K, "td_error", true);
    if (why.empty()) why = size_or_why(m.actions, Km, "actions", true);
    if (why.empty() && m.action_dim != static_cast<uint32_t>(m_)) why = "action_dim " + std::to_string(m.action_dim);
    if (why.empty()) why = finite_or_why(m.td_error, "td_error");
    if (why.empty()) why = finite_or_why(m.actions, "actions");
    return why;
  }
  void pump() {
    while (!states_.empty()) {
      const uint64_t k = states_.first_step();
      const msg::RlCandidates* c = cands_.find(k);
      const msg::Responsibility* r = lr_.find(k);
      const msg::Responsibility* f = lf_.find(k);
      if (!c || !r || !f) return;
      step(states_.first(), *c, *r, *f);
      next_step_ = k + 1;
      states_.drop_through(k);
      cands_.drop_through(k);
      lr_.drop_through(k);
      lf_.drop_through(k);
    }
  }

  /// Step k begins: a block that has ended is the cut's; a new seed's arbiter.
  void begin_step(const msg::State& s) {
    checkpoint_at_block_end(blocks_, ckpt_, journal_, static_cast<int>(s.seed), static_cast<int>(s.block), s.step, [&](Checkpoint& ck) {
      put_arbiter(ck, "arbiter", *arbiter_);
    });
    if (!arbiter_ || static_cast<int>(s.seed) != seed_) {
      seed_ = static_cast<int>(s.seed);
      arbiter_ = std::make_unique<Arbiter>(task_->arbiter());
    }
  }

  void step(const msg::State& s, const msg::RlCandidates& c, const msg::Responsibility& r, const msg::Responsibility& f) {
    begin_step(s);
    journal_.used(tags_.state, s);
    journal_.used(tags_.candidates, c);
    journal_.used(tags_.reward, r);
    journal_.used(tags_.forward, f);
    Observation& o = obs_;
    observe(s, o);
    lambda_r_ = as_vector(r.responsibility);
    lambda_f_ = as_vector(f.responsibility);
    td_ = as_vector(c.td_error);
    const Eigen::Index m = c.action_dim, K = m > 0 ? static_cast<Eigen::Index>(c.actions.size()) / m : 0;
    actions_ = Eigen::Map<const Eigen::MatrixXd>(c.actions.data(), m, K);  // module-major: column k is u_k
    const Eigen::VectorXd& lambda_c =
        arbiter_stage(*arbiter_, o, td_, lambda_r_, lambda_f_, o.wants_action ? &actions_ : nullptr, u_);
    action_sent_ = o.wants_action;
    publish(s, o, lambda_c, td_);
  }

  /// Action(k) (u of Eq 29; not on a trial's last state) and the RL
  /// Responsibility(k), as action_sent_ and resp_sent_ say, filled in pooled
  /// samples (Replayable::next): no allocation per step.
  void publish(const msg::State& s, const Observation& o, const Eigen::VectorXd& lambda_c, const Eigen::VectorXd& td) {
    if (resp_sent_) {
      msg::Responsibility& out = resp_pub_.next();
      stamp(out, s);
      assign_if_changed(out.layer, layer_);  // kept by the pooled sample (empty_for_next)
      assign_if_changed(out.module_ids, ids_);
      assign(out.responsibility, lambda_c);
      assign(out.prior, arbiter_->signal().last_prior());
      if (o.has_transition) assign(out.log_likelihood, arbiter_->signal().log_likelihood());
      assign(out.error, td);
    }
    journal_.commit();  // before anything computed from this step's inputs leaves
    if (action_sent_) {
      msg::Action& a = action_pub_.next();
      stamp(a, s);
      assign(a.u, u_);  // Eq 29
      action_pub_.publish_next();
    }
    if (resp_sent_) resp_pub_.publish_next();
    done_ = s.run_end;
  }

  ComponentCheckpoints ckpt_;
  BlockTracker blocks_;
  InputJournal journal_;
  struct {
    int state, candidates, reward, forward;
  } tags_{};
  std::unique_ptr<LearnerTask> task_;
  std::unique_ptr<Arbiter> arbiter_;
  int seed_ = -1, n_ = 0, m_ = 0, R_ = 0, F_ = 0;
  bool done_ = false;
  std::shared_ptr<FusedStep> fused_;  // null: the inputs come as messages
  int action_readers_ = 1, resp_readers_ = 2;  // the lock-step readers required at the start
  bool action_sent_ = false;  // the last step published an Action (not on a trial's last state)
  bool resp_sent_ = true;     // the last step published the RL responsibility (always, but in a plant-driven step without readers)
  uint64_t next_step_ = 0, next_state_ = 0;  // the step to take; one past the newest State held or taken
  std::string run_id_;
  DropCounter drops_{"arbiter"};
  Eigen::VectorXd lambda_r_, lambda_f_, td_, u_;
  Eigen::MatrixXd actions_;
  std::vector<std::string> ids_;
  const std::string layer_ = "rl";  // Responsibility.layer
  Observation obs_;
  StepInbox<msg::State> states_;
  StepInbox<msg::RlCandidates> cands_;
  StepInbox<msg::Responsibility> lr_, lf_;
  Replayable<msg::Action> action_pub_;
  Replayable<msg::Responsibility> resp_pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> s1_;
  std::shared_ptr<bridge::Subscription<msg::RlCandidates>> s2_;
  std::shared_ptr<bridge::Subscription<msg::Responsibility>> s3_, s4_;
};

}  // namespace mosaic

using mosaic::ArbiterNode;
MOSAIC_REGISTER_COMPONENT(ArbiterNode, "mosaic::Arbiter")
