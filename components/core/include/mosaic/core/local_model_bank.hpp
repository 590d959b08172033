// A bank of local regression modules selected by responsibility: the machinery
// the reward bank (Section 2.1, Eqs 1-10) and the forward bank (Section 2.2,
// Eqs 11-16) have in common. Each module m predicts
//
//     y_hat_m = W_m z(x ⊖ o_m, u)                                (Eqs 3, 13)
//
// where o_m is the module's origin (its spatial centre x_m on the spatial
// coordinates, 0 elsewhere) and z is a polynomial feature vector. Modules are
// selected by ResponsibilitySignal with the spatial prior of Eq 6 / 16, and
// learned by responsibility-weighted least squares: batch EM (Eqs 7-9) or the
// on-line rule (Eq 10).
#pragma once

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "mosaic/core/responsibility.hpp"
#include "mosaic/core/spatial_prior.hpp"
#include "mosaic/core/state_space.hpp"

namespace mosaic {

/// z(d, u) = [1, d_s, (upper triangle of d_s d_s^T if degree 2), (u if action)],
/// where d_s are the coordinates `state_dims` of the deviation d = x ⊖ o_m.
struct PolynomialFeatures {
  std::vector<int> state_dims;
  int degree = 1;       // 1 or 2
  bool action = false;  // append the action linearly

  int size(int action_dim) const;
  /// Index in z of the first action entry (valid when action is true).
  int action_offset() const;
  void compute(const Eigen::Ref<const Eigen::VectorXd>& d, const Eigen::Ref<const Eigen::VectorXd>& u,
               Eigen::Ref<Eigen::VectorXd> z) const;
};

struct LocalModelBankParams {
  int modules = 4;
  ResponsibilityParams responsibility;
  /// Coordinates of the spatial prior (Eq 6); empty: no spatial prior.
  std::vector<int> spatial_dims;
  /// Floor on the spatial prior's variances, in the coordinates' units squared.
  double min_spatial_variance = 0.01;
  PolynomialFeatures features;
  /// Tikhonov term added to <z z^T> so a module with little data stays solvable.
  double ridge = 1e-6;
  /// eta of Eq 10 for learning during control; 0 freezes the modules.
  double online_learning_rate = 0.0;
  /// Batch fit that uses the data's episodes (fit_em, fit_episodes). 0:
  /// off, fit_em is the random-start EM of Eqs 7-9 with the causal prior of
  /// Eqs 4-6 alone. G >= 2: the modules form G groups of modules / G (one
  /// group per regime the episodes are drawn from); after that EM the
  /// episodes are split into G groups by their gain and EM continues with
  /// each episode tied to one group (episode_group_posterior).
  int episode_groups = 0;
};

/// Samples for batch learning: columns are time steps; trials are contiguous
/// runs starting at the indices in trial_start (ascending, first is 0).
struct TransitionData {
  Eigen::MatrixXd X;  // state x(t)            n x T
  Eigen::MatrixXd U;  // action u(t)           m x T
  Eigen::MatrixXd Y;  // regression target     q x T
  std::vector<int> trial_start;
  int size() const { return static_cast<int>(X.cols()); }
};

class LocalModelBank {
 public:
  /// Upper bound on the feature dimension p and the output dimension q.
  static constexpr int kMaxFeatures = 16;

  LocalModelBank() = default;
  LocalModelBank(StateSpace space, int output_dim, int action_dim, LocalModelBankParams params);

  int modules() const { return params_.modules; }
  int output_dim() const { return output_dim_; }
  const LocalModelBankParams& params() const { return params_; }
  const StateSpace& space() const { return space_; }

  /// Start of a trial: temporal continuity restarts (Eq 5 sums from t = 0).
  void reset() { signal_.reset(); }

  /// Predictions of every module at (x, u): column m is y_hat_m.
  void predict(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
               Eigen::Ref<Eigen::MatrixXd> Y) const;

  /// Prior for the next observation, at state x: temporal continuity (Eq 4)
  /// times spatial locality (Eq 6).
  const Eigen::VectorXd& prior(const Eigen::Ref<const Eigen::VectorXd>& x);

  /// Observes target y for (x, u): computes every module's prediction
  /// (returned in predictions()), the posterior responsibility (Eq 1), and,
  /// when online_learning_rate > 0, applies Eq 10.
  const Eigen::VectorXd& observe(const Eigen::Ref<const Eigen::VectorXd>& x,
                                 const Eigen::Ref<const Eigen::VectorXd>& u,
                                 const Eigen::Ref<const Eigen::VectorXd>& y);

