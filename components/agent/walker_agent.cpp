#include "agent/walker_agent.hpp"

#include <string>

namespace mosaic {

QuadraticReward quadratic_reward(const RewardModuleBank& bank, int j, double action_cost) {
  const LocalModelBank& b = bank.bank();
  const PolynomialFeatures& f = b.params().features;
  if (f.degree != 2) throw LqrError("a reward module for LQR needs quadratic features (degree 2)");
  const int n = b.space().dim(), s = static_cast<int>(f.state_dims.size());
  const Eigen::MatrixXd& W = b.weights(j);
  // r_hat + S(u) = w0 + w1^T d_s + d_s^T W2 d_s, d = x - o (Eq 3).
  Eigen::MatrixXd W2 = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd w1 = Eigen::VectorXd::Zero(n);
  int k = 1;
  for (int a = 0; a < s; ++a) w1[f.state_dims[a]] = W(0, k++);
  for (int a = 0; a < s; ++a)
    for (int c = a; c < s; ++c) {
      const double w = W(0, k++);
      const int p = f.state_dims[a], q = f.state_dims[c];
      if (p == q) {
        W2(p, p) += w;
      } else {
        W2(p, q) += 0.5 * w;
        W2(q, p) += 0.5 * w;
      }
    }
  const Eigen::VectorXd o = b.origin(j);
  QuadraticReward r;
  r.Q = -W2;                                 // -x^T Q x
  r.q = r.Q * o + 0.5 * w1;                  // 2 q^T x
  r.r0 = W(0, 0) - o.dot(r.Q * o) - w1.dot(o);
  r.action_cost = action_cost;
  return r;
}

AffineModel affine_model(const ForwardModuleBank& bank, int i) {
  const ForwardModuleReport rep = bank.report(i);
  return {rep.A, rep.B, rep.c};
}

LqrModuleBank derive_lqr_modules(const RewardModuleBank& reward, const ForwardModuleBank& forward,
                                 const LqrDerivation& d) {
  std::vector<LqrModule> modules;
  for (int j = 0; j < reward.modules(); ++j) {
    QuadraticReward r = quadratic_reward(reward, j, d.action_cost);
    r.Q = psd_projection(r.Q, d.q_floor);
    for (int i = 0; i < forward.modules(); ++i) {
      const AffineModel m = affine_model(forward, i);
      LqrModule mod;
      mod.reward = j;
      mod.forward = i;
      mod.B = m.B;
      try {
        mod.value = solve_discounted_lqr(m, r, d.tau);
      } catch (const LqrError& e) {
        throw LqrError("RL module " + lqr_module_label(i, j) + ": " + e.what());
      }
      modules.push_back(std::move(mod));
    }
  }
  return LqrModuleBank(std::move(modules), d.tau, d.action_cost, d.action_limit);
}

WalkerAgent::WalkerAgent(double dt, const ArbiterParams& arbiter, const RewardModuleBank& reward,
                         const ForwardModuleBank& forward, LqrModuleBank rl)
    : dt_(dt), reward_(reward), forward_(forward), rl_(std::move(rl)), arbiter_(arbiter) {
  lambda_c_ = Eigen::VectorXd::Constant(rl_.modules(), 1.0 / rl_.modules());
  lambda_r_ = Eigen::VectorXd::Constant(reward_.modules(), 1.0 / reward_.modules());
  lambda_f_ = Eigen::VectorXd::Constant(forward_.modules(), 1.0 / forward_.modules());
  u_prev_.resize(1);
}

void WalkerAgent::begin_trial() {
  reward_.reset();
  forward_.reset();
  arbiter_.reset();
}

double WalkerAgent::step(const WalkerObservation& o) {
  if (o.has_transition) {
    u_prev_[0] = o.u_prev;
    lambda_r_ = reward_.observe(o.x_prev, u_prev_, o.r_prev);             // Eqs 1-5
    const double r_hat = reward_.reward_estimate();                       // Eq 21
    xdot_ = (o.x - o.x_prev) / dt_;
    lambda_f_ = forward_.observe(o.x_prev, u_prev_, xdot_);               // Eqs 11-15
    forward_.prediction(xdot_hat_);                                       // Eq 22
    rl_.td_errors(o.x_prev, r_hat, xdot_hat_);                            // Eq 20
    lambda_c_ = arbiter_.observe(rl_.last_td_errors(), lambda_r_, lambda_f_);  // Eqs 17, 19, 23, 24
  } else {
    lambda_r_ = reward_.prior(o.x);
    lambda_f_ = forward_.prior(o.x);
    lambda_c_ = arbiter_.prior(lambda_r_, lambda_f_);                     // Eq 23 alone
  }
  return Arbiter::mix(rl_.greedy_actions(o.x), lambda_c_)[0];             // Eqs 28, 29
}

}  // namespace mosaic
