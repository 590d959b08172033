#include "mosaic/core/spatial_prior.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace mosaic {

SpatialPrior::SpatialPrior(const StateSpace& space, std::vector<int> dims) : dims_(std::move(dims)) {
  for (int d : dims_) periodic_.push_back(space.periodic.at(d));
  set(Eigen::VectorXd::Zero(dim()), Eigen::MatrixXd::Identity(dim(), dim()));
}

void SpatialPrior::set(const Eigen::VectorXd& centre, const Eigen::MatrixXd& covariance) {
  if (dim() == 0) {  // no spatial prior (e.g. the walker's reward modules): density 1
    centre_.resize(0);
    covariance_.resize(0, 0);
    precision_.resize(0, 0);
    log_norm_ = 0.0;
    return;
  }
  Eigen::LLT<Eigen::MatrixXd> llt(covariance);
  if (llt.info() != Eigen::Success) throw std::invalid_argument("spatial prior covariance is not positive definite");
  centre_ = centre;
  for (int i = 0; i < dim(); ++i)
    if (periodic_[i]) centre_[i] = wrap_angle(centre_[i]);
  covariance_ = covariance;
  precision_ = llt.solve(Eigen::MatrixXd::Identity(dim(), dim()));
  const double log_det = 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
  log_norm_ = -0.5 * (dim() * std::log(2.0 * std::numbers::pi) + log_det);
}

void SpatialPrior::deviation(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> d) const {
  for (int i = 0; i < dim(); ++i) {
    const double diff = x[dims_[i]] - centre_[i];
    d[i] = periodic_[i] ? wrap_angle(diff) : diff;
  }
}

double SpatialPrior::log_density(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  double q = 0.0;
  if (dim() == 1) {
    const double diff = x[dims_[0]] - centre_[0];
    const double d = periodic_[0] ? wrap_angle(diff) : diff;
    q = d * d * precision_(0, 0);
  } else {
    Eigen::VectorXd d(dim());
    deviation(x, d);
    q = d.dot(precision_ * d);
  }
  return log_norm_ - 0.5 * q;
}

void SpatialPrior::log_density_of(const Eigen::Ref<const Eigen::MatrixXd>& X, double* out, Eigen::Index out_stride) const {
  if (dim() != 1) {
    for (Eigen::Index n = 0; n < X.cols(); ++n) out[n * out_stride] = log_density(X.col(n));
    return;
  }
  // log_density's one-coordinate case, sample by sample.
  const double* __restrict x = X.data() + dims_[0];
  const Eigen::Index stride = X.outerStride();
  const double c0 = centre_[0], prec = precision_(0, 0);
  for (Eigen::Index n = 0; n < X.cols(); ++n) {
    const double diff = x[n * stride] - c0;
    const double d = periodic_[0] ? wrap_angle(diff) : diff;
    const double q = d * d * prec;
    out[n * out_stride] = log_norm_ - 0.5 * q;
  }
}

void SpatialPrior::fit(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::Ref<const Eigen::VectorXd>& w,
                       double min_variance) {
  Eigen::MatrixXd sin_x(dim(), X.cols()), cos_x(dim(), X.cols());
  for (int i = 0; i < dim(); ++i)
    if (periodic_[i]) {
      sin_x.row(i) = X.row(dims_[i]).array().sin();
      cos_x.row(i) = X.row(dims_[i]).array().cos();
    }
  fit(X, w, min_variance, sin_x, cos_x);
}

void SpatialPrior::fit(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::Ref<const Eigen::VectorXd>& w,
                       double min_variance, const Eigen::Ref<const Eigen::MatrixXd>& sin_x,
                       const Eigen::Ref<const Eigen::MatrixXd>& cos_x) {
  const double total = w.sum();
  if (!(total > 1e-12)) return;  // no data for this module: keep its prior
  Eigen::Index N = X.cols();
  Eigen::VectorXd c(dim());
  for (int i = 0; i < dim(); ++i) {
    const auto row = X.row(dims_[i]);
    if (periodic_[i]) {
      // sum_n sin(x_n) w_n, summed from n = 0 in order (as Eigen sums the
      // unvectorised sin expression), and the same for cos.
      double ss = sin_x(i, 0) * w[0], cs = cos_x(i, 0) * w[0];
      for (Eigen::Index n = 1; n < N; ++n) {
        ss += sin_x(i, n) * w[n];
        cs += cos_x(i, n) * w[n];
      }
      c[i] = std::atan2(ss, cs);
    } else {
      c[i] = row.dot(w) / total;
    }
  }
  centre_ = c;
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(dim(), dim());
  Eigen::VectorXd d(dim()), wd(dim());
  if (dim() == 1) {  // the loop below for one coordinate, written out (the same operations in the same order)
    const double* __restrict x = X.data() + dims_[0];
    const Eigen::Index stride = X.outerStride();
    const double c0 = centre_[0];
    const bool periodic = periodic_[0];
    double s = S(0, 0);
    for (Eigen::Index n = 0; n < N; ++n) {
      const double wn = w[n];
      if (wn == 0.0) continue;
      const double diff = x[n * stride] - c0;
      const double dn = periodic ? wrap_angle(diff) : diff;
      s += dn * (wn * dn);
    }
    S(0, 0) = s;
    N = 0;
  }
  for (Eigen::Index n = 0; n < N; ++n) {
    if (w[n] == 0.0) continue;
    deviation(X.col(n), d);
    // S += w d d^T in the order of Eigen's outer product: S(a, b) += d_b (w d_a).
    for (int a = 0; a < dim(); ++a) wd[a] = w[n] * d[a];
    for (int b = 0; b < dim(); ++b)
      for (int a = 0; a < dim(); ++a) S(a, b) += d[b] * wd[a];
  }
  S /= total;
  for (int i = 0; i < dim(); ++i) S(i, i) = std::max(S(i, i), min_variance);
  // Data on a line (e.g. correlated coordinates) can leave S singular with
  // every diagonal entry above the floor: then widen it by the floor in every
  // direction until it is a proper density.
  for (int k = 0; k < 8 && Eigen::LLT<Eigen::MatrixXd>(S).info() != Eigen::Success; ++k)
    S.diagonal().array() += min_variance * (1 << k);
  set(c, S);
}

}  // namespace mosaic
