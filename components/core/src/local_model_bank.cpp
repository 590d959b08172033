#include "mosaic/core/local_model_bank.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace mosaic {

namespace {

/// The responsibility-weighted sums of Eqs 8-9 over the samples:
/// S[i p + j] += (w z_i) z_j for i <= j (the lower triangle of the
/// column-major p x p Szz) and R(r, j) += z_j (w y_r) (the column-major
/// q x p Syz), each entry summed over t in
/// sample order, the operations of the rank-1 update and outer product of
/// Eigen that they replace. P and Q > 0 fix p and q at compile time for the
/// banks the tasks use (the pendulum's reward bank p = 3, q = 1, its forward
/// bank p = 4, q = 2), so the loops over them unroll; every entry still sees
/// the same multiplications and additions in the same order, so the sums are
/// the same bits as with P = Q = 0 (p and q at run time).
template <int P, int Q>
void accumulate_moments(int p_run, int q_run, int T, const double* __restrict w, const double* __restrict Z,
                        const double* __restrict Y, double* __restrict S, double* __restrict R) {
  const int p = P > 0 ? P : p_run, q = Q > 0 ? Q : q_run;
  for (int t = 0; t < T; ++t) {
    const double wt = w[t];
    if (wt < 1e-12) continue;
    const double* z = Z + static_cast<Eigen::Index>(t) * p;
    for (int i = 0; i < p; ++i) {
      const double wz = wt * z[i];
      for (int j = i; j < p; ++j) S[i * p + j] += wz * z[j];
    }
    const double* y = Y + static_cast<Eigen::Index>(t) * q;
    double wy[LocalModelBank::kMaxFeatures];
    for (int r = 0; r < q; ++r) wy[r] = wt * y[r];
    for (int j = 0; j < p; ++j)
      for (int r = 0; r < q; ++r) R[j * q + r] += z[j] * wy[r];
  }
}

/// f(P, Q) with P and Q as std::integral_constant: the pendulum's two bank
/// sizes (p, q) = (3, 1) and (4, 2) fixed at compile time, any other as 0, 0
/// (accumulate_moments, predict_modules, online_update_modules).
template <class F>
void with_bank_sizes(int p, int q, F&& f) {
  using std::integral_constant;
  if (p == 3 && q == 1)
    f(integral_constant<int, 3>{}, integral_constant<int, 1>{});
  else if (p == 4 && q == 2)
    f(integral_constant<int, 4>{}, integral_constant<int, 2>{});
  else
    f(integral_constant<int, 0>{}, integral_constant<int, 0>{});
}

/// Y(:, m) = W_m z_m for every module, each output summed over the features
/// in order from 0 and then added to 0 (as Eigen's column-major
/// matrix-vector product into a zeroed result: the same bits). z_of(m) points
/// at module m's p features. P, Q as in accumulate_moments.
template <int P, int Q, class FeaturesOf>
void predict_modules(int p_run, int q_run, int modules, const Eigen::MatrixXd* W, FeaturesOf&& z_of,
                     double* __restrict Y, Eigen::Index y_stride) {
  const int p = P > 0 ? P : p_run, q = Q > 0 ? Q : q_run;
  for (int m = 0; m < modules; ++m) {
    const double* __restrict Wm = W[m].data();
    const double* __restrict zm = z_of(m);
    for (int r = 0; r < q; ++r) {
      double c = 0.0;
      for (int j = 0; j < p; ++j) c += Wm[j * q + r] * zm[j];
      Y[m * y_stride + r] = c + 0.0;
    }
  }
}

/// The feature vectors of LocalModelBank::features_at and features_of, one
/// column of Z per sample: z = [1, d_k (k < s), d_i d_l (i <= l, degree 2),
/// u], d_k the deviation of state coordinate dim[k] from the module's spatial
/// centre entry prior_entry[k] (from 0 when it is -1), wrapped when
/// periodic[k]. S > 0 and DEG > 0 fix s and the degree at compile time
/// (the pendulum's reward bank s = 1, degree 2; its forward bank s = 2,
/// degree 1), so the loops over them unroll; each entry is the same
/// operation on the same numbers either way.
template <int S, int DEG>
void feature_columns(int s_run, int degree_run, int T, int n, int a_dim, int p, const int* dim, const int* prior_entry,
                     const bool* periodic, const double* centre, const double* __restrict X,
                     const double* __restrict U, double* __restrict Z) {
  const int s = S > 0 ? S : s_run, degree = DEG > 0 ? DEG : degree_run;
  for (int t = 0; t < T; ++t) {
    double* __restrict out = Z + static_cast<Eigen::Index>(t) * p;
    const double* x = X + static_cast<Eigen::Index>(t) * n;
    out[0] = 1.0;
    for (int k = 0; k < s; ++k) {
      const double v = prior_entry[k] >= 0 ? x[dim[k]] - centre[prior_entry[k]] : x[dim[k]];
      out[1 + k] = periodic[k] ? wrap_angle(v) : v;
    }
    int j = 1 + s;
    if (degree == 2)
      for (int i = 0; i < s; ++i)
        for (int l = i; l < s; ++l) out[j++] = out[1 + i] * out[1 + l];
    for (int a = 0; a < a_dim; ++a) out[j++] = U[static_cast<Eigen::Index>(t) * a_dim + a];
  }
}

/// feature_columns for s and the degree: fixed at compile time for the
/// pendulum's two banks, at run time for any other.
auto feature_columns_for(int s, int degree) {
  return s == 1 && degree == 2   ? feature_columns<1, 2>
         : s == 2 && degree == 1 ? feature_columns<2, 1>
                                 : feature_columns<0, 0>;
}

/// LocalModelBank::online_update for `modules` modules: Eq 10's running
/// sums Szz[m], Syz[m] (column-major p x p and q x p) with the
/// responsibilities lambda and the features Z (column-major p x modules:
/// module m's in column m), then Eq 8 re-solved into W[m] (q x p). P, Q as in
/// accumulate_moments: the same operations in the same order either way.
template <int P, int Q>
void online_update_modules(int p_run, int q_run, int modules, double eta, double ridge, const double* lambda,
                           const double* Z, const double* y, Eigen::MatrixXd* Szz, Eigen::MatrixXd* Syz,
                           Eigen::MatrixXd* Wout) {
  constexpr int kMaxFeatures = LocalModelBank::kMaxFeatures;
  const int p = P > 0 ? P : p_run, q = Q > 0 ? Q : q_run;
  for (int m = 0; m < modules; ++m) {
    const double* z = Z + static_cast<Eigen::Index>(m) * p;
    const double w = eta * lambda[m], keep = 1.0 - eta;
    double* __restrict S = Szz[m].data();
    for (int j = 0; j < p; ++j)
      for (int i = j; i < p; ++i)  // lower triangle: all the solve reads
        S[j * p + i] = keep * S[j * p + i] + w * z[i] * z[j];
    double* __restrict R = Syz[m].data();
    for (int j = 0; j < p; ++j)
      for (int r = 0; r < q; ++r) R[j * q + r] = keep * R[j * q + r] + w * y[r] * z[j];
  }
  // Eq 8 re-solved for every module, W (Szz + ridge I) = Syz, by a Cholesky
  // factorisation written out for the small p here (p <= kMaxFeatures;
  // Eigen's general dynamic-size LLT costs several times more at p = 3 or 4,
  // and this runs every control step), L y = Syz(r, :)^T, then L^T w = y;
  // four modules side by side (lane b is module m0 + b) so that their square
  // roots and divisions overlap instead of forming one long chain; unused
  // lanes work on a dummy identity system. The dummy is filled only when
  // some lane is unused (modules not a multiple of B), and only in the
  // p x p and q x p entries the solve reads: zeroing the whole of both arrays
  // (4 KB) on every call wrote 64 cache lines a step that a bank of four
  // modules never reads, evicting as many lines of the step's own data
  // (README "Speed and memory"). No used lane reads a dummy, so the numbers
  // are the same either way.
  constexpr int B = 4;
  double dummy_S[kMaxFeatures * kMaxFeatures], dummy_R[kMaxFeatures * kMaxFeatures],
      dummy_W[kMaxFeatures * kMaxFeatures];
  if (modules % B != 0) {
    std::fill_n(dummy_S, p * p, 0.0);
    for (int i = 0; i < p; ++i) dummy_S[i * p + i] = 1.0;
    std::fill_n(dummy_R, q * p, 0.0);
  }
  for (int m0 = 0; m0 < modules; m0 += B) {
    const double* S[B];
    const double* R[B];
    double* W[B];
    for (int b = 0; b < B; ++b) {
      const bool used = m0 + b < modules;
      S[b] = used ? Szz[m0 + b].data() : dummy_S;
      R[b] = used ? Syz[m0 + b].data() : dummy_R;
      W[b] = used ? Wout[m0 + b].data() : dummy_W;
    }
    double L[kMaxFeatures][kMaxFeatures][B], inv_diag[kMaxFeatures][B];
    for (int j = 0; j < p; ++j) {
      double d[B];
      for (int b = 0; b < B; ++b) d[b] = S[b][j * p + j] + ridge;
      for (int k = 0; k < j; ++k)
        for (int b = 0; b < B; ++b) d[b] -= L[j][k][b] * L[j][k][b];
      for (int b = 0; b < B; ++b) {
        L[j][j][b] = std::sqrt(std::max(d[b], 1e-300));
        inv_diag[j][b] = 1.0 / L[j][j][b];
      }
      for (int i = j + 1; i < p; ++i) {
        double sum[B];
        for (int b = 0; b < B; ++b) sum[b] = S[b][j * p + i];
        for (int k = 0; k < j; ++k)
          for (int b = 0; b < B; ++b) sum[b] -= L[i][k][b] * L[j][k][b];
        for (int b = 0; b < B; ++b) L[i][j][b] = sum[b] * inv_diag[j][b];
      }
    }
    double yv[kMaxFeatures][B], wv[kMaxFeatures][B];
    for (int r = 0; r < q; ++r) {
      // L y = Syz(r, :)^T, then L^T w = y.
      for (int i = 0; i < p; ++i) {
        double sum[B];
        for (int b = 0; b < B; ++b) sum[b] = R[b][i * q + r];
        for (int k = 0; k < i; ++k)
          for (int b = 0; b < B; ++b) sum[b] -= L[i][k][b] * yv[k][b];
        for (int b = 0; b < B; ++b) yv[i][b] = sum[b] * inv_diag[i][b];
      }
      for (int i = p - 1; i >= 0; --i) {
        double sum[B];
        for (int b = 0; b < B; ++b) sum[b] = yv[i][b];
        for (int k = i + 1; k < p; ++k)
          for (int b = 0; b < B; ++b) sum[b] -= L[k][i][b] * wv[k][b];
        for (int b = 0; b < B; ++b) wv[i][b] = sum[b] * inv_diag[i][b];
      }
      for (int i = 0; i < p; ++i)
        for (int b = 0; b < B; ++b) W[b][i * q + r] = wv[i][b];
    }
  }
}

}  // namespace

