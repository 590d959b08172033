#include "mosaic/core/rl_module_bank.hpp"

#include <algorithm>
#include <stdexcept>

namespace mosaic {

namespace {

/// W [c, c'] in one pass over W (column-major): wc = W c, wdc = W c'.
/// Hand-written because Eigen routes a 15 x 15 by 15 x 2 product through its
/// general GEMM kernel, whose packing costs more than the arithmetic here.
/// The loops over W are element by element (each entry of W, W c and W c'
/// sees the same multiplications and additions in the same order at any
/// vector width), so they are also compiled for AVX2, chosen at load time
/// where the CPU has it; without FMA, which would round differently.
[[gnu::target_clones("avx2", "default")]] void times_basis_kernel(const double* __restrict W, Eigen::Index rows,
                                                                  Eigen::Index cols, const double* __restrict c,
                                                                  const double* __restrict dc, double* __restrict pc,
                                                                  double* __restrict pd) {
  for (Eigen::Index i = 0; i < rows; ++i) pc[i] = pd[i] = 0.0;
  for (Eigen::Index j = 0; j < cols; ++j) {
    const double* __restrict col = W + j * rows;
    const double cj = c[j], dcj = dc[j];
    for (Eigen::Index i = 0; i < rows; ++i) {
      pc[i] += col[i] * cj;
      pd[i] += col[i] * dcj;
    }
  }
}

/// W -= left c^T + right c'^T, one pass over W (column-major, rows x cols).
[[gnu::target_clones("avx2", "default")]] void rank2_update_kernel(double* __restrict W, Eigen::Index rows,
                                                                   Eigen::Index cols, const double* __restrict left,
                                                                   const double* __restrict right,
                                                                   const double* __restrict c,
                                                                   const double* __restrict dc) {
  for (Eigen::Index j = 0; j < cols; ++j) {
    double* __restrict col = W + j * rows;
    const double cj = c[j], dcj = dc[j];
    for (Eigen::Index i = 0; i < rows; ++i) col[i] -= left[i] * cj + right[i] * dcj;
  }
}

/// The two kernels above in one pass: W -= left u^T + right u'^T (the
/// deferred Eq 27 update of the last learn()), then pc = W c, pd = W c' with
/// the updated W. Each entry of W, W c and W c' sees the operations of
/// rank2_update_kernel followed by times_basis_kernel in the same order, so
/// the values are the same bits; W is read and written once instead of twice.
[[gnu::target_clones("avx2", "default")]] void update_times_basis_kernel(
    double* __restrict W, Eigen::Index rows, Eigen::Index cols, const double* __restrict left,
    const double* __restrict right, const double* __restrict u, const double* __restrict du,
    const double* __restrict c, const double* __restrict dc, double* __restrict pc, double* __restrict pd) {
  for (Eigen::Index i = 0; i < rows; ++i) pc[i] = pd[i] = 0.0;
  for (Eigen::Index j = 0; j < cols; ++j) {
    double* __restrict col = W + j * rows;
    const double uj = u[j], duj = du[j], cj = c[j], dcj = dc[j];
    for (Eigen::Index i = 0; i < rows; ++i) {
      const double w = col[i] - (left[i] * uj + right[i] * duj);
      col[i] = w;
      pc[i] += w * cj;
      pd[i] += w * dcj;
    }
  }
}

void times_basis(const Eigen::MatrixXd& W, const NGNetBasis& b, Eigen::VectorXd& wc, Eigen::VectorXd& wdc) {
  wc.resize(W.rows());
  wdc.resize(W.rows());
  times_basis_kernel(W.data(), W.rows(), W.cols(), b.c.data(), b.dc.data(), wc.data(), wdc.data());
}

}  // namespace

RLModuleBank::RLModuleBank(const RLModuleBankParams& p, std::mt19937_64& rng) : params_(p), net_(p.grid) {
  if (p.modules < 1) throw std::invalid_argument("the RL bank needs at least one module");
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int k = 0; k < p.modules; ++k) {
    Eigen::MatrixXd W(net_.rows(), net_.cols());
    for (Eigen::Index i = 0; i < W.size(); ++i) W.data()[i] = p.initial_weight_std > 0 ? p.initial_weight_std * n01(rng) : 0.0;
    W_.push_back(W);
  }
  pending_.assign(p.modules, false);
  pending_left_.resize(p.modules);
  pending_right_.resize(p.modules);
  delta_ = Eigen::VectorXd::Zero(p.modules);
  actions_.resize(1, p.modules);
}

