// Arbiter component: lambda_c and the mixed action (Eqs 17, 19, 23, 24, 29),
// for any task.
//
// Ports (lock-step QoS):
//   subscribes state, rl/candidates, reward/responsibility, forward/responsibility (step k)
//   publishes  action             mosaic_msgs/Action          u(k) (not on a trial's last state)
//              rl/responsibility  mosaic_msgs/Responsibility  lambda_c, prior, log-likelihood, delta
// Parameters: config, run_id, task (else the experiment file's). Runs the
// core's arbiter_stage (control_step.hpp), the one the library learner runs.
#include <map>

#include "framework/component.hpp"
#include "framework/learner_task.hpp"
#include "framework/lockstep.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class ArbiterNode final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    task_ = make_learner_task(ctx);
    ids_ = task_->rl_module_ids();
    action_pub_ = node.create_publisher<msg::Action>(topics::action, lockstep_qos());
    resp_pub_ = node.create_publisher<msg::Responsibility>(topics::rl_responsibility, lockstep_qos());
    auto q = lockstep_qos();
    s1_ = node.create_subscription<msg::State>(topics::state, q, [this](const msg::State& m) { states_[m.step] = m; pump(); });
    s2_ = node.create_subscription<msg::RlCandidates>(topics::rl_candidates, q,
                                                      [this](const msg::RlCandidates& m) { cands_[m.step] = m; pump(); });
    s3_ = node.create_subscription<msg::Responsibility>(topics::reward_responsibility, q,
                                                        [this](const msg::Responsibility& m) { lr_[m.step] = m; pump(); });
    s4_ = node.create_subscription<msg::Responsibility>(topics::forward_responsibility, q,
                                                        [this](const msg::Responsibility& m) { lf_[m.step] = m; pump(); });
    require_readers(action_pub_, 1);
    require_readers(resp_pub_, 2);
    require_writers(s1_);
    require_writers(s2_);
    require_writers(s3_);
    require_writers(s4_);
  }
  bool done() const override { return done_; }

 private:
  void pump() {
    while (!states_.empty()) {
      const uint64_t k = states_.begin()->first;
      auto c = cands_.find(k);
      auto r = lr_.find(k);
      auto f = lf_.find(k);
      if (c == cands_.end() || r == lr_.end() || f == lf_.end()) return;
      step(states_.begin()->second, c->second, r->second, f->second);
      states_.erase(states_.begin());
      cands_.erase(cands_.begin(), std::next(c));
      lr_.erase(lr_.begin(), std::next(r));
      lf_.erase(lf_.begin(), std::next(f));
    }
  }

  void step(const msg::State& s, const msg::RlCandidates& c, const msg::Responsibility& r, const msg::Responsibility& f) {
    if (!arbiter_ || static_cast<int>(s.seed) != seed_) {
      seed_ = static_cast<int>(s.seed);
      arbiter_ = std::make_unique<Arbiter>(task_->arbiter());
    }
    const Observation o = observation_of(s);
    lambda_r_ = as_vector(r.responsibility);
    lambda_f_ = as_vector(f.responsibility);
    td_ = as_vector(c.td_error);
    const Eigen::Index m = c.action_dim, K = m > 0 ? static_cast<Eigen::Index>(c.actions.size()) / m : 0;
    actions_ = Eigen::Map<const Eigen::MatrixXd>(c.actions.data(), m, K);  // module-major: column k is u_k
    const Eigen::VectorXd& lambda_c =
        arbiter_stage(*arbiter_, o, td_, lambda_r_, lambda_f_, o.wants_action ? &actions_ : nullptr, u_);
    msg::Responsibility out;
    stamp(out, s);
    out.layer = "rl";
    out.module_ids = ids_;
    out.responsibility = to_std(lambda_c);
    out.prior = to_std(arbiter_->signal().last_prior());
    if (o.has_transition) out.log_likelihood = to_std(arbiter_->signal().log_likelihood());
    out.error = c.td_error;
    if (o.wants_action) {
      msg::Action a;
      stamp(a, s);
      a.u = to_std(u_);  // Eq 29
      action_pub_->publish(std::move(a));
    }
    resp_pub_->publish(std::move(out));
    done_ = s.run_end;
  }

  std::unique_ptr<LearnerTask> task_;
  std::unique_ptr<Arbiter> arbiter_;
  int seed_ = -1;
  bool done_ = false;
  Eigen::VectorXd lambda_r_, lambda_f_, td_, u_;
  Eigen::MatrixXd actions_;
  std::vector<std::string> ids_;
  std::map<uint64_t, msg::State> states_;
  std::map<uint64_t, msg::RlCandidates> cands_;
  std::map<uint64_t, msg::Responsibility> lr_, lf_;
  std::shared_ptr<bridge::Publisher<msg::Action>> action_pub_;
  std::shared_ptr<bridge::Publisher<msg::Responsibility>> resp_pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> s1_;
  std::shared_ptr<bridge::Subscription<msg::RlCandidates>> s2_;
  std::shared_ptr<bridge::Subscription<msg::Responsibility>> s3_, s4_;
};

}  // namespace mosaic

using mosaic::ArbiterNode;
MOSAIC_REGISTER_COMPONENT(ArbiterNode, "mosaic::Arbiter")