int PolynomialFeatures::size(int action_dim) const {
  const int s = static_cast<int>(state_dims.size());
  int n = 1 + s;
  if (degree == 2) n += s * (s + 1) / 2;
  if (action) n += action_dim;
  return n;
}

int PolynomialFeatures::action_offset() const { return size(0); }

void PolynomialFeatures::compute(const Eigen::Ref<const Eigen::VectorXd>& d,
                                 const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> z) const {
  int k = 0;
  z[k++] = 1.0;
  const int s = static_cast<int>(state_dims.size());
  for (int i = 0; i < s; ++i) z[k++] = d[state_dims[i]];
  if (degree == 2)
    for (int i = 0; i < s; ++i)
      for (int j = i; j < s; ++j) z[k++] = d[state_dims[i]] * d[state_dims[j]];
  if (action)
    for (Eigen::Index a = 0; a < u.size(); ++a) z[k++] = u[a];
}

LocalModelBank::LocalModelBank(StateSpace space, int output_dim, int action_dim, LocalModelBankParams params)
    : space_(std::move(space)), output_dim_(output_dim), action_dim_(action_dim), params_(std::move(params)) {
  if (params_.modules < 1) throw std::invalid_argument("a module bank needs at least one module");
  if (params_.episode_groups < 0 || params_.episode_groups == 1)
    throw std::invalid_argument("episode_groups must be 0 (off) or at least 2");
  if (params_.episode_groups >= 2) {
    if (params_.modules % params_.episode_groups != 0)
      throw std::invalid_argument("episode_groups must divide the number of modules");
    if (params_.modules > params_.episode_groups && params_.spatial_dims.empty())
      throw std::invalid_argument("episode_groups: more than one module per group needs a spatial prior to split them");
  }
  feature_dim_ = params_.features.size(action_dim_);
  if (feature_dim_ > kMaxFeatures || output_dim_ > kMaxFeatures)
    throw std::invalid_argument("a local model may have at most " + std::to_string(kMaxFeatures) + " features and outputs");
  signal_ = ResponsibilitySignal(params_.modules, params_.responsibility);
  layout_.s = static_cast<int>(params_.features.state_dims.size());
  for (int k = 0; k < layout_.s; ++k) {
    const int dim = params_.features.state_dims[k];
    if (dim < 0 || dim >= space_.dim())
      throw std::invalid_argument("the features read state coordinate " + std::to_string(dim) + " of a " +
                                  std::to_string(space_.dim()) + "-dimensional state");
    layout_.dim[k] = dim;
    layout_.prior_entry[k] = -1;  // the last entry wins, as when the deviation is written coordinate by coordinate
    for (size_t i = 0; i < params_.spatial_dims.size(); ++i)
      if (params_.spatial_dims[i] == dim) layout_.prior_entry[k] = static_cast<int>(i);
    layout_.periodic[k] = space_.periodic[dim];
  }
  for (int m = 0; m < params_.modules; ++m) {
    spatial_.emplace_back(space_, params_.spatial_dims);
    W_.push_back(Eigen::MatrixXd::Zero(output_dim_, feature_dim_));
    Szz_.push_back(Eigen::MatrixXd::Identity(feature_dim_, feature_dim_) * params_.ridge);
    Syz_.push_back(Eigen::MatrixXd::Zero(output_dim_, feature_dim_));
  }
  predictions_.resize(output_dim_, params_.modules);
  Z_.resize(feature_dim_, params_.modules);
  sq_.resize(params_.modules);
  log_spatial_.resize(params_.spatial_dims.empty() ? 0 : params_.modules);
}

