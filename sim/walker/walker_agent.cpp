#include "walker_agent.hpp"

#include "mosaic/task/checkpoint.hpp"
#include "walker_experiment.hpp"  // walker_state_space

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

double fastest_unstable_rate(const Eigen::MatrixXd& A) {
  return A.eigenvalues().real().maxCoeff();
}

double module_tau(const LqrDerivation& d, const Eigen::MatrixXd& A) {
  if (d.tau_rule == LqrDerivation::TauRule::shared) return d.tau;
  const double lambda = fastest_unstable_rate(A);
  return lambda > 0.0 ? d.kappa / (2.0 * lambda) : d.tau;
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
      mod.tau = module_tau(d, m.A);
      try {
        mod.value = solve_discounted_lqr(m, r, mod.tau);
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
    : learner_(walker_state_space(), dt, reward, forward, std::make_unique<LqrValueModules>(std::move(rl)), arbiter) {}

void WalkerAgent::save_learned(Checkpoint& c) const { put_learner(c, "agent", learner_); }
void WalkerAgent::restore_learned(const Checkpoint& c) { restore_learner(c, "agent", learner_); }

}  // namespace mosaic
