// Reward component: the reward module bank (Eqs 1-10) on the State topic,
// for any task (the task's pretrained modules, components/framework/learner_task.hpp).
//
// Ports (lock-step QoS):
//   subscribes state                  mosaic_msgs/State
//   publishes  reward/estimate        mosaic_msgs/RewardEstimate   r_hat(k-1 -> k), r_hat_j
//              reward/responsibility  mosaic_msgs/Responsibility   lambda^r (posterior), or the
//                                     prior at x(k) on a trial's first state
// Parameters: config, run_id, task (else the experiment file's). Runs the
// core's reward_stage (control_step.hpp), the one the library learner runs.
#include "framework/checkpoints.hpp"
#include "framework/component.hpp"
#include "framework/learner_task.hpp"
#include "framework/lockstep.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class RewardNode final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    task_ = make_learner_task(ctx);
    task_->pretrain_all();  // before the run starts: no deadline covers it
    n_ = task_->state_space().dim();
    m_ = task_->action_dim();
    estimate_pub_ = Replayable<msg::RewardEstimate>(node.create_publisher<msg::RewardEstimate>(topics::reward_estimate, lockstep_qos()));
    resp_pub_ = Replayable<msg::Responsibility>(node.create_publisher<msg::Responsibility>(topics::reward_responsibility, lockstep_qos()));
    sub_ = node.create_subscription<msg::State>(topics::state, lockstep_qos(), [this](const msg::State& s) { on_state(s); });
    require_readers(estimate_pub_.publisher(), 1);
    require_readers(resp_pub_.publisher(), task_->responsibility_readers());
    require_writers(sub_);
    // Resuming: the bank of the cut's seed as it was at the cut's end.
    ckpt_ = ComponentCheckpoints(ctx.name, task_->name(), task_->run_parameters());
    if (const ResumeCut cut = ckpt_.resume_cut(); cut.valid()) {
      const Checkpoint c = ckpt_.read(cut);
      use_seed(cut.seed);
      restore_bank(c, "reward", bank_->bank_for_test());
      sequence_.resume(static_cast<uint64_t>(c.integer("next_step")) - 1);
      blocks_.resume(cut);
    } else {
      ckpt_.clear();
    }
  }
  bool done() const override { return done_; }
  std::string status() const override { return drops_.status(); }

 private:
  void on_state(const msg::State& s) {
    // Input from another process: this run's, the next step, the right sizes.
    if (std::string why = state_misfit(s, task_->run_id(), n_, m_); !why.empty()) return drops_.drop("state", s.step, why);
    switch (sequence_.arrive(s.step)) {
      case StateSequence::Arrival::again: return replay();  // the plant lost an answer of this step
      case StateSequence::Arrival::other: return drops_.drop("state", s.step, sequence_.why_not());
      case StateSequence::Arrival::next: break;
    }
    // A block has ended: the bank as it is now (after the block's last state) is the cut's.
    checkpoint_at_block_end(blocks_, ckpt_, static_cast<int>(s.seed), static_cast<int>(s.block), s.step, [&](Checkpoint& c) {
      put_bank(c, "reward", bank_->bank());
    });
    if (!bank_ || static_cast<int>(s.seed) != seed_) use_seed(static_cast<int>(s.seed));
    Observation& o = obs_;
    observe(s, o);
    const RewardStageOutput out = reward_stage(*bank_, o);  // Eqs 1-5, 21 (or the prior at x(k))
    // The messages are filled in pooled samples (Replayable::next): no allocation per step.
    msg::RewardEstimate& e = estimate_pub_.next();
    msg::Responsibility& r = resp_pub_.next();
    stamp(e, s);
    stamp(r, s);
    r.layer = "reward";
    r.module_ids = ids_;
    assign(r.responsibility, *out.lambda);
    if (o.has_transition) {
      e.r_hat = out.r_hat;
      rj_ = bank_->module_rewards();
      assign(e.module_rewards, rj_);
      assign(r.prior, bank_->signal().last_prior());
      assign(r.log_likelihood, bank_->signal().log_likelihood());
      r.error.resize(static_cast<size_t>(rj_.size()));
      Eigen::Map<Eigen::VectorXd>(r.error.data(), rj_.size()) = (s.r_prev - rj_.array()).matrix();
    } else {
      r.prior = r.responsibility;
    }
    estimate_pub_.publish_next();
    resp_pub_.publish_next();
    done_ = s.run_end;
  }
  void use_seed(int seed) {
    seed_ = seed;
    bank_ = std::make_unique<RewardModuleBank>(task_->reward_modules(seed_));
    ids_.clear();
    for (int j = 0; j < bank_->modules(); ++j) ids_.push_back("r_" + std::to_string(j + 1));
  }

  void replay() {
    estimate_pub_.replay();
    resp_pub_.replay();
  }

  ComponentCheckpoints ckpt_;
  BlockTracker blocks_;
  std::unique_ptr<LearnerTask> task_;
  std::unique_ptr<RewardModuleBank> bank_;
  int seed_ = -1, n_ = 0, m_ = 0;
  bool done_ = false;
  StateSequence sequence_;
  DropCounter drops_{"reward"};
  std::vector<std::string> ids_;
  Observation obs_;
  Eigen::VectorXd rj_;  // r_hat_j of the step's transition (Eq 3)
  Replayable<msg::RewardEstimate> estimate_pub_;
  Replayable<msg::Responsibility> resp_pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> sub_;
};

}  // namespace mosaic

using mosaic::RewardNode;
MOSAIC_REGISTER_COMPONENT(RewardNode, "mosaic::RewardModules")
