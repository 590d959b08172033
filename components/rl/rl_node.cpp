// RL component: the RL module bank (Eqs 20, 25-28).
//
// Ports (lock-step QoS):
//   subscribes state, reward/estimate, forward/prediction   (step k)
//              rl/responsibility                            lambda_c(k) from the arbiter
//   publishes  rl/candidates   mosaic_msgs/RlCandidates     delta_k(k-1 -> k), u_k at x(k)
// Parameters: config, run_id. Initial weights from seed stream 2.
//
// Step k is taken once State(k), RewardEstimate(k) and ForwardPrediction(k)
// are here and step k-1's learning (Eq 27 with lambda_c(k-1)) is done, the
// order the library agent uses.
#include <map>

#include "experiment/pendulum_experiment.hpp"
#include "framework/component.hpp"
#include "framework/pendulum_run.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class RlNode final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    run_ = load_pendulum_run(ctx);
    require_mosaic_mr(run_, ctx);
    pub_ = node.create_publisher<msg::RlCandidates>(topics::rl_candidates, lockstep_qos());
    auto q = lockstep_qos();
    s1_ = node.create_subscription<msg::State>(topics::state, q, [this](const msg::State& m) { states_[m.step] = m; pump(); });
    s2_ = node.create_subscription<msg::RewardEstimate>(topics::reward_estimate, q,
                                                        [this](const msg::RewardEstimate& m) { rewards_[m.step] = m; pump(); });
    s3_ = node.create_subscription<msg::ForwardPrediction>(
        topics::forward_prediction, q, [this](const msg::ForwardPrediction& m) { preds_[m.step] = m; pump(); });
    s4_ = node.create_subscription<msg::Responsibility>(topics::rl_responsibility, q,
                                                        [this](const msg::Responsibility& m) { resps_[m.step] = m; pump(); });
    require_readers(pub_, 1);
    require_writers(s1_);
    require_writers(s2_);
    require_writers(s3_);
    require_writers(s4_);
  }
  bool done() const override { return done_; }

 private:
  void pump() {
    for (;;) {
      if (learning_pending_) {
        auto it = resps_.find(pending_.step);
        if (it == resps_.end()) return;
        const Eigen::VectorXd lambda = as_vector(it->second.responsibility);
        if (!pending_.trial_start) bank_->learn(lambda);  // Eqs 25-27
        if (pending_.trial_end && pending_.over_rotated) {
          const OverRotationTerminal t = over_rotation_terminal(run_.config.task, run_.config.plant.dt);
          bank_->terminal_update(as_vector(pending_.x), t.reward_rate, t.steps, lambda);
        }
        resps_.erase(resps_.begin(), std::next(it));
        learning_pending_ = false;
        if (pending_.run_end) done_ = true;
      }
      if (states_.empty()) return;
      const uint64_t k = states_.begin()->first;
      auto r = rewards_.find(k);
      auto p = preds_.find(k);
      if (r == rewards_.end() || p == preds_.end()) return;
      step(states_.begin()->second, r->second, p->second);
      states_.erase(states_.begin());
      rewards_.erase(rewards_.begin(), std::next(r));
      preds_.erase(preds_.begin(), std::next(p));
    }
  }

  void step(const msg::State& s, const msg::RewardEstimate& r, const msg::ForwardPrediction& p) {
    if (!bank_ || static_cast<int>(s.seed) != seed_) {
      seed_ = static_cast<int>(s.seed);
      std::mt19937_64 rng = seed_stream(seed_, 2);
      bank_ = std::make_unique<RLModuleBank>(run_.config.agent.rl, rng);
    }
    msg::RlCandidates c;
    stamp(c, s);
    c.action_dim = 1;
    if (!s.trial_start) {
      const Eigen::MatrixXd xdot_hat = as_vector(p.xdot_hat);
      c.td_error = to_std(bank_->td_errors(as_vector(s.x_prev), r.r_hat, xdot_hat));  // Eq 20
    }
    if (!s.trial_end) {
      const Eigen::MatrixXd J = as_vector(p.input_jacobian);
      const Eigen::MatrixXd& u = bank_->greedy_actions(as_vector(s.x), J);  // Eq 28
      c.actions.assign(u.data(), u.data() + u.size());
    }
    pub_->publish(std::move(c));
    pending_ = s;
    learning_pending_ = true;
  }

  PendulumRun run_;
  std::unique_ptr<RLModuleBank> bank_;
  int seed_ = -1;
  bool done_ = false, learning_pending_ = false;
  msg::State pending_;
  std::map<uint64_t, msg::State> states_;
  std::map<uint64_t, msg::RewardEstimate> rewards_;
  std::map<uint64_t, msg::ForwardPrediction> preds_;
  std::map<uint64_t, msg::Responsibility> resps_;
  std::shared_ptr<bridge::Publisher<msg::RlCandidates>> pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> s1_;
  std::shared_ptr<bridge::Subscription<msg::RewardEstimate>> s2_;
  std::shared_ptr<bridge::Subscription<msg::ForwardPrediction>> s3_;
  std::shared_ptr<bridge::Subscription<msg::Responsibility>> s4_;
};

}  // namespace mosaic

using mosaic::RlNode;
MOSAIC_REGISTER_COMPONENT(RlNode, "mosaic::RlModules")