Eigen::VectorXd LocalModelBank::origin(int m) const {
  Eigen::VectorXd o = Eigen::VectorXd::Zero(space_.dim());
  const auto& dims = spatial_[m].dims();
  for (size_t i = 0; i < dims.size(); ++i) o[dims[i]] = spatial_[m].centre()[static_cast<Eigen::Index>(i)];
  return o;
}

void LocalModelBank::set_module(int m, const Eigen::VectorXd& centre, const Eigen::MatrixXd& covariance,
                                const Eigen::MatrixXd& W) {
  if (!params_.spatial_dims.empty()) spatial_[m].set(centre, covariance);
  fit_data_ = nullptr;
  W_[m] = W;
}

void LocalModelBank::features_at(int m, const Eigen::Ref<const Eigen::VectorXd>& x,
                                 const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> z) const {
  // feature_columns at one sample. Only the coordinates z reads
  // (features.state_dims) are formed; the values are those of
  // PolynomialFeatures::compute on the full deviation, bit for bit.
  const PolynomialFeatures& f = params_.features;
  const FeatureLayout& l = layout_;
  const int a_dim = f.action ? static_cast<int>(u.size()) : 0;
  feature_columns_for(l.s, f.degree)(l.s, f.degree, 1, static_cast<int>(x.size()), a_dim, feature_dim_, l.dim,
                                     l.prior_entry, l.periodic, spatial_[m].centre().data(), x.data(), u.data(),
                                     z.data());
}

