#include "pendulum_agents.hpp"

#include <vector>

#include "mosaic/state_space.hpp"

namespace mosaic {

const char* name(Algorithm a) {
  switch (a) {
    case Algorithm::mosaic_mr: return "mosaic-mr";
    case Algorithm::flat: return "flat";
    case Algorithm::mmrl: return "mmrl";
  }
  return "?";
}

bool parse_algorithm(const std::string& s, Algorithm& out) {
  for (Algorithm a : {Algorithm::mosaic_mr, Algorithm::flat, Algorithm::mmrl})
    if (s == name(a)) {
      out = a;
      return true;
    }
  return false;
}

Eigen::Vector2d euler_derivative(const AgentObservation& o, double dt) {
  return {wrap_angle(o.x[0] - o.x_prev[0]) / dt, (o.x[1] - o.x_prev[1]) / dt};
}

namespace {

/// MOSAIC-MR: reward, forward and RL banks with the arbiter (Figure 1).
class MosaicMrAgent final : public PendulumAgent {
 public:
  MosaicMrAgent(const PendulumAgentSetup& s, const RewardModuleBank& reward, const ForwardModuleBank& forward,
                std::mt19937_64& rng)
      : dt_(s.dt), reward_(reward), forward_(forward), rl_(s.rl, rng), arbiter_(s.arbiter) {
    lambda_c_ = Eigen::VectorXd::Constant(rl_.modules(), 1.0 / rl_.modules());
    u_prev_.resize(1);
  }
  void begin_trial() override {
    reward_.reset();
    forward_.reset();
    arbiter_.reset();
  }
  double step(const AgentObservation& o) override {
    if (o.has_transition) {
      u_prev_[0] = o.u_prev;
      const Eigen::VectorXd& lambda_r = reward_.observe(o.x_prev, u_prev_, o.r_prev);  // Eqs 1-5
      const double r_hat = reward_.reward_estimate();                                   // Eq 21
      const Eigen::VectorXd& lambda_f = forward_.observe(o.x_prev, u_prev_, euler_derivative(o, dt_));  // Eqs 11-15
      forward_.prediction(xdot_hat_);                                                   // Eq 22
      rl_.td_errors(o.x_prev, r_hat, xdot_hat_);                                        // Eq 20
      lambda_c_ = arbiter_.observe(rl_.last_td_errors(), lambda_r, lambda_f);           // Eqs 17, 19, 23, 24
    } else {
      lambda_c_ = arbiter_.prior(reward_.prior(o.x), forward_.prior(o.x));              // Eq 23 alone
    }
    double u = 0.0;
    if (o.wants_action) {
      forward_.input_jacobian(forward_.prior(o.x), J_);                                 // d xdot_hat / d u at x(k)
      u = rl_.greedy_actions(o.x, J_).row(0).dot(lambda_c_);                            // Eqs 28, 29
    }
    if (o.has_transition) rl_.learn(lambda_c_);                                         // Eqs 25-27
    return u;
  }
  void terminal(const Eigen::Vector2d& x_T, double rate, int steps) override {
    rl_.terminal_update(x_T, rate, steps, lambda_c_);
  }
  int rl_modules() const override { return rl_.modules(); }
  const Eigen::VectorXd& rl_responsibility() const override { return lambda_c_; }
  const Eigen::VectorXd& td_errors() const override { return rl_.last_td_errors(); }
  const RLModuleBank& rl() const override { return rl_; }

