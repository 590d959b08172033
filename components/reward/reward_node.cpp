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
  RewardNode() : ModuleBankNode({"reward", "r_", topics::reward_estimate, topics::reward_responsibility}) {}

 private:
  const RewardModuleBank& pretrained(LearnerTask& task, int seed) override { return task.reward_modules(seed); }
  void step(const msg::State& s, const Observation& o, msg::RewardEstimate& e, msg::Responsibility& r) override {
    const RewardStageOutput out = reward_stage(bank(), o);  // Eqs 1-5, 21 (or the prior at x(k))
    assign(r.responsibility, *out.lambda);
    if (o.has_transition) {
      e.r_hat = out.r_hat;
      bank().module_rewards(rj_);
      assign(e.module_rewards, rj_);
      assign(r.prior, bank().signal().last_prior());
      assign(r.log_likelihood, bank().signal().log_likelihood());
      r.error.resize(static_cast<size_t>(rj_.size()));
      Eigen::Map<Eigen::VectorXd>(r.error.data(), rj_.size()) = (s.r_prev - rj_.array()).matrix();
    } else {
      r.prior = r.responsibility;
    }
  }

  Eigen::VectorXd rj_;  // r_hat_j of the step's transition (Eq 3)
};

}  // namespace mosaic

using mosaic::RewardNode;
MOSAIC_REGISTER_COMPONENT(RewardNode, "mosaic::RewardModules")
