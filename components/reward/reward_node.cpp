// Reward component: the reward module bank (Eqs 1-10) on the State topic.
//
// Ports (lock-step QoS):
//   subscribes state                  mosaic_msgs/State
//   publishes  reward/estimate        mosaic_msgs/RewardEstimate   r_hat(k-1 -> k), r_hat_j
//              reward/responsibility  mosaic_msgs/Responsibility   lambda^r (posterior), or the
//                                     prior at x(k) on a trial's first state
// Parameters: config, run_id. Modules are pretrained per seed (Section 3.1)
// from seed stream 1, exactly as the library runner does.
#include "experiment/pendulum_experiment.hpp"
#include "framework/component.hpp"
#include "framework/pendulum_run.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class RewardNode final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    run_ = load_pendulum_run(ctx);
    require_mosaic_mr(run_, ctx);
    pretrain_all(run_);  // before the run starts: no deadline covers it
    estimate_pub_ = node.create_publisher<msg::RewardEstimate>(topics::reward_estimate, lockstep_qos());
    resp_pub_ = node.create_publisher<msg::Responsibility>(topics::reward_responsibility, lockstep_qos());
    sub_ = node.create_subscription<msg::State>(topics::state, lockstep_qos(), [this](const msg::State& s) { on_state(s); });
    for (int j = 0; j < run_.config.reward.bank.modules; ++j) ids_.push_back("r_" + std::to_string(j + 1));
    require_readers(estimate_pub_, 1);
    require_readers(resp_pub_, 1);
    require_writers(sub_);
  }
  bool done() const override { return done_; }

 private:
  void on_state(const msg::State& s) {
    if (!bank_ || static_cast<int>(s.seed) != seed_) {
      seed_ = static_cast<int>(s.seed);
      bank_ = std::make_unique<RewardModuleBank>(pretrained_modules(run_, seed_).reward);
    }
    if (s.trial_start) bank_->reset();
    msg::RewardEstimate e;
    msg::Responsibility r;
    stamp(e, s);
    stamp(r, s);
    r.layer = "reward";
    r.module_ids = ids_;
    if (!s.trial_start) {
      u_.resize(1);
      u_[0] = s.u_prev.at(0);
      const Eigen::VectorXd& lambda = bank_->observe(as_vector(s.x_prev), u_, s.r_prev);  // Eqs 1-5
      e.r_hat = bank_->reward_estimate();                                                  // Eq 21
      const Eigen::VectorXd rj = bank_->module_rewards();
      e.module_rewards = to_std(rj);
      r.responsibility = to_std(lambda);
      r.prior = to_std(bank_->signal().last_prior());
      r.log_likelihood = to_std(bank_->signal().log_likelihood());
      r.error = to_std((s.r_prev - rj.array()).matrix());
    } else {
      r.responsibility = r.prior = to_std(bank_->prior(as_vector(s.x)));  // Eqs 4, 6 at x(k)
    }
    estimate_pub_->publish(std::move(e));
    resp_pub_->publish(std::move(r));
    done_ = s.run_end;
  }

  PendulumRun run_;
  std::unique_ptr<RewardModuleBank> bank_;
  int seed_ = -1;
  bool done_ = false;
  std::vector<std::string> ids_;
  Eigen::VectorXd u_;
  std::shared_ptr<bridge::Publisher<msg::RewardEstimate>> estimate_pub_;
  std::shared_ptr<bridge::Publisher<msg::Responsibility>> resp_pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> sub_;
};

}  // namespace mosaic

using mosaic::RewardNode;
MOSAIC_REGISTER_COMPONENT(RewardNode, "mosaic::RewardModules")
