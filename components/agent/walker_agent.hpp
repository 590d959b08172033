// MOSAIC-MR controlling the two-link walker (Section 4): the pretrained reward
// bank (2 quadratic modules) and forward bank (20 linear modules), one
// analytically derived RL module per (reward, forward) pair (rl/lqr.hpp), and
// the same arbiter as the pendulum (Eqs 17-24, 29). No learner reads the
// plant's contact state: which leg stands is inferred by the banks.
//
// Step contract, once per observation x(k) of a trial (k = 0, 1, ...), as for
// the pendulum agents: when k > 0 the transition (x(k-1), u(k-1), r(k-1)) is
// observed first (xdot(k-1) = (x(k) - x(k-1)) / dt), then u(k) is returned.
#pragma once

#include <Eigen/Dense>

#include "arbiter/arbiter.hpp"
#include "forward/forward_module_bank.hpp"
#include "reward/reward_module_bank.hpp"
#include "rl/lqr.hpp"

namespace mosaic {

struct WalkerObservation {
  Eigen::Vector4d x = Eigen::Vector4d::Zero();  // x(k)
  bool has_transition = false;
  Eigen::Vector4d x_prev = Eigen::Vector4d::Zero();
  double u_prev = 0.0;  // u(k-1) as applied [N m]
  double r_prev = 0.0;  // r(k-1) observed
};

/// Reward module j as r = -x^T Q x + 2 q^T x + r0 - S(u) over the full state:
/// its regression W_j z(x - o_j) with z = [1, d_s, upper(d_s d_s^T)] (Eq 3)
/// expanded about the origin. Q is returned as fitted (maybe indefinite).
QuadraticReward quadratic_reward(const RewardModuleBank& bank, int j, double action_cost);
/// Forward module i as xdot = A x + B u + c (Eq 13 expanded).
AffineModel affine_model(const ForwardModuleBank& bank, int i);

struct LqrDerivation {
  double tau = 1.0;            // discount 1/tau (Eq 18) [s]
  double action_cost = 0.1;    // c of S(u) = 1/2 c T^2
  double action_limit = 0.05;  // |u_k| <= limit [N m] (the plant's torque limit)
  double q_floor = 1e-6;       // added to Q's diagonal after the PSD projection
};

/// The 40 RL modules: k = j * forward.modules() + i for reward j, forward i.
/// Throws LqrError naming the pair when one has no stabilising solution.
LqrModuleBank derive_lqr_modules(const RewardModuleBank& reward, const ForwardModuleBank& forward,
                                 const LqrDerivation& d);

class WalkerAgent {
 public:
  WalkerAgent(double dt, const ArbiterParams& arbiter, const RewardModuleBank& reward, const ForwardModuleBank& forward,
              LqrModuleBank rl);

  void begin_trial();
  /// See the step contract. Returns u(k) [N m] before the plant's clip.
  double step(const WalkerObservation& o);

  int rl_modules() const { return rl_.modules(); }
  const Eigen::VectorXd& rl_responsibility() const { return lambda_c_; }
  const Eigen::VectorXd& reward_responsibility() const { return lambda_r_; }
  const Eigen::VectorXd& forward_responsibility() const { return lambda_f_; }
  const Eigen::VectorXd& td_errors() const { return rl_.last_td_errors(); }
  const LqrModuleBank& rl() const { return rl_; }
  const RewardModuleBank& reward() const { return reward_; }
  const ForwardModuleBank& forward() const { return forward_; }

 private:
  double dt_;
  RewardModuleBank reward_;
  ForwardModuleBank forward_;
  LqrModuleBank rl_;
  Arbiter arbiter_;
  Eigen::VectorXd lambda_c_, lambda_r_, lambda_f_, u_prev_, xdot_, xdot_hat_;
};

}  // namespace mosaic
