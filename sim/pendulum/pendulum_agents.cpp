#include "pendulum_agents.hpp"

#include <vector>

#include "mosaic/task/checkpoint.hpp"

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

namespace {

StateSpace pendulum_space() { return StateSpace{{true, false}}; }

/// MOSAIC-MR: reward, forward and RL banks with the arbiter (Figure 1), the
/// core's one control step.
class MosaicMrAgent final : public PendulumAgent {
 public:
  MosaicMrAgent(const PendulumAgentSetup& s, const RewardModuleBank& reward, const ForwardModuleBank& forward,
                std::mt19937_64& rng)
      : learner_(pendulum_space(), s.dt, reward, forward,
                 std::make_unique<NgnetValueModules>(RLModuleBank(s.rl, rng)), s.arbiter) {}
  void begin_trial() override {}  // each stage restarts at the trial's first state
  double step(const AgentObservation& o) override { return learner_.step(o)[0]; }
  void terminal(const Eigen::Vector2d& x_T, double rate, int steps) override { learner_.terminal(x_T, {rate, steps}); }
  int rl_modules() const override { return learner_.rl_modules(); }
  const Eigen::VectorXd& rl_responsibility() const override { return learner_.rl_responsibility(); }
  const Eigen::VectorXd& td_errors() const override { return learner_.td_errors(); }
  const RLModuleBank& rl() const override { return static_cast<const NgnetValueModules&>(learner_.rl()).bank(); }
  void save_learned(Checkpoint& c) const override { put_learner(c, "agent", learner_); }
  void restore_learned(const Checkpoint& c) override { restore_learner(c, "agent", learner_); }

 private:
  MosaicMrLearner learner_;
};

/// Flat RL (Doya 2000, Section 4.2; paper Section 3.3): one value function,
/// observed reward and derivative, greedy action with the analytic Jacobian.
class FlatAgent final : public PendulumAgent {
 public:
  FlatAgent(const PendulumAgentSetup& s, std::mt19937_64& rng)
      : dt_(s.dt), J_(s.analytic_input_jacobian), rl_(with_modules(s.rl, 1), rng), one_(Eigen::VectorXd::Ones(1)) {}
  void begin_trial() override {}
  double step(const AgentObservation& o) override {
    if (o.has_transition) {
      euler_derivative(space_, o.x, o.x_prev, dt_, xdot_);
      rl_.td_errors(o.x_prev, o.r_prev, xdot_);  // Eq 18
    }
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
  void save_learned(Checkpoint& c) const override { put_model(c, "agent.rl", rl_.model()); }
  void restore_learned(const Checkpoint& c) override { restore_rl(c, rl_); }

  static void restore_rl(const Checkpoint& c, RLModuleBank& rl) {
    try {
      rl.set_model(get_model(c, "agent.rl"));  // checks every module before it changes one
    } catch (const std::invalid_argument& e) {
      c.fail(std::string("'agent.rl': ") + e.what());
    }
  }

  static RLModuleBankParams with_modules(RLModuleBankParams p, int k) {
    p.modules = k;
    return p;
  }

 private:
  double dt_;
  Eigen::MatrixXd J_;
  RLModuleBank rl_;
  Eigen::VectorXd one_;
  StateSpace space_ = pendulum_space();
  Eigen::VectorXd xdot_;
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
  }
  void begin_trial() override { forward_.reset(); }
  double step(const AgentObservation& o) override {
    if (o.has_transition) {
      euler_derivative(space_, o.x, o.x_prev, dt_, xdot_);
      lambda_ = forward_.observe(o.x_prev, o.u_prev, xdot_);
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
  void save_learned(Checkpoint& c) const override {
    put_bank(c, "agent.forward", forward_.bank());
    put_model(c, "agent.rl", rl_.model());
  }
  void restore_learned(const Checkpoint& c) override {
    LocalModelBank forward = forward_.bank();
    restore_bank(c, "agent.forward", forward);
    FlatAgent::restore_rl(c, rl_);
    forward_.bank_for_test() = std::move(forward);
  }

 private:
  double dt_;
  ForwardModuleBank forward_;
  RLModuleBank rl_;
  std::vector<Eigen::MatrixXd> B_;
  Eigen::VectorXd lambda_, xdot_;
  StateSpace space_ = pendulum_space();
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