void LocalModelBank::features_of(int m, const TransitionData& data, Eigen::MatrixXd& Z) const {
  // feature_columns at every sample.
  const PolynomialFeatures& f = params_.features;
  const FeatureLayout& l = layout_;
  const int T = data.size(), n = static_cast<int>(data.X.rows());
  const int a_dim = f.action ? static_cast<int>(data.U.rows()) : 0;
  Z.resize(feature_dim_, T);
  feature_columns_for(l.s, f.degree)(l.s, f.degree, T, n, a_dim, feature_dim_, l.dim, l.prior_entry, l.periodic,
                                     spatial_[m].centre().data(), data.X.data(), data.U.data(), Z.data());
}

void LocalModelBank::predict(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                             Eigen::Ref<Eigen::MatrixXd> Y) const {
  // Every module's features into its column of Z_, then Y_m = W_m z_m.
  const int p = feature_dim_, q = output_dim_, M = modules();
  for (int m = 0; m < M; ++m) features_at(m, x, u, Z_.col(m));
  with_bank_sizes(p, q, [&](auto P, auto Q) {
    predict_modules<decltype(P)::value, decltype(Q)::value>(
        p, q, M, W_.data(), [&](int m) { return Z_.col(m).data(); }, Y.data(), Y.outerStride());
  });
}

void LocalModelBank::drop_stored() {
  fit_data_ = nullptr;
  fit_Z_.clear();
  fit_Z_.shrink_to_fit();
  fit_log_spatial_.resize(0, 0);
}

void LocalModelBank::predict_stored(int t, Eigen::Ref<Eigen::MatrixXd> Y) const {
  // The products of predict(), in its order, on the stored features.
  const int p = feature_dim_, q = output_dim_, M = modules();
  with_bank_sizes(p, q, [&](auto P, auto Q) {
    predict_modules<decltype(P)::value, decltype(Q)::value>(
        p, q, M, W_.data(), [&](int m) { return fit_Z_[m].data() + static_cast<Eigen::Index>(t) * p; }, Y.data(),
        Y.outerStride());
  });
}

void LocalModelBank::spatial_log_prior(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd& out) const {
  if (params_.spatial_dims.empty()) return;
  for (int m = 0; m < modules(); ++m) out[m] = spatial_[m].log_density(x);
}

const Eigen::VectorXd& LocalModelBank::prior(const Eigen::Ref<const Eigen::VectorXd>& x) {
  spatial_log_prior(x, log_spatial_);
  return signal_.prior(log_spatial_);
}

const Eigen::VectorXd& LocalModelBank::observe(const Eigen::Ref<const Eigen::VectorXd>& x,
                                               const Eigen::Ref<const Eigen::VectorXd>& u,
                                               const Eigen::Ref<const Eigen::VectorXd>& y) {
  predict(x, u, predictions_);
  for (int m = 0; m < modules(); ++m) sq_[m] = (predictions_.col(m) - y).squaredNorm();
  spatial_log_prior(x, log_spatial_);
  signal_.observe(sq_, log_spatial_);
  if (params_.online_learning_rate > 0.0) online_update(y);
  return signal_.responsibility();
}