  const Eigen::MatrixXd& predictions() const { return predictions_; }
  const ResponsibilitySignal& signal() const { return signal_; }
  /// sum_m lambda_m y_hat_m of the last observe (Eq 21 / 22).
  template <class Out>
  void mixed_prediction(Out& out) const {
    out.noalias() = predictions_ * signal_.responsibility();
  }
  Eigen::VectorXd mixed_prediction() const { return predictions_ * signal_.responsibility(); }

  /// Batch EM (Eqs 7-9) with `restarts` random starts; keeps the start with the
  /// highest log evidence. Returns that log evidence; lambda (modules x T) gets
  /// the final posterior responsibilities.
  /// EM stops early when an iteration improves the log evidence by less than
  /// `tolerance` times its magnitude.
  double fit_em(const TransitionData& data, int iterations, int restarts, std::mt19937_64& rng,
                Eigen::MatrixXd* lambda = nullptr, double tolerance = 1e-6);

  /// The episode-aware fit (episode_groups >= 2), run by fit_em after its
  /// random-start EM; public for tests. Each trial of `data` is an episode
  /// of one unknown regime (a dynamics or reward function that does not
  /// change within it), and `lambda` (modules x T) is the fitted bank's
  /// posterior.
  ///  1. Start: per episode e and output r, the gain g_er is the least-squares
  ///     slope of the residual y_r - sum_m lambda_m y_hat_m,r on the
  ///     responsibility-weighted state part of the prediction (W_m without
  ///     its constant and action columns, times z): how much stronger or
  ///     weaker the episode's state dependence is than the bank's average.
  ///     On the output whose gains vary most over episodes, 1-D k-means
  ///     (from the gains' quantiles) splits the episodes into G groups, in
  ///     ascending gain. Group g gets modules g P .. g P + P - 1 (P = M / G),
  ///     one per arc of the first spatial coordinate (periodic: P arcs
  ///     centred at 2 pi k / P; else P equal-count bins); samples start with
  ///     responsibility 1 for their module.
  ///  2. EM: the M-step of Eqs 7-9 plus each module's own prediction
  ///     variance sigma_m^2 = <||y - y_hat_m||^2>_m / <1>_m (the maximum of
  ///     Eq 2 / 12, which gives every module its own sigma), floored at 1e-3
  ///     of the configured variance; the E-step is episode_group_posterior
  ///     over each episode with p(x | m) p(y | m) per step: Eq 6 / 16's
  ///     Gaussian density times Eq 2 / 12's likelihood. Why this E-step: the
  ///     causal prior of Eqs 4-5 / 14-15 inside EM lets a module serve one
  ///     region under every regime (on the pendulum's episodes, random-start
  ///     EM splits the circle by angle in 10 of 10 seeds), and so does a
  ///     sticky Markov chain over modules (from these starts it separated
  ///     the dynamics in 7-9 of 10 seeds, and its evidence preferred the
  ///     angle split in some; README, Section 3.1). Tying the episode to a
  ///     group is Eq 15 with alpha = 1 over the episode, applied to the
  ///     group, which is what the episodes are (one dynamics each, Section
  ///     3.1 of the paper), and gives 10 of 10.
  /// Starts from the k-means and the quantile split of the gains (step 1);
  /// keeps the parameters of the best evidence; returns it and writes the
  /// final posterior into `lambda`. The on-line signal keeps the configured
  /// variance (the learned sigma_m are a property of this fit only).
  double fit_episodes(const TransitionData& data, int iterations, Eigen::MatrixXd& lambda, double tolerance = 1e-6);
  /// The groups of the last fit_episodes start, one per trial (ascending gain), and the gains used.
  const std::vector<int>& episode_group() const { return episode_group_; }
  const std::vector<double>& episode_gain() const { return episode_gain_; }
  /// sigma_m^2 of the last fit_episodes (empty before).
  const Eigen::VectorXd& fitted_variance() const { return fitted_variance_; }

  const Eigen::MatrixXd& weights(int m) const { return W_[m]; }
  const SpatialPrior& spatial(int m) const { return spatial_[m]; }
  /// Module origin o_m (full state): spatial centre on spatial coordinates, 0 elsewhere.
  Eigen::VectorXd origin(int m) const;
  void set_module(int m, const Eigen::VectorXd& centre, const Eigen::MatrixXd& covariance, const Eigen::MatrixXd& W);

