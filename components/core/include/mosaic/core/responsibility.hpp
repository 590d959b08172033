// Responsibility signals shared by the three module banks (reward, forward, RL).
//
// Every bank in MOSAIC-MR selects its modules the same way: Bayes' rule over a
// Gaussian likelihood of each module's error, with a temporal-continuity prior
// built from the low-passed squared error, times any further prior a bank adds
// (spatial locality, Eqs 6/16; selection frequency, Eq 23):
//
//   reward  : Eqs 1, 2, 4, 5     (error r - r_hat_j)
//   forward : Eqs 11, 12, 14, 15 (error ||xdot - xdot_hat_i||)
//   RL      : Eqs 17, 19, 23, 24 (error delta_k, the TD error)
//
// All arithmetic is in log space and normalised with log-sum-exp: with
// sigma^2 = 0.15 and a low-passed error E of a few hundred the linear-space
// product exp(-E / 2 sigma^2) underflows to 0 for every module and a naive
// normalisation divides 0 by 0.
#pragma once

#include <Eigen/Dense>

namespace mosaic {

/// log of the 1-D Gaussian density N(e; 0, variance) given e^2 (Eqs 2, 12, 19).
double log_gaussian(double squared_error, double variance);

/// Normalises log weights into probabilities with log-sum-exp.
/// Returns log(sum_i exp(log_w_i)). Entries of -inf get probability 0; if every
/// entry is -inf (or NaN) the result is uniform and the return value is -inf.
double normalize_log_weights(const Eigen::Ref<const Eigen::VectorXd>& log_w,
                             Eigen::Ref<Eigen::VectorXd> probabilities);

/// Temporal continuity over one episode whose modules come in groups (one
/// group per regime, e.g. two forward modules per dynamics): the episode
/// keeps one group from its first step to its last, chosen uniformly a
/// priori, and within the group each step's module is drawn uniformly.
/// Given log p(observation_t | m) as `log_emission` (modules x steps; module
/// m belongs to group m / per_group), writes P(m at t | the whole episode)
/// into `posterior` and returns log p(episode):
///   q_g ∝ prod_t sum_{m in g} e_m(t) / per_group,
///   lambda_m(t) = q_g(m) e_m(t) / sum_{m' in g(m)} e_m'(t).
/// This is Eqs 4-5 / 14-15 at the level of groups with alpha = 1 over the
/// episode (E_g sums every step's error, so the group that explained the
/// whole episode keeps its weight), and Bayes' rule of Eq 1 / 11 inside the
/// group at each step. Throws std::invalid_argument when per_group does not
/// divide the modules or no module explains a step.
double episode_group_posterior(const Eigen::Ref<const Eigen::MatrixXd>& log_emission, int per_group,
                               Eigen::Ref<Eigen::MatrixXd> posterior);

struct ResponsibilityParams {
  /// sigma^2 of every module's error, in the error's units squared. > 0.
  double variance = 1.0;
  /// Temporal-continuity factor alpha in (0, 1), per second (Eqs 5, 15, 24).
  double alpha = 0.9;
  /// Observation and control step Delta t [s]. > 0.
  double dt = 0.05;
  /// How E_m(t) low-passes the squared error (Eqs 5, 15, 24). leaky_sum is
  /// the equations as written, E(t) = e(t)^2 + a E(t - dt); normalised is the
  /// text's "low-passed square error" read as a unit-gain filter,
  /// E(t) = (1 - a) e(t)^2 + a E(t - dt), whose E stays on the scale of one
  /// squared error instead of growing to 1 / (1 - a) of it.
  enum class LowPass { leaky_sum, normalised };
  LowPass low_pass = LowPass::leaky_sum;
  /// a = alpha^dt (alpha per second, as written) or, when true, a = alpha
  /// (alpha read as a per-step factor).
  bool alpha_per_step = false;
};

/// One bank's responsibility state: the low-passed squared errors E_m(t)
/// (Eq 5 / 15 / 24) and the last prior, likelihood and posterior.
///
/// Contract, per control step:
///   1. `prior(extra)` may be called any number of times; it is the prior for
///      the next observation: temporal continuity from E(t - dt) (Eq 4) times
///      exp(extra) (spatial, Eq 6; selection frequency, Eq 23), normalised.
///   2. `observe(squared_errors, extra)` applies Bayes' rule (Eq 1) with that
///      prior and the Gaussian likelihood (Eq 2), then advances E (Eq 5).
/// `reset()` starts a trial: the sum in Eq 5 runs from t = 0 of the trial.
class ResponsibilitySignal {
 public:
  ResponsibilitySignal() = default;
  ResponsibilitySignal(int n_modules, const ResponsibilityParams& params);

  int size() const { return static_cast<int>(E_.size()); }
  const ResponsibilityParams& params() const { return params_; }

  void reset();

  /// Normalised prior for the next observation (see contract). `extra_log_prior`
  /// may be empty (size 0) for no extra factor.
  const Eigen::VectorXd& prior(const Eigen::Ref<const Eigen::VectorXd>& extra_log_prior);

  /// Posterior responsibility lambda(t) (Eq 1 / 11 / 17); advances E (Eq 5).
  const Eigen::VectorXd& observe(const Eigen::Ref<const Eigen::VectorXd>& squared_errors,
                                 const Eigen::Ref<const Eigen::VectorXd>& extra_log_prior);

  const Eigen::VectorXd& responsibility() const { return posterior_; }
  const Eigen::VectorXd& last_prior() const { return prior_; }
  /// log p(error | m) of the last observation (Eq 2 / 12 / 19).
  const Eigen::VectorXd& log_likelihood() const { return log_likelihood_; }
  /// Low-passed squared error E_m(t) (Eq 5 / 15 / 24).
  const Eigen::VectorXd& low_passed_error() const { return E_; }
  /// Restores E_m(t) (a checkpoint of a bank whose temporal continuity
  /// carries over trials); the next prior() derives from it. Throws
  /// std::invalid_argument when the size differs or a value is not finite and >= 0.
  void set_low_passed_error(const Eigen::VectorXd& E);
  /// log sum_m P(m) p(e | m): the log evidence of the last observation.
  double log_evidence() const { return log_evidence_; }

 private:
  void log_prior_into(const Eigen::Ref<const Eigen::VectorXd>& extra, Eigen::VectorXd& out) const;

  ResponsibilityParams params_;
  double decay_ = 0.0;  // alpha^dt
  double log_norm_ = 0.0, half_inv_var_ = 0.0;  // log N(e; 0, var) = log_norm_ - half_inv_var_ e^2
  Eigen::VectorXd E_, prior_, log_likelihood_, posterior_, scratch_;
  double log_evidence_ = 0.0;
};

}  // namespace mosaic
