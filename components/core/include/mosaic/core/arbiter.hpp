// Arbiter (Section 2.3, Eqs 17, 19, 23, 24, 29): turns the RL modules' TD
// errors and the reward and forward responsibilities into the RL
// responsibility lambda^c, and mixes the greedy actions.
//
//   P(k) ∝ P(k | lambda^r, lambda^f) N(E_k^c(t - dt); sigma_c)          (Eq 23)
//   lambda_k^c ∝ P(k) N(delta_k; sigma_c)                               (Eqs 17, 19)
//   E_k^c(t) = delta_k^2 + alpha_c^dt E_k^c(t - dt)                     (Eq 24)
//   u = sum_k lambda_k^c u_k                                            (Eq 29)
//
// The selection-frequency prior P(k | lambda^r, lambda^f) is a table of soft
// counts N[j, i, k] over (reward module j, forward module i): each step adds
// lambda_j^r lambda_i^f lambda_k^c to N[j, i, k], and
//   P(k | lambda^r, lambda^f) = sum_{j,i} lambda_j^r lambda_i^f N[j,i,k] / sum_k' N[j,i,k'].
#pragma once

#include <Eigen/Dense>

#include "mosaic/core/responsibility.hpp"

namespace mosaic {

struct ArbiterParams {
  int rl_modules = 4;
  int reward_modules = 4;
  int forward_modules = 4;
  ResponsibilityParams responsibility{0.15, 0.9, 0.05};  // sigma_c^2, alpha_c, dt (Section 3.2)
  bool selection_frequency_prior = true;
  /// Initial count of every (j, i, k) cell: the prior starts uniform and this
  /// many observations of a cell halve its pull.
  double frequency_pseudo_count = 1.0;
  /// Restart E^c at each trial (Eq 24 sums from the trial's t = 0). When
  /// false, temporal continuity carries over from one trial to the next.
  bool reset_each_trial = true;
  /// Exponent on the selection-frequency prior: P(k | lambda^r, lambda^f)^power
  /// in Eq 23. 1 is the equation as written; larger values let the prior
  /// weigh as many nats as the TD terms it competes with.
  double prior_power = 1.0;
};

class Arbiter {
 public:
  Arbiter() = default;
  explicit Arbiter(const ArbiterParams& params);

  int modules() const { return params_.rl_modules; }
  /// Start of a trial.
  void reset() {
    if (params_.reset_each_trial) signal_.reset();
  }

  /// P(k | lambda^r, lambda^f), the selection-frequency prior (Eq 23, first factor).
  const Eigen::VectorXd& selection_frequency(const Eigen::VectorXd& lambda_r, const Eigen::VectorXd& lambda_f);

  /// Prior P(k) (Eq 23) given reward and forward responsibilities, without a TD error.
  const Eigen::VectorXd& prior(const Eigen::VectorXd& lambda_r, const Eigen::VectorXd& lambda_f);

  /// Posterior lambda^c from the TD errors (Eqs 17, 19), advancing E^c (Eq 24)
  /// and the selection counts.
  const Eigen::VectorXd& observe(const Eigen::VectorXd& td_errors, const Eigen::VectorXd& lambda_r,
                                 const Eigen::VectorXd& lambda_f);

  /// Eq 29 with the given responsibilities: columns of `actions` are u_k.
  static Eigen::VectorXd mix(const Eigen::MatrixXd& actions, const Eigen::VectorXd& lambda) { return actions * lambda; }

  const ResponsibilitySignal& signal() const { return signal_; }
  const Eigen::MatrixXd& counts() const { return counts_; }
  /// The learned model: the selection counts N[j, i, k] (Eq 23's prior). E^c
  /// restarts every trial (reset_each_trial, the default), so the counts
  /// restored at a trial boundary continue the run bit for bit; with
  /// reset_each_trial false, E^c (signal().low_passed_error()) carries over too.
  /// Throws std::invalid_argument when the shape differs or a count is not finite and positive.
  void set_counts(const Eigen::MatrixXd& counts);
  /// E^c (Eq 24) as a whole, the part of the arbiter's state that crosses a
  /// trial boundary when reset_each_trial is false (zero after reset() otherwise).
  const Eigen::VectorXd& low_passed_error() const { return signal_.low_passed_error(); }
  void set_low_passed_error(const Eigen::VectorXd& E) { signal_.set_low_passed_error(E); }

 private:
  void log_frequency(const Eigen::VectorXd& lambda_r, const Eigen::VectorXd& lambda_f);

  ArbiterParams params_;
  ResponsibilitySignal signal_;
  Eigen::MatrixXd counts_;  // (reward x forward) rows, RL columns
  Eigen::VectorXd frequency_, log_frequency_, sq_, pair_;
};

}  // namespace mosaic