const NGNetBasis& RLModuleBank::basis_at(const Eigen::Vector2d& x) {
  for (int i = 0; i < 2; ++i)
    if (cache_valid_[i] && cache_x_[i] == x) return cache_[i];
  const int slot = cache_next_;
  cache_next_ ^= 1;
  net_.evaluate(x, cache_[slot]);
  cache_x_[slot] = x;
  cache_valid_[slot] = true;
  return cache_[slot];
}

void RLModuleBank::flush(int k) const {
  if (!pending_[k]) return;
  rank2_update_kernel(W_[k].data(), W_[k].rows(), W_[k].cols(), pending_left_[k].data(), pending_right_[k].data(),
                      pending_c_.data(), pending_dc_.data());
  pending_[k] = false;
}

void RLModuleBank::flush_all() const {
  for (int k = 0; k < static_cast<int>(pending_.size()); ++k) flush(k);
}

void RLModuleBank::project(int k, const NGNetBasis& b, Eigen::VectorXd& wc, Eigen::VectorXd& wdc) {
  if (!pending_[k]) {
    times_basis(W_[k], b, wc, wdc);
    return;
  }
  wc.resize(W_[k].rows());
  wdc.resize(W_[k].rows());
  update_times_basis_kernel(W_[k].data(), W_[k].rows(), W_[k].cols(), pending_left_[k].data(),
                            pending_right_[k].data(), pending_c_.data(), pending_dc_.data(), b.c.data(), b.dc.data(),
                            wc.data(), wdc.data());
  pending_[k] = false;
}

const Eigen::VectorXd& RLModuleBank::td_errors(const Eigen::Vector2d& x, double r_hat, const Eigen::MatrixXd& xdot_hat) {
  td_basis_ = basis_at(x);
  td_xdot_ = xdot_hat;
  const double inv_tau = 1.0 / params_.tau;
  const bool cached = proj_valid_ && proj_x_ == x;
  for (int k = 0; k < modules(); ++k) {
    const auto xd = xdot_hat.col(xdot_hat.cols() == 1 ? 0 : k);
    if (!cached) project(k, td_basis_, wc_, wdc_);
    const Eigen::VectorXd& wc = cached ? proj_wc_[k] : wc_;
    const Eigen::VectorXd& wdc = cached ? proj_wdc_[k] : wdc_;
    const double V = td_basis_.a.dot(wc);
    const double dV0 = td_basis_.da.dot(wc);
    const double dV1 = td_basis_.a.dot(wdc);
    delta_[k] = r_hat - inv_tau * V + dV0 * xd[0] + dV1 * xd[1];  // Eq 20
  }
  return delta_;
}

Eigen::VectorXd greedy_action(const Eigen::Ref<const Eigen::VectorXd>& dV_dx, const Eigen::Ref<const Eigen::MatrixXd>& J,
                              double action_cost, double limit) {
  return ((J.transpose() * dV_dx) / action_cost).cwiseMax(-limit).cwiseMin(limit);
}

template <class JacobianOf>
const Eigen::MatrixXd& RLModuleBank::greedy_actions_with(const Eigen::Vector2d& x, int action_dim, JacobianOf&& J) {
  const NGNetBasis& b = basis_at(x);
  actions_.resize(action_dim, modules());
  proj_wc_.resize(modules());
  proj_wdc_.resize(modules());
  proj_x_ = x;
  proj_c_ = b.c;
  proj_dc_ = b.dc;
  proj_valid_ = true;
  for (int k = 0; k < modules(); ++k) {
    project(k, b, proj_wc_[k], proj_wdc_[k]);
    const Eigen::Vector2d dV(b.da.dot(proj_wc_[k]), b.a.dot(proj_wdc_[k]));
    actions_.col(k).noalias() = J(k).transpose() * dV;  // Eq 28, then S'^-1 and the box
    actions_.col(k) = (actions_.col(k) / params_.action_cost).cwiseMax(-params_.action_limit).cwiseMin(params_.action_limit);
  }
  return actions_;
}

