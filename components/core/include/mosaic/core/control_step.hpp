// The one MOSAIC-MR control step (Figure 1, Section 2), as four stages over
// the reward bank, the forward bank, the value modules and the arbiter. The
// library learner (MosaicMrLearner::step) runs the stages in order in one
// call; the split components (components/reward, forward, rl, arbiter) run
// one stage each on the numbers that arrive on their topics. Both call these
// functions and nothing else, so there is one copy of the step and a
// distributed run gives exactly the numbers of an in-process one.
//
// Step k of a trial, given x(k) and, for k > 0, the transition
// (x(k-1), u(k-1), r(k-1)):
//   1. reward_stage   lambda^r(k) by Eqs 1-5 on the transition and r_hat (Eq 21);
//                     at a trial's first state the prior at x(k) (Eqs 4, 6).
//   2. forward_stage  lambda^f(k) by Eqs 11-15 on xdot(k-1) = (x(k) ⊖ x(k-1)) / dt
//                     and xdot_hat (Eq 22); the prior at x(k) (Eqs 14, 16) and,
//                     when an action is wanted, d xdot_hat / d u under it (Eq 28).
//   3. rl_stage       TD errors (Eq 20) on the transition, greedy actions at x(k) (Eq 28).
//   4. arbiter_stage  lambda^c(k) (Eqs 17, 19, 23, 24; the prior alone at a
//                     trial's first state) and u(k) = sum_k lambda_k^c u_k (Eq 29).
//   then learn_stage  Eqs 25-27 with lambda^c(k), after the outputs of step k.
// Each stage restarts its bank's temporal continuity at a trial's first state.
#pragma once

#include <Eigen/Dense>
#include <memory>

#include "mosaic/core/arbiter.hpp"
#include "mosaic/core/forward_module_bank.hpp"
#include "mosaic/core/reward_module_bank.hpp"
#include "mosaic/core/state_space.hpp"
#include "mosaic/core/value_modules.hpp"

namespace mosaic {

/// What a learner sees at step k. No learner reads the sub-environment.
struct Observation {
  Eigen::VectorXd x;             // x(k), n
  bool has_transition = false;   // false at a trial's first state
  Eigen::VectorXd x_prev;        // x(k-1), n
  Eigen::VectorXd u_prev;        // u(k-1) as applied, m
  double r_prev = 0.0;           // r(k-1) as observed
  bool wants_action = true;      // false at a trial's last state
};

/// xdot(k-1) = (x(k) ⊖ x(k-1)) / dt, the Euler derivative (Figure 2 caption),
/// wrapped on the space's periodic coordinates.
void euler_derivative(const StateSpace& space, const Eigen::Ref<const Eigen::VectorXd>& x,
                      const Eigen::Ref<const Eigen::VectorXd>& x_prev, double dt, Eigen::VectorXd& xdot);

struct RewardStageOutput {
  const Eigen::VectorXd* lambda = nullptr;  // lambda^r (posterior), or the prior at a trial start
  double r_hat = 0.0;                       // Eq 21 (0 at a trial start)
};
RewardStageOutput reward_stage(RewardModuleBank& bank, const Observation& o);

struct ForwardStage {
  StateSpace space;
  double dt = 0.05;  // [s]
  /// Compute J = d xdot_hat / d u at x(k) (the value modules need it).
  bool input_jacobian = true;
  /// Compute the prior at x(k) on every step, not only where the step needs it.
  bool always_next_prior = false;
  // outputs of the last call
  const Eigen::VectorXd* lambda = nullptr;  // lambda^f (posterior), or the prior at a trial start
  const Eigen::VectorXd* next_prior = nullptr;  // the prior at x(k) (Eqs 14, 16), when computed
  Eigen::VectorXd xdot, xdot_hat;           // on a transition: xdot(k-1) and Eq 22
  Eigen::MatrixXd J;                        // n x m, when an action is wanted and input_jacobian
};
void forward_stage(ForwardModuleBank& bank, const Observation& o, ForwardStage& out);

/// TD errors on a transition (valid only then) and, when an action is wanted,
/// the greedy actions (m x K); reads r_hat, xdot_hat and J from stages 1-2.
struct RlStageOutput {
  const Eigen::VectorXd* td_errors = nullptr;
  const Eigen::MatrixXd* actions = nullptr;
};
RlStageOutput rl_stage(ValueModules& rl, const Observation& o, double r_hat,
                       const Eigen::Ref<const Eigen::MatrixXd>& xdot_hat, const Eigen::MatrixXd& J);

/// lambda^c and, when an action is wanted and `actions` is given, u(k) (Eq 29).
const Eigen::VectorXd& arbiter_stage(Arbiter& arbiter, const Observation& o, const Eigen::VectorXd& td_errors,
                                     const Eigen::VectorXd& lambda_r, const Eigen::VectorXd& lambda_f,
                                     const Eigen::MatrixXd* actions, Eigen::VectorXd& u);

/// Eq 29: u = sum_k lambda_k u_k for the columns u_k of `actions` (m x K).
void mix_actions(const Eigen::MatrixXd& actions, const Eigen::VectorXd& lambda, Eigen::VectorXd& u);

/// Eqs 25-27 on a transition, with lambda^c of the same step.
inline void learn_stage(ValueModules& rl, const Observation& o, const Eigen::VectorXd& lambda_c) {
  if (o.has_transition) rl.learn(lambda_c);
}

/// MOSAIC-MR's learner in one object: the four stages in order per step.
/// The reward and forward banks come pretrained; the value modules are the
/// task's (NGNet learned by TD, or LQR-derived).
class MosaicMrLearner {
 public:
  MosaicMrLearner(const StateSpace& space, double dt, RewardModuleBank reward, ForwardModuleBank forward,
                  std::unique_ptr<ValueModules> rl, const ArbiterParams& arbiter);

  /// One control step; returns u(k) (m; zero when no action is wanted).
  const Eigen::VectorXd& step(const Observation& o);
  /// The trial ended in a terminal state x_T: the value modules learn it.
  void terminal(const Eigen::Ref<const Eigen::VectorXd>& x_T, const TerminalReward& t) {
    rl_->terminal(x_T, t, lambda_c_);
  }

  int rl_modules() const { return rl_->modules(); }
  const Eigen::VectorXd& rl_responsibility() const { return lambda_c_; }
  const Eigen::VectorXd& reward_responsibility() const { return *reward_out_.lambda; }
  const Eigen::VectorXd& forward_responsibility() const { return *forward_.lambda; }
  /// TD errors of the last transition (Eq 20).
  const Eigen::VectorXd& td_errors() const { return rl_->last_td_errors(); }
  const ValueModules& rl() const { return *rl_; }
  const RewardModuleBank& reward() const { return reward_; }
  const ForwardModuleBank& forward() const { return forward_bank_; }
  const Arbiter& arbiter() const { return arbiter_; }
  /// The learned parts, for restoring a checkpoint at a trial boundary (the
  /// stages' outputs are per-step scratch that a trial's first step derives afresh).
  RewardModuleBank& reward_for_restore() { return reward_; }
  ForwardModuleBank& forward_for_restore() { return forward_bank_; }
  ValueModules& rl_for_restore() { return *rl_; }
  Arbiter& arbiter_for_restore() { return arbiter_; }

 private:
  RewardModuleBank reward_;
  ForwardModuleBank forward_bank_;
  std::unique_ptr<ValueModules> rl_;
  Arbiter arbiter_;
  RewardStageOutput reward_out_;
  ForwardStage forward_;
  Eigen::VectorXd lambda_c_, u_;
};

}  // namespace mosaic
