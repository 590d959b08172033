// The random-action pretraining data of the reward and forward banks
// (Section 3.1 for the pendulum, Section 4 for the walker), shared by both
// experiments.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "mosaic/core/local_model_bank.hpp"

namespace mosaic {

/// Samples (x, u, r, xdot) of random-action episodes, packed as the reward
/// bank's data (target r, Eq 3) and the forward bank's data (target xdot,
/// Eq 13). Both share X, U and the episode starts (where Eq 24's temporal
/// prior restarts).
class PretrainingSamples {
 public:
  explicit PretrainingSamples(int state_dim) : state_dim_(state_dim) {}

  /// The next sample is the first of an episode.
  void start_episode() { starts_.push_back(size()); }
  /// One sample: state x(t), scalar action u(t), reward r(t), and the state's
  /// rate over the step, (x(t + dt) - x(t)) / dt.
  void add(const Eigen::Ref<const Eigen::VectorXd>& x, double u, double r, const Eigen::Ref<const Eigen::VectorXd>& xdot);
  int size() const { return static_cast<int>(u_.size()); }

  TransitionData reward_data() const { return packed(r_, 1); }
  TransitionData forward_data() const { return packed(xdot_, state_dim_); }

 private:
  TransitionData packed(const std::vector<double>& target, int rows) const;

  int state_dim_;
  std::vector<double> x_, u_, r_, xdot_;  // column-major, one column per sample
  std::vector<int> starts_;
};

/// Mean responsibility of the samples of each ground-truth label, for the
/// figures and modules.json: `lambda` is modules x samples (a bank's fit
/// output), `label[t]` in [0, labels); the result is labels x modules (a row
/// with no sample stays 0).
Eigen::MatrixXd mean_responsibility_by(const Eigen::MatrixXd& lambda, const std::vector<int>& label, int labels);

}  // namespace mosaic
