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

namespace {

/// Eq 23's P(k | lambda^r, lambda^f) = sum_ji lambda^r_j lambda^f_i counts(ji, k)
/// / sum_k' counts(ji, k') into f (K entries), the cell products into pair:
/// the row sums and the scaled row additions written out in the order Eigen
/// evaluates them (from column 0 on), without its per-cell expression set-up.
/// counts is column-major (cells x K). K_FIXED > 0 fixes K at compile time
/// (the pendulum's 4 RL modules) so the loops over k unroll; each number sees
/// the same operations in the same order either way.
template <int K_FIXED>
void selection_frequency_into(int reward_modules, int forward_modules, int K_run, const double* __restrict counts,
                              const double* lambda_r, const double* lambda_f, double* __restrict pair,
                              double* __restrict f) {
  const int K = K_FIXED > 0 ? K_FIXED : K_run, F = forward_modules;
  const Eigen::Index cells = static_cast<Eigen::Index>(reward_modules) * F;
  for (int k = 0; k < K; ++k) f[k] = 0.0;
  for (int j = 0; j < reward_modules; ++j)
    for (int i = 0; i < F; ++i) {
      const Eigen::Index cell = static_cast<Eigen::Index>(j) * F + i;
      pair[cell] = lambda_r[j] * lambda_f[i];
      double total = counts[cell];
      for (int k = 1; k < K; ++k) total += counts[k * cells + cell];
      const double share = pair[cell] / total;
      for (int k = 0; k < K; ++k) f[k] += share * counts[k * cells + cell];
    }
}

}  // namespace

const Eigen::VectorXd& Arbiter::selection_frequency(const Eigen::VectorXd& lambda_r, const Eigen::VectorXd& lambda_f) {
  const int K = params_.rl_modules;
  const auto into = K == 4 ? selection_frequency_into<4> : selection_frequency_into<0>;
  into(params_.reward_modules, params_.forward_modules, K, counts_.data(), lambda_r.data(), lambda_f.data(),
       pair_.data(), frequency_.data());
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