const Eigen::MatrixXd& RLModuleBank::greedy_actions(const Eigen::Vector2d& x, const Eigen::MatrixXd& J) {
  return greedy_actions_with(x, static_cast<int>(J.cols()), [&](int) -> const Eigen::MatrixXd& { return J; });
}

const Eigen::MatrixXd& RLModuleBank::greedy_actions(const Eigen::Vector2d& x, const std::vector<Eigen::MatrixXd>& J) {
  return greedy_actions_with(x, static_cast<int>(J.front().cols()), [&](int k) -> const Eigen::MatrixXd& { return J[k]; });
}

void RLModuleBank::learn(const Eigen::VectorXd& lambda) {
  // Eq 27: d delta_k / d W = (-a/tau + xd0 a') c^T + xd1 a c'^T.
  // (Eq 27 writes xdot; the derivative of Eq 25 with delta_k from Eq 20 has
  // xdot_hat, which is what is used, so that Eq 26 holds exactly.)
  const double inv_tau = 1.0 / params_.tau;
  const NGNetBasis& b = td_basis_;
  // The basis products of the projection update are the same for every module.
  double cc = 0.0, dcc = 0.0, cdc = 0.0, dcdc = 0.0;
  if (proj_valid_) {
    cc = b.c.dot(proj_c_);
    dcc = b.dc.dot(proj_c_);
    cdc = b.c.dot(proj_dc_);
    dcdc = b.dc.dot(proj_dc_);
  }
  // The update W -= L c^T + R c'^T is kept pending and made in the next pass
  // over W (project(), at the next greedy action's state), so that one pass
  // both updates W and projects it; any other reader of W flushes it first.
  flush_all();
  pending_c_ = b.c;
  pending_dc_ = b.dc;
  for (int k = 0; k < modules(); ++k) {
    const double step = params_.learning_rate * params_.dt * lambda[k] * delta_[k];
    if (step == 0.0) continue;
    const auto xd = td_xdot_.col(td_xdot_.cols() == 1 ? 0 : k);
    // W -= step [(-a/tau + xd0 a') c^T + xd1 a c'^T].
    Eigen::VectorXd& left = pending_left_[k];
    Eigen::VectorXd& right = pending_right_[k];
    left = step * (-inv_tau * b.a + xd[0] * b.da);
    right = (step * xd[1]) * b.a;
    pending_[k] = true;
    if (proj_valid_) {
      // (W - L c^T - R c'^T) p = W p - L (c . p) - R (c' . p) for p = proj_c_, proj_dc_.
      proj_wc_[k] -= left * cc + right * dcc;
      proj_wdc_[k] -= left * cdc + right * dcdc;
    }
  }
}

void RLModuleBank::terminal_update(const Eigen::Vector2d& x_T, double reward_rate, int steps,
                                   const Eigen::VectorXd& lambda) {
  const NGNetBasis& b = basis_at(x_T);
  const double inv_tau = 1.0 / params_.tau;
  proj_valid_ = false;
  flush_all();
  for (int s = 0; s < steps; ++s)
    for (int k = 0; k < modules(); ++k) {
      const double delta = reward_rate - inv_tau * NGNet2D::value(W_[k], b);
      const double step = params_.learning_rate * params_.dt * lambda[k] * delta;
      W_[k].noalias() += (step * inv_tau * b.a) * b.c.transpose();
    }
}

double RLModuleBank::value(int k, const Eigen::Vector2d& x) const {
  flush(k);
  NGNetBasis b;
  net_.evaluate(x, b);
  return NGNet2D::value(W_[k], b);
}

Eigen::Vector2d RLModuleBank::value_gradient(int k, const Eigen::Vector2d& x) const {
  flush(k);
  NGNetBasis b;
  net_.evaluate(x, b);
  return NGNet2D::gradient(W_[k], b);
}

}  // namespace mosaic
