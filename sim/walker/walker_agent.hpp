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

#include "mosaic/core/control_step.hpp"
#include "mosaic/core/lqr.hpp"

namespace mosaic {

class Checkpoint;  // mosaic/task/checkpoint.hpp

/// The walker's learner sees the core's Observation (x = [theta_L, theta_R,
/// their rates], u = [hip torque]).
using WalkerObservation = Observation;

/// Reward module j as r = -x^T Q x + 2 q^T x + r0 - S(u) over the full state:
/// its regression W_j z(x - o_j) with z = [1, d_s, upper(d_s d_s^T)] (Eq 3)
/// expanded about the origin. Q is returned as fitted (maybe indefinite).
QuadraticReward quadratic_reward(const RewardModuleBank& bank, int j, double action_cost);
/// Forward module i as xdot = A x + B u + c (Eq 13 expanded).
AffineModel affine_model(const ForwardModuleBank& bank, int i);

struct LqrDerivation {
  /// Each RL module's time constant: `shared` (tau for all, the paper's one
  /// tau of Eq 18) or `unstable_rate`: tau_k = kappa / (2 lambda_k), lambda_k
  /// the fastest unstable rate (largest eigenvalue real part) of module k's
  /// forward A [1/s]. A module whose A has none (lambda_k <= 0) keeps tau.
  /// Why: the value of letting the stance leg's falling mode go, the integral
  /// of e^{-s/tau} e^{2 lambda s}, is finite only for 1/tau > 2 lambda, and the
  /// oracle walks only with 1/(2 tau) just below that rate (README Section 4).
  enum class TauRule { shared, unstable_rate };
  TauRule tau_rule = TauRule::shared;
  double kappa = 1.0;          // of the unstable_rate rule
  double tau = 1.0;            // discount 1/tau (Eq 18) [s]
  double action_cost = 0.1;    // c of S(u) = 1/2 c T^2
  double action_limit = 0.05;  // |u_k| <= limit [N m] (the plant's torque limit)
  double q_floor = 1e-6;       // added to Q's diagonal after the PSD projection
};

/// lambda_k of the unstable_rate rule: the largest real part of A's eigenvalues [1/s].
double fastest_unstable_rate(const Eigen::MatrixXd& A);
/// The time constant the rule gives a module derived from a model with this A [s].
double module_tau(const LqrDerivation& d, const Eigen::MatrixXd& A);

/// The 40 RL modules: k = j * forward.modules() + i for reward j, forward i.
/// Throws LqrError naming the pair when one has no stabilising solution.
LqrModuleBank derive_lqr_modules(const RewardModuleBank& reward, const ForwardModuleBank& forward,
                                 const LqrDerivation& d);

/// MOSAIC-MR on the walker: the core's one control step (MosaicMrLearner)
/// with LQR-derived value modules.
class WalkerAgent {
 public:
  WalkerAgent(double dt, const ArbiterParams& arbiter, const RewardModuleBank& reward, const ForwardModuleBank& forward,
              LqrModuleBank rl);

  void begin_trial() {}  // each stage restarts at the trial's first state
  /// See the step contract. Returns u(k) [N m] before the plant's clip.
  double step(const WalkerObservation& o) { return learner_.step(o)[0]; }

  int rl_modules() const { return learner_.rl_modules(); }
  const Eigen::VectorXd& rl_responsibility() const { return learner_.rl_responsibility(); }
  const Eigen::VectorXd& reward_responsibility() const { return learner_.reward_responsibility(); }
  const Eigen::VectorXd& forward_responsibility() const { return learner_.forward_responsibility(); }
  const Eigen::VectorXd& td_errors() const { return learner_.td_errors(); }
  const LqrModuleBank& rl() const { return static_cast<const LqrValueModules&>(learner_.rl()).bank(); }
  const RewardModuleBank& reward() const { return learner_.reward(); }
  const ForwardModuleBank& forward() const { return learner_.forward(); }
  /// The learner's state (banks, value modules, selection counts and E^c)
  /// under "agent", for checkpoints at a trial boundary; restore_learned
  /// throws CheckpointError and changes nothing when a part does not fit.
  void save_learned(Checkpoint& c) const;
  void restore_learned(const Checkpoint& c);

 private:
  MosaicMrLearner learner_;
};

}  // namespace mosaic