void LocalModelBank::online_update(const Eigen::Ref<const Eigen::VectorXd>& y) {
  // Eq 10: <.>(t) = (1 - eta) <.>(t - dt) + eta . lambda(t), then Eq 8 re-solved.
  // The statistics are kept about each module's current origin; the spatial
  // prior's centre is not moved on-line (it is fixed by the batch fit).
  // Called right after predict(x, u): Z_ holds every module's features.
  const int p = feature_dim_, q = output_dim_;
  with_bank_sizes(p, q, [&](auto P, auto Q) {
    online_update_modules<decltype(P)::value, decltype(Q)::value>(
        p, q, modules(), params_.online_learning_rate, params_.ridge, signal_.responsibility().data(), Z_.data(),
        y.data(), Szz_.data(), Syz_.data(), W_.data());
  });
}

double LocalModelBank::e_step(const TransitionData& data, Eigen::MatrixXd& lambda) {
  double evidence = 0.0;
  size_t next_trial = 0;
  const bool stored = stored_for(data);
  for (int t = 0; t < data.size(); ++t) {
    if (next_trial < data.trial_start.size() && data.trial_start[next_trial] == t) {
      signal_.reset();
      ++next_trial;
    }
    if (stored) {  // observe() without on-line learning, on the stored features and spatial prior
      predict_stored(t, predictions_);
      const auto y = data.Y.col(t);
      for (int m = 0; m < modules(); ++m) sq_[m] = (predictions_.col(m) - y).squaredNorm();
      if (!params_.spatial_dims.empty()) log_spatial_ = fit_log_spatial_.col(t);
      lambda.col(t) = signal_.observe(sq_, log_spatial_);
      evidence += signal_.log_evidence();
      continue;
    }
    const double eta = params_.online_learning_rate;
    params_.online_learning_rate = 0.0;  // batch E-step never learns
    lambda.col(t) = observe(data.X.col(t), data.U.col(t), data.Y.col(t));
    params_.online_learning_rate = eta;
    evidence += signal_.log_evidence();
  }
  signal_.reset();
  return evidence;
}

void LocalModelBank::m_step(const TransitionData& data, const Eigen::MatrixXd& lambda, const Eigen::MatrixXd& sin_x,
                            const Eigen::MatrixXd& cos_x) {
  const int p = feature_dim_, q = output_dim_;
  const bool spatial = !params_.spatial_dims.empty();
  fit_Z_.resize(modules());
  fit_log_spatial_.resize(spatial ? modules() : 0, data.size());
  for (int m = 0; m < modules(); ++m) {
    const Eigen::VectorXd w = lambda.row(m).transpose();
    if (spatial) spatial_[m].fit(data.X, w, params_.min_spatial_variance, sin_x, cos_x);  // Eq 7
    // Every sample's features and spatial log prior under the new prior, kept for the next E-step.
    Eigen::MatrixXd& Z = fit_Z_[m];
    features_of(m, data, Z);
    if (spatial) spatial_[m].log_density_of(data.X, fit_log_spatial_.data() + m, fit_log_spatial_.rows());
    // Eqs 8-9: W = <y z^T> <z z^T>^-1 with responsibility-weighted sums
    // (accumulate_moments: in the order of the Eigen products they replace).
    Eigen::MatrixXd Szz = params_.ridge * Eigen::MatrixXd::Identity(feature_dim_, feature_dim_);
    Eigen::MatrixXd Syz = Eigen::MatrixXd::Zero(output_dim_, feature_dim_);
    with_bank_sizes(p, q, [&](auto P, auto Q) {
      accumulate_moments<decltype(P)::value, decltype(Q)::value>(p, q, data.size(), w.data(), Z.data(), data.Y.data(),
                                                                 Szz.data(), Syz.data());
    });
    Szz.triangularView<Eigen::Upper>() = Szz.transpose();
    W_[m] = Szz.ldlt().solve(Syz.transpose()).transpose();
    // Seed the on-line statistics (Eq 10) with the batch means.
    const double total = std::max(w.sum(), 1e-12);
    Szz_[m] = Szz / total;
    Syz_[m] = Syz / total;
  }
  fit_data_ = &data;
  fit_data_size_ = data.size();
}

void LocalModelBank::keep_fitted(FittedModules& into) const {
  into.spatial = spatial_;
  into.W = W_;
  into.Szz = Szz_;
  into.Syz = Syz_;
}

void LocalModelBank::restore_fitted(const FittedModules& from) {
  spatial_ = from.spatial;
  fit_data_ = nullptr;
  W_ = from.W;
  Szz_ = from.Szz;
  Syz_ = from.Syz;
}

