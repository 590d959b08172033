// RL module bank (Section 2.3, Eqs 20, 25-28): K value functions V_k (NGNets),
// their continuous-time TD errors, responsibility-weighted gradient learning
// and greedy actions.
//
// Per control step k the caller (agent or RL component) does, in this order:
//   td_errors(x(k-1), r_hat(k-1), xdot_hat(k-1))   Eq 20, weights W(k)
//   greedy_actions(x(k), d xdot_hat / d u)          Eq 28, weights W(k)
//   learn(lambda_c(k-1))                             Eqs 25-27, W(k) -> W(k+1)
// so every output at step k uses weights from before the step's update; a
// distributed run, where lambda_c arrives from another process, gets the same
// numbers.
#pragma once

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "mosaic/core/ngnet.hpp"

namespace mosaic {

struct RLModuleBankParams {
  int modules = 4;
  double tau = 1.0;             // time constant of the value function [s] (Eq 18)
  double learning_rate = 1.0;   // eta^c (Eq 26)
  double initial_weight_std = 0.0;  // W ~ N(0, std^2) at start; breaks symmetry between modules
  double dt = 0.05;             // Euler step of the learning dynamics [s]
  NGNetGrid grid;
  double action_cost = 0.001;   // c of S(u) = 1/2 c |u|^2: S'^-1(y) = y / c (Eq 28)
  double action_limit = 10.0;   // |u_d| <= limit; the exact constrained greedy action of a quadratic S
};

/// Eq 28 for a quadratic action cost S(u) = 1/2 c |u|^2 under a box limit:
///   u = clip(S'^-1(J^T dV/dx^T)) = clip(J^T dV/dx^T / c, -limit, limit).
/// For a separable quadratic cost the clip is the exact constrained argmax of
/// r + dV/dx xdot over the box. dV_dx: n; J = d xdot / d u: n x m.
Eigen::VectorXd greedy_action(const Eigen::Ref<const Eigen::VectorXd>& dV_dx, const Eigen::Ref<const Eigen::MatrixXd>& J,
                              double action_cost, double limit);

class RLModuleBank {
 public:
  RLModuleBank() = default;
  RLModuleBank(const RLModuleBankParams& params, std::mt19937_64& rng);

  int modules() const { return params_.modules; }
  const RLModuleBankParams& params() const { return params_; }

  /// Eq 20 for every module at state x: delta_k = r_hat - V_k/tau + dV_k/dx xdot_hat_k.
  /// xdot_hat: 2 x 1 (shared by all modules) or 2 x K (one per module, MMRL).
  const Eigen::VectorXd& td_errors(const Eigen::Vector2d& x, double r_hat, const Eigen::MatrixXd& xdot_hat);
  const Eigen::VectorXd& last_td_errors() const { return delta_; }

  /// Eq 28 for every module at x: u_k = clip(S'^-1(J_k^T dV_k/dx^T)); columns of the result.
  /// J: d xdot_hat / d u, 2 x m (shared) or a list of K of them (MMRL).
  const Eigen::MatrixXd& greedy_actions(const Eigen::Vector2d& x, const Eigen::MatrixXd& J);
  const Eigen::MatrixXd& greedy_actions(const Eigen::Vector2d& x, const std::vector<Eigen::MatrixXd>& J);

  /// Eqs 25-27, one Euler step of the learning dynamics with the last td_errors():
  /// W_k -= eta dt lambda_k delta_k d delta_k / d W_k.
  void learn(const Eigen::VectorXd& lambda);

  /// Over-rotation: the trial ends at x_T with reward `reward_rate` paid for
  /// `steps` more steps while the state is held (Doya 2000's "-1 for 1 s"):
  /// that many Eq 27 updates with delta = reward_rate - V_k(x_T)/tau, xdot = 0.
  void terminal_update(const Eigen::Vector2d& x_T, double reward_rate, int steps, const Eigen::VectorXd& lambda);

  double value(int k, const Eigen::Vector2d& x) const;
  Eigen::Vector2d value_gradient(int k, const Eigen::Vector2d& x) const;
  const Eigen::MatrixXd& weights(int k) const {
    flush(k);
    return W_[k];
  }
  /// The learned model as a whole: every module's NGNet weights W_k. The
  /// rest (basis caches, the TD error's ingredients, the projections W_k [c, c'])
  /// is per-step scratch that a trial's first step derives afresh from W, so
  /// a bank whose model is restored at a trial boundary continues bit for bit.
  const std::vector<Eigen::MatrixXd>& model() const {
    flush_all();
    return W_;
  }
  /// Throws std::invalid_argument when the count or a shape differs from the bank's.
  void set_model(const std::vector<Eigen::MatrixXd>& W);
  const NGNet2D& net() const { return net_; }

 private:
  const NGNetBasis& basis_at(const Eigen::Vector2d& x);
  template <class JacobianOf>
  const Eigen::MatrixXd& greedy_actions_with(const Eigen::Vector2d& x, int action_dim, JacobianOf&& J);

  /// Makes module k's (every module's) pending Eq 27 update in W.
  void flush(int k) const;
  void flush_all() const;
  /// wc = W_k c, wdc = W_k c' at basis b, making W_k's pending update in the same pass.
  void project(int k, const NGNetBasis& b, Eigen::VectorXd& wc, Eigen::VectorXd& wdc);

  RLModuleBankParams params_;
  NGNet2D net_;
  // The weights with the last learn()'s update pending (pending_[k]: W_k -=
  // pending_left_[k] pending_c_^T + pending_right_[k] pending_dc_^T): every
  // reader of W_ makes it first, so what a reader sees is the updated W. The
  // const readers (weights, model, value) do it too: W_ is mutable for that,
  // and a bank, as before, is used by one thread at a time.
  mutable std::vector<Eigen::MatrixXd> W_;
  mutable std::vector<bool> pending_;
  std::vector<Eigen::VectorXd> pending_left_, pending_right_;
  Eigen::VectorXd pending_c_, pending_dc_;
  // Two cached bases: x(k) evaluated for the action is x(k-1) of the next TD error.
  NGNetBasis cache_[2];
  Eigen::Vector2d cache_x_[2];
  bool cache_valid_[2] = {false, false};
  int cache_next_ = 0;
  // Learning ingredients of the last td_errors call.
  NGNetBasis td_basis_;
  Eigen::MatrixXd td_xdot_;
  Eigen::VectorXd delta_;
  Eigen::MatrixXd actions_;
  Eigen::VectorXd wc_, wdc_;
  // W_k [c, c'] at the state of the last greedy_actions call, kept current
  // through learn() by its rank-2 change, so the next step's TD error at that
  // same state costs O(n) instead of a pass over W (an exact identity; only
  // the rounding differs from recomputing).
  bool proj_valid_ = false;
  Eigen::Vector2d proj_x_;
  Eigen::VectorXd proj_c_, proj_dc_;
  std::vector<Eigen::VectorXd> proj_wc_, proj_wdc_;
};

}  // namespace mosaic
