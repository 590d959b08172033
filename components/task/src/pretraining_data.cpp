#include "mosaic/task/pretraining_data.hpp"

#include <stdexcept>

namespace mosaic {

void PretrainingSamples::add(const Eigen::Ref<const Eigen::VectorXd>& x, double u, double r,
                             const Eigen::Ref<const Eigen::VectorXd>& xdot) {
  if (x.size() != state_dim_ || xdot.size() != state_dim_)
    throw std::invalid_argument("PretrainingSamples::add: state of the wrong dimension");
  x_.insert(x_.end(), x.data(), x.data() + state_dim_);
  u_.push_back(u);
  r_.push_back(r);
  xdot_.insert(xdot_.end(), xdot.data(), xdot.data() + state_dim_);
}

TransitionData PretrainingSamples::packed(const std::vector<double>& target, int rows) const {
  const int n = size();
  TransitionData d;
  d.X = Eigen::Map<const Eigen::MatrixXd>(x_.data(), state_dim_, n);
  d.U = Eigen::Map<const Eigen::MatrixXd>(u_.data(), 1, n);
  d.Y = Eigen::Map<const Eigen::MatrixXd>(target.data(), rows, n);
  d.trial_start = starts_;
  return d;
}

Eigen::MatrixXd mean_responsibility_by(const Eigen::MatrixXd& lambda, const std::vector<int>& label, int labels) {
  if (static_cast<Eigen::Index>(label.size()) != lambda.cols())
    throw std::invalid_argument("mean_responsibility_by: one label per sample");
  Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(labels, lambda.rows());
  Eigen::VectorXd count = Eigen::VectorXd::Zero(labels);
  for (Eigen::Index t = 0; t < lambda.cols(); ++t) {
    mean.row(label[t]) += lambda.col(t).transpose();
    count[label[t]] += 1.0;
  }
  for (int l = 0; l < labels; ++l)
    if (count[l] > 0) mean.row(l) /= count[l];
  return mean;
}

}  // namespace mosaic