 private:
  double dt_;
  RewardModuleBank reward_;
  ForwardModuleBank forward_;
  RLModuleBank rl_;
  Arbiter arbiter_;
  Eigen::VectorXd lambda_c_, u_prev_, xdot_hat_;
  Eigen::MatrixXd J_;
};

/// Flat RL (Doya 2000, Section 4.2; paper Section 3.3): one value function,
/// observed reward and derivative, greedy action with the analytic Jacobian.
class FlatAgent final : public PendulumAgent {
 public:
  FlatAgent(const PendulumAgentSetup& s, std::mt19937_64& rng)
      : dt_(s.dt), J_(s.analytic_input_jacobian), rl_(with_modules(s.rl, 1), rng), one_(Eigen::VectorXd::Ones(1)) {}
  void begin_trial() override {}
  double step(const AgentObservation& o) override {
    if (o.has_transition) rl_.td_errors(o.x_prev, o.r_prev, euler_derivative(o, dt_));  // Eq 18
    double u = 0.0;
    if (o.wants_action) u = rl_.greedy_actions(o.x, J_)(0, 0);                          // Eq 28
    if (o.has_transition) rl_.learn(one_);
    return u;
  }
  void terminal(const Eigen::Vector2d& x_T, double rate, int steps) override { rl_.terminal_update(x_T, rate, steps, one_); }
  int rl_modules() const override { return 1; }
  const Eigen::VectorXd& rl_responsibility() const override { return one_; }
  const Eigen::VectorXd& td_errors() const override { return rl_.last_td_errors(); }
  const RLModuleBank& rl() const override { return rl_; }

  static RLModuleBankParams with_modules(RLModuleBankParams p, int k) {
    p.modules = k;
    return p;
  }

 private:
  double dt_;
  Eigen::MatrixXd J_;
  RLModuleBank rl_;
  Eigen::VectorXd one_;
};

/// MMRL (Doya et al. 2002): module i pairs forward model f_i with value
/// function V_i; responsibility is lambda^f alone (Eqs 11-16); module i's TD
/// error uses the observed reward and its own prediction xdot_hat_i, its
/// greedy action its own B_i.
class MmrlAgent final : public PendulumAgent {
 public:
  MmrlAgent(const PendulumAgentSetup& s, const ForwardModuleBank& forward, std::mt19937_64& rng)
      : dt_(s.dt), forward_(forward), rl_(FlatAgent::with_modules(s.rl, forward.modules()), rng) {
    lambda_ = Eigen::VectorXd::Constant(rl_.modules(), 1.0 / rl_.modules());
    for (int i = 0; i < forward_.modules(); ++i) B_.push_back(forward_.input_matrix(i));
    u_prev_.resize(1);
  }
  void begin_trial() override { forward_.reset(); }
  double step(const AgentObservation& o) override {
    if (o.has_transition) {
      u_prev_[0] = o.u_prev;
      lambda_ = forward_.observe(o.x_prev, u_prev_, euler_derivative(o, dt_));
      rl_.td_errors(o.x_prev, o.r_prev, forward_.module_predictions());
    } else {
      lambda_ = forward_.prior(o.x);
    }
    double u = 0.0;
    if (o.wants_action) u = Arbiter::mix(rl_.greedy_actions(o.x, B_), lambda_)[0];
    if (o.has_transition) rl_.learn(lambda_);
    return u;
  }
  void terminal(const Eigen::Vector2d& x_T, double rate, int steps) override { rl_.terminal_update(x_T, rate, steps, lambda_); }
  int rl_modules() const override { return rl_.modules(); }
  const Eigen::VectorXd& rl_responsibility() const override { return lambda_; }
  const Eigen::VectorXd& td_errors() const override { return rl_.last_td_errors(); }
  const RLModuleBank& rl() const override { return rl_; }

 private:
  double dt_;
  ForwardModuleBank forward_;
  RLModuleBank rl_;
  std::vector<Eigen::MatrixXd> B_;
  Eigen::VectorXd lambda_, u_prev_;
};

}  // namespace

std::unique_ptr<PendulumAgent> make_pendulum_agent(const PendulumAgentSetup& s, const RewardModuleBank& reward,
                                                   const ForwardModuleBank& forward, std::mt19937_64& rng) {
  switch (s.algorithm) {
    case Algorithm::mosaic_mr: return std::make_unique<MosaicMrAgent>(s, reward, forward, rng);
    case Algorithm::flat: return std::make_unique<FlatAgent>(s, rng);
    case Algorithm::mmrl: return std::make_unique<MmrlAgent>(s, forward, rng);
  }
  return nullptr;
}

}  // namespace mosaic