  /// Module m's learned model as a whole, for saving and loading: the spatial
  /// prior (Eq 6 / 16), the weights (Eq 8) and Eq 10's running statistics
  /// <z z^T> (lower triangle current) and <y z^T>. The rest of the bank is
  /// per-run scratch (temporal continuity restarts every trial).
  struct ModuleState {
    Eigen::VectorXd centre;       // spatial coordinates (empty without a spatial prior)
    Eigen::MatrixXd covariance;   // spatial x spatial
    Eigen::MatrixXd W;            // q x p
    Eigen::MatrixXd Szz, Syz;     // p x p, q x p
  };
  ModuleState module_state(int m) const;
  /// Restores module m exactly (bit for bit: the prior's precision is
  /// derived from the covariance as fit() derives it). Throws
  /// std::invalid_argument naming the part whose shape does not fit the bank.
  void set_module_state(int m, const ModuleState& s);
  int feature_dim() const { return feature_dim_; }

 private:
  void features_at(int m, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                   Eigen::Ref<Eigen::VectorXd> z) const;
  /// features_at at every sample of data: column t of Z (p x T) is z at sample t.
  void features_of(int m, const TransitionData& data, Eigen::MatrixXd& Z) const;
  void spatial_log_prior(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd& out) const;
  double e_step(const TransitionData& data, Eigen::MatrixXd& lambda);
  /// sin_x, cos_x: sin and cos of data.X's spatial coordinates (rows in the
  /// order of spatial_dims), formed once per fit_em for the circular means.
  void m_step(const TransitionData& data, const Eigen::MatrixXd& lambda, const Eigen::MatrixXd& sin_x,
              const Eigen::MatrixXd& cos_x);
  /// Eq 10 and Eq 8 for target y, right after predict() at the same (x, u).
  void online_update(const Eigen::Ref<const Eigen::VectorXd>& y);
  /// The parameters a batch EM start ends with, for every module: spatial
  /// priors, W and the Eq 10 statistics. The EM keeps those of its best
  /// start (and the episode fit those of its first) and restores them.
  struct FittedModules {
    std::vector<SpatialPrior> spatial;
    std::vector<Eigen::MatrixXd> W, Szz, Syz;
  };
  /// into = the bank's parameters (in into's storage once it has the sizes).
  void keep_fitted(FittedModules& into) const;
  /// The bank's parameters = from; the stored features and spatial log
  /// priors (fit_Z_, fit_log_spatial_) belong to other priors from then on.
  void restore_fitted(const FittedModules& from);
  double episode_e_step(const TransitionData& data, const Eigen::VectorXd& variance, Eigen::MatrixXd& lambda);
  void fitted_variances(const TransitionData& data, const Eigen::MatrixXd& lambda, Eigen::VectorXd& variance);
  /// predict() at sample t of the data the last m_step fitted, from its stored features.
  void predict_stored(int t, Eigen::Ref<Eigen::MatrixXd> Y) const;
  /// Frees them (the end of a fit: a copied bank does not carry them).
  void drop_stored();
  bool stored_for(const TransitionData& data) const { return fit_data_ == &data && fit_data_size_ == data.size(); }

  StateSpace space_;
  int output_dim_ = 0, action_dim_ = 0, feature_dim_ = 0;
  LocalModelBankParams params_;
  // Which state coordinates the features read, fixed by the parameters
  // (every module's spatial prior covers params_.spatial_dims): for k < s,
  // coordinate dim[k], its deviation taken from entry prior_entry[k] of the
  // module's spatial centre (from 0 when -1), wrapped when periodic[k].
  struct FeatureLayout {
    int s = 0;
    int dim[kMaxFeatures] = {};
    int prior_entry[kMaxFeatures] = {};
    bool periodic[kMaxFeatures] = {};
  };
  FeatureLayout layout_;
  ResponsibilitySignal signal_;
  std::vector<SpatialPrior> spatial_;
  std::vector<Eigen::MatrixXd> W_;  // q x p each
  // Eq 10 running statistics, per module: <zz^T> (lower triangle kept current
  // on-line), <y z^T>.
  std::vector<Eigen::MatrixXd> Szz_, Syz_;
  // scratch
  Eigen::MatrixXd predictions_;
  mutable Eigen::MatrixXd Z_;  // features of every module at the last predict(), p x M
  Eigen::VectorXd sq_, log_spatial_;
  // Batch EM over fixed data: the features z of every module at every sample
  // (p x T per module) and the spatial log prior (Eq 6 / 16; M x T) for the
  // spatial priors the last m_step fitted. The E-step, the fitted variances
  // and the episode E-step that follow read them instead of computing the
  // same numbers again (features_at and log_density give the same bits every
  // time). fit_data_: the data they belong to; nullptr when spatial_ changed since.
  std::vector<Eigen::MatrixXd> fit_Z_;
  Eigen::MatrixXd fit_log_spatial_;
  const TransitionData* fit_data_ = nullptr;
  int fit_data_size_ = 0;
  std::vector<int> episode_group_;
  std::vector<double> episode_gain_;
  Eigen::VectorXd fitted_variance_;
};

}  // namespace mosaic
