#include "mosaic/core/responsibility.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace mosaic {

double log_gaussian(double squared_error, double variance) {
  return -0.5 * std::log(2.0 * std::numbers::pi * variance) - 0.5 * squared_error / variance;
}

namespace {

/// normalize_log_weights on n entries; N > 0 fixes n at compile time (the
/// banks of four modules the pendulum's three banks use), so the loops
/// unroll. Each entry sees the same operations in the same order either way.
/// log_w and p may be the same vector.
template <int N>
double normalize_log_weights_n(Eigen::Index n_run, const double* log_w, double* p) {
  const Eigen::Index n = N > 0 ? N : n_run;
  double top = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < n; ++i)
    if (log_w[i] > top) top = log_w[i];  // NaN compares false: never the max
  if (!std::isfinite(top)) {
    for (Eigen::Index i = 0; i < n; ++i) p[i] = 1.0 / static_cast<double>(n);
    return -std::numeric_limits<double>::infinity();
  }
  double sum = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    // The largest entries give exp(0) = 1 exactly: no call for them.
    const double diff = log_w[i] - top;
    const double w = std::isnan(diff) ? 0.0 : diff == 0.0 ? 1.0 : std::exp(diff);
    p[i] = w;
    sum += w;
  }
  for (Eigen::Index i = 0; i < n; ++i) p[i] /= sum;  // sum >= 1: the max term contributes exp(0)
  return top + std::log(sum);
}

}  // namespace

double normalize_log_weights(const Eigen::Ref<const Eigen::VectorXd>& log_w,
                             Eigen::Ref<Eigen::VectorXd> p) {
  const Eigen::Index n = log_w.size();
  if (n == 4) return normalize_log_weights_n<4>(n, log_w.data(), p.data());
  return normalize_log_weights_n<0>(n, log_w.data(), p.data());
}

double episode_group_posterior(const Eigen::Ref<const Eigen::MatrixXd>& log_emission, int per_group,
                               Eigen::Ref<Eigen::MatrixXd> posterior) {
  const Eigen::Index M = log_emission.rows(), T = log_emission.cols();
  if (per_group < 1 || M % per_group != 0)
    throw std::invalid_argument("episode_group_posterior: per_group must divide the modules");
  const Eigen::Index G = M / per_group;
  Eigen::VectorXd log_q = Eigen::VectorXd::Constant(G, -std::log(static_cast<double>(G)));
  Eigen::VectorXd within(per_group);
  for (Eigen::Index t = 0; t < T; ++t)
    for (Eigen::Index g = 0; g < G; ++g) {
      // Eq 1 inside group g at step t; its normaliser is the group's evidence at t.
      const double log_sum = normalize_log_weights(log_emission.col(t).segment(g * per_group, per_group), within);
      if (!std::isfinite(log_sum)) throw std::invalid_argument("episode_group_posterior: no module explains a step");
      posterior.col(t).segment(g * per_group, per_group) = within;
      log_q[g] += log_sum - std::log(static_cast<double>(per_group));
    }
  Eigen::VectorXd q(G);
  const double log_p = normalize_log_weights(log_q, q);
  for (Eigen::Index g = 0; g < G; ++g) posterior.middleRows(g * per_group, per_group) *= q[g];
  return log_p;
}

ResponsibilitySignal::ResponsibilitySignal(int n, const ResponsibilityParams& params)
    : params_(params),
      decay_(params.alpha_per_step ? params.alpha : std::pow(params.alpha, params.dt)),
      log_norm_(-0.5 * std::log(2.0 * std::numbers::pi * params.variance)),
      half_inv_var_(0.5 / params.variance),
      E_(Eigen::VectorXd::Zero(n)),
      prior_(Eigen::VectorXd::Constant(n, 1.0 / n)),
      log_likelihood_(Eigen::VectorXd::Zero(n)),
      posterior_(Eigen::VectorXd::Constant(n, 1.0 / n)),
      scratch_(n) {}

void ResponsibilitySignal::reset() {
  E_.setZero();
  prior_.setConstant(1.0 / size());
  posterior_.setConstant(1.0 / size());
  log_likelihood_.setZero();
}

void ResponsibilitySignal::log_prior_into(const Eigen::Ref<const Eigen::VectorXd>& extra,
                                          Eigen::VectorXd& out) const {
  // Eq 4: P(m) ∝ 1/(sqrt(2 pi) sigma) exp(-E_m(t - dt) / (2 sigma^2)), times extra.
  out = log_norm_ - half_inv_var_ * E_.array();
  if (extra.size() != 0) out += extra;
}

const Eigen::VectorXd& ResponsibilitySignal::prior(const Eigen::Ref<const Eigen::VectorXd>& extra) {
  log_prior_into(extra, scratch_);
  normalize_log_weights(scratch_, prior_);
  return prior_;
}

const Eigen::VectorXd& ResponsibilitySignal::observe(
    const Eigen::Ref<const Eigen::VectorXd>& sq, const Eigen::Ref<const Eigen::VectorXd>& extra) {
  log_prior_into(extra, scratch_);
  scratch_.array() -= normalize_log_weights(scratch_, prior_);  // normalised log prior
  log_likelihood_ = log_norm_ - half_inv_var_ * sq.array();  // Eq 2
  scratch_ += log_likelihood_;                                // Eq 1 numerator, log
  log_evidence_ = normalize_log_weights(scratch_, posterior_);
  // Eq 5: E(t) = e(t)^2 + alpha^dt E(t - dt) (or its normalised reading, see LowPass)
  if (params_.low_pass == ResponsibilityParams::LowPass::normalised)
    E_ = (1.0 - decay_) * sq + decay_ * E_;
  else
    E_ = sq + decay_ * E_;
  return posterior_;
}

}  // namespace mosaic