double LocalModelBank::fit_em(const TransitionData& data, int iterations, int restarts, std::mt19937_64& rng,
                              Eigen::MatrixXd* lambda_out, double tolerance) {
  if (data.size() == 0) throw std::invalid_argument("EM needs data");
  fit_data_ = nullptr;
  const int M = modules();
  Eigen::MatrixXd lambda(M, data.size());
  double best = -std::numeric_limits<double>::infinity();
  FittedModules best_fit;
  keep_fitted(best_fit);
  std::gamma_distribution<double> gamma(1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, data.size() - 1);
  const int n_spatial = static_cast<int>(params_.spatial_dims.size());
  Eigen::MatrixXd sin_x(n_spatial, data.size()), cos_x(n_spatial, data.size());
  for (int i = 0; i < n_spatial; ++i)
    if (space_.periodic[params_.spatial_dims[i]]) {
      sin_x.row(i) = data.X.row(params_.spatial_dims[i]).array().sin();
      cos_x.row(i) = data.X.row(params_.spatial_dims[i]).array().cos();
    }
  // The responsibilities of the best E-step: the final E-step on the kept
  // parameters would compute exactly these (every E-step starts from a reset
  // signal), so they are kept instead of recomputed.
  Eigen::MatrixXd best_lambda;
  const bool episodic = params_.episode_groups >= 2;
  const bool keep_lambda = lambda_out != nullptr || episodic;
  for (int r = 0; r < std::max(1, restarts); ++r) {
    // Start: each trial gets random module weights (Dirichlet(1)), each module
    // a random data point as its centre; responsibilities are their product
    // with a broad spatial kernel. The first M-step turns that into modules.
    std::vector<Eigen::VectorXd> centres;
    for (int m = 0; m < M; ++m) centres.push_back(data.X.col(pick(rng)));
    size_t trial = 0;
    Eigen::VectorXd trial_w(M);
    for (int t = 0; t < data.size(); ++t) {
      if (trial < data.trial_start.size() && data.trial_start[trial] == t) {
        for (int m = 0; m < M; ++m) trial_w[m] = gamma(rng);
        ++trial;
      }
      for (int m = 0; m < M; ++m) {
        double q = 0.0;
        for (int dim : params_.spatial_dims) {
          const double diff = data.X(dim, t) - centres[m][dim];
          const double dd = space_.periodic[dim] ? wrap_angle(diff) : diff;
          q += dd * dd;
        }
        lambda(m, t) = trial_w[m] * std::exp(-0.5 * q);
      }
      lambda.col(t) /= std::max(lambda.col(t).sum(), 1e-300);
    }
    m_step(data, lambda, sin_x, cos_x);
    // With the temporal-continuity prior the iteration is not a true EM and
    // the evidence need not rise monotonically: keep the best parameters seen.
    double evidence = -std::numeric_limits<double>::infinity();
    for (int it = 0; it <= iterations; ++it) {
      const double previous = evidence;
      evidence = e_step(data, lambda);
      if (evidence > best) {
        best = evidence;
        keep_fitted(best_fit);
        if (keep_lambda) best_lambda = lambda;
      }
      if (it == iterations || std::abs(evidence - previous) < tolerance * std::abs(evidence)) break;
      m_step(data, lambda, sin_x, cos_x);
    }
  }
  restore_fitted(best_fit);
  if (episodic) {
    if (best_lambda.cols() != data.size()) {
      best_lambda.resize(M, data.size());
      e_step(data, best_lambda);
    }
    best = fit_episodes(data, iterations, best_lambda, tolerance);
    if (lambda_out) *lambda_out = std::move(best_lambda);
    return best;
  }
  drop_stored();
  if (lambda_out) {
    if (best_lambda.cols() == data.size() && !data.trial_start.empty() && data.trial_start.front() == 0) {
      *lambda_out = std::move(best_lambda);
      // Leave predictions() and the features as that E-step would: at the last sample.
      const int last = data.size() - 1;
      predict(data.X.col(last), data.U.col(last), predictions_);
    } else {  // no E-step beat -inf
      lambda_out->resize(M, data.size());
      e_step(data, *lambda_out);
    }
  }
  return best;
}

