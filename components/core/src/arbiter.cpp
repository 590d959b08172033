#include "mosaic/core/arbiter.hpp"

#include <cmath>
#include <stdexcept>

namespace mosaic {

Arbiter::Arbiter(const ArbiterParams& p) : params_(p), signal_(p.rl_modules, p.responsibility) {
  if (p.rl_modules < 1 || p.reward_modules < 1 || p.forward_modules < 1)
    throw std::invalid_argument("the arbiter needs at least one module of each kind");
  counts_ = Eigen::MatrixXd::Constant(p.reward_modules * p.forward_modules, p.rl_modules, p.frequency_pseudo_count);
  frequency_ = Eigen::VectorXd::Constant(p.rl_modules, 1.0 / p.rl_modules);
  log_frequency_ = Eigen::VectorXd::Zero(p.rl_modules);
  sq_.resize(p.rl_modules);
  pair_.resize(p.reward_modules * p.forward_modules);
}

const Eigen::VectorXd& Arbiter::selection_frequency(const Eigen::VectorXd& lambda_r, const Eigen::VectorXd& lambda_f) {
  // Written out in the order Eigen evaluates the row sums (from column 0 on)
  // and the scaled row additions, without its per-cell expression set-up.
  const int F = params_.forward_modules, K = params_.rl_modules;
  const Eigen::Index cells = counts_.rows();
  const double* counts = counts_.data();  // column-major: counts(cell, k) = counts[k * cells + cell]
  double* f = frequency_.data();
  for (int k = 0; k < K; ++k) f[k] = 0.0;
  for (int j = 0; j < params_.reward_modules; ++j)
    for (int i = 0; i < F; ++i) {
      const int cell = j * F + i;
      pair_[cell] = lambda_r[j] * lambda_f[i];
      double total = counts[cell];
      for (int k = 1; k < K; ++k) total += counts[k * cells + cell];
      const double share = pair_[cell] / total;
      for (int k = 0; k < K; ++k) f[k] += share * counts[k * cells + cell];
    }
  return frequency_;
}

void Arbiter::log_frequency(const Eigen::VectorXd& lambda_r, const Eigen::VectorXd& lambda_f) {
  if (!params_.selection_frequency_prior) {
    log_frequency_.setZero();
    return;
  }
  selection_frequency(lambda_r, lambda_f);
  log_frequency_ = frequency_.array().log();
  if (params_.prior_power != 1.0) log_frequency_ *= params_.prior_power;
}

const Eigen::VectorXd& Arbiter::prior(const Eigen::VectorXd& lambda_r, const Eigen::VectorXd& lambda_f) {
  log_frequency(lambda_r, lambda_f);
  return signal_.prior(log_frequency_);
}

const Eigen::VectorXd& Arbiter::observe(const Eigen::VectorXd& td_errors, const Eigen::VectorXd& lambda_r,
                                        const Eigen::VectorXd& lambda_f) {
  log_frequency(lambda_r, lambda_f);  // also fills pair_ when the prior is on
  sq_ = td_errors.array().square();
  const Eigen::VectorXd& lambda_c = signal_.observe(sq_, log_frequency_);
  if (params_.selection_frequency_prior) counts_.noalias() += pair_ * lambda_c.transpose();
  return lambda_c;
}

}  // namespace mosaic
