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
#include "framework/module_bank_node.hpp"

namespace mosaic {

class RewardNode final : public ModuleBankNode<RewardModuleBank, msg::RewardEstimate> {
 public:
  RewardNode()
      : ModuleBankNode({"reward", "r_", topics::reward_estimate, topics::reward_responsibility, FusedStage::reward}) {}

 private:
  const RewardModuleBank& pretrained(LearnerTask& task, int seed) override { return task.reward_modules(seed); }
  void compute(const Observation& o, StepFrame& f) override {
    f.reward = reward_stage(bank(), o);  // Eqs 1-5, 21 (or the prior at x(k))
    rj_ready_ = false;
  }
  /// r_hat_j of the step's transition (Eq 3), for the messages that carry it.
  const Eigen::VectorXd& module_rewards() {
    if (!rj_ready_) bank().module_rewards(rj_);
    rj_ready_ = true;
    return rj_;
  }
  void fill_output(const msg::State&, const StepFrame& f, msg::RewardEstimate& e) override {
    if (!f.obs.has_transition) return;
    e.r_hat = f.reward.r_hat;
    assign(e.module_rewards, module_rewards());
  }
  void fill_responsibility(const msg::State& s, const StepFrame& f, msg::Responsibility& r) override {
    assign(r.responsibility, *f.reward.lambda);
    if (f.obs.has_transition) {
      assign(r.prior, bank().signal().last_prior());
      assign(r.log_likelihood, bank().signal().log_likelihood());
      const Eigen::VectorXd& rj = module_rewards();
      r.error.resize(static_cast<size_t>(rj.size()));
      Eigen::Map<Eigen::VectorXd>(r.error.data(), rj.size()) = (s.r_prev - rj.array()).matrix();
    } else {
      r.prior = r.responsibility;
    }
  }

  Eigen::VectorXd rj_;  // r_hat_j of the step's transition (Eq 3)
  bool rj_ready_ = false;
};

}  // namespace mosaic

using mosaic::RewardNode;
MOSAIC_REGISTER_COMPONENT(RewardNode, "mosaic::RewardModules")