namespace {

/// Episodes [begin, end) of a data set: its trials (one episode when none are marked).
std::vector<std::pair<int, int>> episodes_of(const TransitionData& data) {
  std::vector<std::pair<int, int>> out;
  const auto& s = data.trial_start;
  if (s.empty()) {
    out.emplace_back(0, data.size());
    return out;
  }
  for (size_t k = 0; k < s.size(); ++k) {
    const int end = k + 1 < s.size() ? s[k + 1] : data.size();
    if (end > s[k]) out.emplace_back(s[k], end);
  }
  return out;
}

/// A label in [0, groups) per value, labels in ascending order of value:
/// lloyd, 1-D k-means (Lloyd's iterations from the values' quantiles); else
/// the nearest of the quantiles (groups + 1/2) / G (for G = 2: split halfway
/// between the quartiles, close to the median).
std::vector<int> split_by_value(const std::vector<double>& v, int groups, bool lloyd) {
  std::vector<double> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  std::vector<double> centre(groups);
  for (int g = 0; g < groups; ++g)
    centre[g] = sorted[std::min(sorted.size() - 1, static_cast<size_t>((g + 0.5) / groups * sorted.size()))];
  std::vector<int> label(v.size(), -1);
  for (int it = 0; it < (lloyd ? 100 : 1); ++it) {
    bool changed = false;
    for (size_t e = 0; e < v.size(); ++e) {
      int best = 0;
      for (int g = 1; g < groups; ++g)
        if (std::abs(v[e] - centre[g]) < std::abs(v[e] - centre[best])) best = g;
      if (best != label[e]) changed = true;
      label[e] = best;
    }
    if (!changed || !lloyd) break;
    std::vector<double> sum(groups, 0.0);
    std::vector<int> count(groups, 0);
    for (size_t e = 0; e < v.size(); ++e) {
      sum[label[e]] += v[e];
      ++count[label[e]];
    }
    for (int g = 0; g < groups; ++g)
      if (count[g] > 0) centre[g] = sum[g] / count[g];  // an empty group keeps its centre
  }
  return label;  // 1-D Lloyd keeps the centres' order, so label order = centre order
}

}  // namespace

void LocalModelBank::fitted_variances(const TransitionData& data, const Eigen::MatrixXd& lambda,
                                      Eigen::VectorXd& variance) {
  // The maximum over sigma_m^2 of sum_t lambda_m(t) log N(e_m(t); sigma_m^2) (Eq 2 / 12).
  const int M = modules();
  Eigen::VectorXd num = Eigen::VectorXd::Zero(M), den = Eigen::VectorXd::Zero(M);
  Eigen::MatrixXd Y(output_dim_, M);
  const bool stored = stored_for(data);
  for (int t = 0; t < data.size(); ++t) {
    if (stored)
      predict_stored(t, Y);
    else
      predict(data.X.col(t), data.U.col(t), Y);
    for (int m = 0; m < M; ++m) {
      num[m] += lambda(m, t) * (Y.col(m) - data.Y.col(t)).squaredNorm();
      den[m] += lambda(m, t);
    }
  }
  const double configured = params_.responsibility.variance, floor = 1e-3 * configured;
  variance.resize(M);
  for (int m = 0; m < M; ++m) variance[m] = den[m] > 1e-9 ? std::max(num[m] / den[m], floor) : configured;
}

double LocalModelBank::episode_e_step(const TransitionData& data, const Eigen::VectorXd& variance,
                                      Eigen::MatrixXd& lambda) {
  const int M = modules();
  Eigen::MatrixXd Y(output_dim_, M), log_emission;
  double evidence = 0.0;
  const bool stored = stored_for(data);
  for (const auto& [begin, end] : episodes_of(data)) {
    log_emission.resize(M, end - begin);
    for (int t = begin; t < end; ++t) {
      if (stored) {
        predict_stored(t, Y);
        if (log_spatial_.size()) log_spatial_ = fit_log_spatial_.col(t);
      } else {
        predict(data.X.col(t), data.U.col(t), Y);
        spatial_log_prior(data.X.col(t), log_spatial_);
      }
      for (int m = 0; m < M; ++m)
        log_emission(m, t - begin) = log_gaussian((Y.col(m) - data.Y.col(t)).squaredNorm(), variance[m]) +
                                     (log_spatial_.size() ? log_spatial_[m] : 0.0);  // Eq 12 x Eq 16
    }
    evidence += episode_group_posterior(log_emission, M / params_.episode_groups, lambda.middleCols(begin, end - begin));
  }
  return evidence;
}

