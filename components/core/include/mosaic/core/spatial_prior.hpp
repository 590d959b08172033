// Gaussian spatial-locality prior of a module (Eqs 6 and 16) and its
// responsibility-weighted estimate (Eq 7 and the matching covariance).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "mosaic/core/state_space.hpp"

namespace mosaic {

/// log N(x_s; centre, Sigma) over the selected state coordinates `dims`
/// (Eq 6 / 16), with wrapped differences on periodic coordinates.
class SpatialPrior {
 public:
  SpatialPrior() = default;
  SpatialPrior(const StateSpace& space, std::vector<int> dims);

  const std::vector<int>& dims() const { return dims_; }
  int dim() const { return static_cast<int>(dims_.size()); }

  /// centre: in the selected coordinates; covariance: dim x dim, positive definite.
  void set(const Eigen::VectorXd& centre, const Eigen::MatrixXd& covariance);
  const Eigen::VectorXd& centre() const { return centre_; }
  const Eigen::MatrixXd& covariance() const { return covariance_; }

  /// Deviation of full state x from the centre on the selected coordinates.
  void deviation(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> d) const;

  /// log of Eq 6 at full state x.
  double log_density(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// log_density at every column n of X (full states), into out[n * out_stride]; the same bits.
  void log_density_of(const Eigen::Ref<const Eigen::MatrixXd>& X, double* out, Eigen::Index out_stride) const;

  /// Weighted estimate (Eq 7): centre = <x> / <1>, circular on periodic
  /// coordinates; covariance = <d d^T> / <1> about the new centre, floored at
  /// `min_variance` on the diagonal so a module that sees little data keeps a
  /// proper density. X: samples as columns (full state); w: responsibilities.
  void fit(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::Ref<const Eigen::VectorXd>& w,
           double min_variance);
  /// The same estimate with sin and cos of X's rows dims() given (dim() x N
  /// each; rows of non-periodic coordinates are not read): for repeated fits
  /// over the same samples (EM).
  void fit(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::Ref<const Eigen::VectorXd>& w,
           double min_variance, const Eigen::Ref<const Eigen::MatrixXd>& sin_x,
           const Eigen::Ref<const Eigen::MatrixXd>& cos_x);

 private:
  std::vector<bool> periodic_;  // per selected coordinate
  std::vector<int> dims_;
  Eigen::VectorXd centre_;
  Eigen::MatrixXd covariance_, precision_;
  double log_norm_ = 0.0;  // -0.5 (n log 2pi + log|Sigma|)
};

}  // namespace mosaic
