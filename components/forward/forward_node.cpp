// Forward component: the forward module bank (Eqs 11-16) on the State topic.
//
// Ports (lock-step QoS):
//   subscribes state                   mosaic_msgs/State
//   publishes  forward/prediction      mosaic_msgs/ForwardPrediction  xdot_hat(k-1 -> k) and
//                                      d xdot_hat / d u at x(k) (Eq 28 needs it)
//              forward/responsibility  mosaic_msgs/Responsibility     lambda^f, or the prior at
//                                      x(k) on a trial's first state
// Parameters: config, run_id. Pretrained per seed from seed stream 1.
#include "agent/pendulum_agents.hpp"
#include "experiment/pendulum_experiment.hpp"
#include "framework/component.hpp"
#include "framework/pendulum_run.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class ForwardNode final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    run_ = load_pendulum_run(ctx);
    require_mosaic_mr(run_, ctx);
    pretrain_all(run_);  // before the run starts: no deadline covers it
    pred_pub_ = node.create_publisher<msg::ForwardPrediction>(topics::forward_prediction, lockstep_qos());
    resp_pub_ = node.create_publisher<msg::Responsibility>(topics::forward_responsibility, lockstep_qos());
    sub_ = node.create_subscription<msg::State>(topics::state, lockstep_qos(), [this](const msg::State& s) { on_state(s); });
    for (int i = 0; i < run_.config.forward.bank.modules; ++i) ids_.push_back("f_" + std::to_string(i + 1));
    require_readers(pred_pub_, 1);
    require_readers(resp_pub_, 1);
    require_writers(sub_);
  }
  bool done() const override { return done_; }

 private:
  void on_state(const msg::State& s) {
    if (!bank_ || static_cast<int>(s.seed) != seed_) {
      seed_ = static_cast<int>(s.seed);
      bank_ = std::make_unique<ForwardModuleBank>(pretrained_modules(run_, seed_).forward);
    }
    if (s.trial_start) bank_->reset();
    msg::ForwardPrediction p;
    msg::Responsibility r;
    stamp(p, s);
    stamp(r, s);
    p.state_dim = 2;
    p.action_dim = 1;
    r.layer = "forward";
    r.module_ids = ids_;
    const Eigen::Vector2d x = as_vector(s.x);
    if (!s.trial_start) {
      AgentObservation o;
      o.x = x;
      o.x_prev = as_vector(s.x_prev);
      u_.resize(1);
      u_[0] = s.u_prev.at(0);
      const Eigen::Vector2d xdot = euler_derivative(o, run_.config.plant.dt);
      const Eigen::VectorXd& lambda = bank_->observe(o.x_prev, u_, xdot);  // Eqs 11-15
      bank_->prediction(xdot_hat_);                                        // Eq 22
      p.xdot_hat = to_std(xdot_hat_);
      const Eigen::MatrixXd& P = bank_->module_predictions();
      p.module_predictions.assign(P.data(), P.data() + P.size());
      r.responsibility = to_std(lambda);
      r.prior = to_std(bank_->signal().last_prior());
      r.log_likelihood = to_std(bank_->signal().log_likelihood());
      for (int i = 0; i < P.cols(); ++i) r.error.push_back((P.col(i) - xdot).norm());
    }
    const Eigen::VectorXd& prior = bank_->prior(x);  // Eqs 14, 16 at x(k)
    r.next_prior = to_std(prior);
    if (s.trial_start) r.responsibility = r.prior = r.next_prior;
    if (!s.trial_end) {
      bank_->input_jacobian(prior, J_);  // d xdot_hat / d u at x(k)
      p.input_jacobian.assign(J_.data(), J_.data() + J_.size());  // n x 1: row-major equals column-major
    }
    pred_pub_->publish(std::move(p));
    resp_pub_->publish(std::move(r));
    done_ = s.run_end;
  }

  PendulumRun run_;
  std::unique_ptr<ForwardModuleBank> bank_;
  int seed_ = -1;
  bool done_ = false;
  std::vector<std::string> ids_;
  Eigen::VectorXd u_, xdot_hat_;
  Eigen::MatrixXd J_;
  std::shared_ptr<bridge::Publisher<msg::ForwardPrediction>> pred_pub_;
  std::shared_ptr<bridge::Publisher<msg::Responsibility>> resp_pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> sub_;
};

}  // namespace mosaic

using mosaic::ForwardNode;
MOSAIC_REGISTER_COMPONENT(ForwardNode, "mosaic::ForwardModules")