double LocalModelBank::fit_episodes(const TransitionData& data, int iterations, Eigen::MatrixXd& lambda,
                                    double tolerance) {
  const int M = modules(), G = std::max(2, params_.episode_groups), P = M / G;
  if (M % G != 0) throw std::invalid_argument("episode_groups must divide the number of modules");
  if (lambda.rows() != M || lambda.cols() != data.size())
    throw std::invalid_argument("fit_episodes: lambda must be modules x samples");
  const auto episodes = episodes_of(data);
  const int q = output_dim_, off = params_.features.action_offset();
  // 1. Each episode's gain per output: residual on the state part of the mixed prediction.
  Eigen::MatrixXd gain(q, static_cast<Eigen::Index>(episodes.size()));
  {
    Eigen::VectorXd state_part(q), residual(q), num(q), den(q);
    for (size_t e = 0; e < episodes.size(); ++e) {
      num.setZero();
      den.setZero();
      for (int t = episodes[e].first; t < episodes[e].second; ++t) {
        predict(data.X.col(t), data.U.col(t), predictions_);  // leaves each module's z in Z_
        state_part.setZero();
        residual = data.Y.col(t) - predictions_ * lambda.col(t);
        for (int m = 0; m < M; ++m)
          for (int r = 0; r < q; ++r) {
            double s = 0.0;
            for (int j = 1; j < off; ++j) s += W_[m](r, j) * Z_(j, m);
            state_part[r] += lambda(m, t) * s;
          }
        num.array() += residual.array() * state_part.array();
        den.array() += state_part.array().square();
      }
      for (int r = 0; r < q; ++r) gain(r, static_cast<Eigen::Index>(e)) = den[r] > 1e-12 ? num[r] / den[r] : 0.0;
    }
  }
  int output = 0;
  double widest = -1.0;
  for (int r = 0; r < q; ++r) {
    const double mean = gain.row(r).mean(), var = (gain.row(r).array() - mean).square().mean();
    if (var > widest) {
      widest = var;
      output = r;
    }
  }
  episode_gain_.resize(episodes.size());
  for (size_t e = 0; e < episodes.size(); ++e) episode_gain_[e] = gain(output, static_cast<Eigen::Index>(e));
  // Two starts from the same gains, k-means and the quantile split: the one
  // with the higher evidence is kept (EM from a start with many episodes in
  // the wrong group can end with two modules that split one region by angle).
  FittedModules first_fit, best_fit;
  keep_fitted(first_fit);
  keep_fitted(best_fit);
  double best = -std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_variance;
  Eigen::MatrixXd best_lambda = lambda;
  std::vector<int> best_group;
  std::vector<int> previous_split;
  for (const bool lloyd : {true, false}) {
    const std::vector<int> split = split_by_value(episode_gain_, G, lloyd);
    if (split == previous_split) continue;
    previous_split = split;
    restore_fitted(first_fit);
    // Group g starts modules g P + k, k the arc (or bin) of the first spatial coordinate.
    const int dim = params_.spatial_dims.empty() ? -1 : params_.spatial_dims.front();
    const bool periodic = dim >= 0 && space_.periodic[dim];
    lambda.setZero();
    for (int g = 0; g < G; ++g) {
      std::vector<int> samples;
      for (size_t e = 0; e < episodes.size(); ++e)
        if (split[e] == g)
          for (int t = episodes[e].first; t < episodes[e].second; ++t) samples.push_back(t);
      std::vector<double> bounds;  // non-periodic: the P - 1 inner quantiles of the group's values
      if (dim >= 0 && !periodic && P > 1) {
        std::vector<double> v;
        for (int t : samples) v.push_back(data.X(dim, t));
        std::sort(v.begin(), v.end());
        for (int k = 1; k < P && !v.empty(); ++k) bounds.push_back(v[std::min(v.size() - 1, k * v.size() / P)]);
      }
      for (int t : samples) {
        int k = 0;
        if (P > 1 && periodic) {
          const double width = 2.0 * std::numbers::pi / P;
          double a = data.X(dim, t) + 0.5 * width;
          a -= 2.0 * std::numbers::pi * std::floor(a / (2.0 * std::numbers::pi));
          k = std::min(P - 1, static_cast<int>(a / width));
        } else if (P > 1) {
          while (k < P - 1 && data.X(dim, t) >= bounds[k]) ++k;
        }
        lambda(g * P + k, t) = 1.0;
      }
    }
    // 2. EM with the episodes' Markov chain as the temporal prior.
    const int n_spatial = static_cast<int>(params_.spatial_dims.size());
    Eigen::MatrixXd sin_x(n_spatial, data.size()), cos_x(n_spatial, data.size());
    for (int i = 0; i < n_spatial; ++i)
      if (space_.periodic[params_.spatial_dims[i]]) {
        sin_x.row(i) = data.X.row(params_.spatial_dims[i]).array().sin();
        cos_x.row(i) = data.X.row(params_.spatial_dims[i]).array().cos();
      }
    m_step(data, lambda, sin_x, cos_x);
    Eigen::VectorXd variance;
    fitted_variances(data, lambda, variance);
    double evidence = -std::numeric_limits<double>::infinity();
    for (int it = 0; it <= iterations; ++it) {
      const double previous = evidence;
      evidence = episode_e_step(data, variance, lambda);
      if (evidence > best) {
        best = evidence;
        keep_fitted(best_fit);
        best_variance = variance;
        best_lambda = lambda;
        best_group = split;
      }
      if (it == iterations || std::abs(evidence - previous) < tolerance * std::abs(evidence)) break;
      m_step(data, lambda, sin_x, cos_x);
      fitted_variances(data, lambda, variance);
    }
  }
  episode_group_ = best_group;
  restore_fitted(best_fit);
  fitted_variance_ = best_variance;
  drop_stored();
  lambda = std::move(best_lambda);
  const int last = data.size() - 1;
  predict(data.X.col(last), data.U.col(last), predictions_);
  return best;
}

}  // namespace mosaic
