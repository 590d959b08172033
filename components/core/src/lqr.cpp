#include "mosaic/core/lqr.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "mosaic/core/rl_module_bank.hpp"

namespace mosaic {

namespace {
Eigen::MatrixXd shifted(const AffineModel& m, double tau) {
  const Eigen::Index n = m.A.rows();
  return m.A - Eigen::MatrixXd::Identity(n, n) / (2.0 * tau);
}
}  // namespace

Eigen::MatrixXd psd_projection(const Eigen::MatrixXd& Q, double floor) {
  const Eigen::MatrixXd S = 0.5 * (Q + Q.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S);
  const Eigen::VectorXd ev = es.eigenvalues().cwiseMax(0.0);
  Eigen::MatrixXd out = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
  out.diagonal().array() += floor;
  return 0.5 * (out + out.transpose());
}

double riccati_residual(const AffineModel& model, const QuadraticReward& reward, double tau, const Eigen::MatrixXd& P) {
  const Eigen::MatrixXd At = shifted(model, tau);
  const Eigen::MatrixXd R = P * At + At.transpose() * P + reward.Q -
                            (2.0 / reward.action_cost) * P * model.B * model.B.transpose() * P;
  return R.cwiseAbs().maxCoeff();
}

QuadraticValue solve_discounted_lqr(const AffineModel& model, const QuadraticReward& reward, double tau) {
  const Eigen::Index n = model.A.rows();
  if (model.A.cols() != n || model.B.rows() != n || model.c.size() != n || reward.Q.rows() != n ||
      reward.Q.cols() != n || reward.q.size() != n)
    throw LqrError("LQR: dimensions of the model and the reward do not agree");
  if (!(tau > 0.0) || !(reward.action_cost > 0.0)) throw LqrError("LQR: tau and the action cost must be positive");
  {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (reward.Q + reward.Q.transpose()));
    if (es.eigenvalues().minCoeff() < -1e-12 * std::max(1.0, es.eigenvalues().cwiseAbs().maxCoeff()))
      throw LqrError("LQR: Q is not positive semidefinite");
  }
  const Eigen::MatrixXd At = shifted(model, tau);
  // Hamiltonian of P At + At^T P + Q - P G P = 0 with G = B R^-1 B^T, R = c/2.
  const Eigen::MatrixXd G = (2.0 / reward.action_cost) * model.B * model.B.transpose();
  Eigen::MatrixXd H(2 * n, 2 * n);
  H << At, -G, -reward.Q, -At.transpose();
  Eigen::EigenSolver<Eigen::MatrixXd> es(H);
  if (es.info() != Eigen::Success) throw LqrError("LQR: eigen-decomposition of the Hamiltonian failed");
  Eigen::MatrixXcd U(2 * n, n);
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < 2 * n; ++i) {
    if (es.eigenvalues()[i].real() < 0.0) {
      if (k == n) throw LqrError("LQR: the Hamiltonian has more than n stable eigenvalues");
      U.col(k++) = es.eigenvectors().col(i);
    }
  }
  if (k != n) throw LqrError("LQR: the pair is not stabilisable (eigenvalues on the imaginary axis)");
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(U.topRows(n));
  if (std::abs(lu.determinant()) < 1e-14) throw LqrError("LQR: the stable subspace is degenerate");
  Eigen::MatrixXd P = (U.bottomRows(n) * lu.inverse()).real();
  P = 0.5 * (P + P.transpose());

  QuadraticValue V;
  V.P = P;
  const Eigen::MatrixXd Acl = model.A - G * P;
  const Eigen::MatrixXd L = Acl.transpose() - Eigen::MatrixXd::Identity(n, n) / tau;
  V.p = L.partialPivLu().solve(reward.q - P * model.c);
  const Eigen::VectorXd Btp = model.B.transpose() * V.p;
  V.v = -tau * (reward.r0 + (2.0 / reward.action_cost) * Btp.squaredNorm() - 2.0 * V.p.dot(model.c));
  return V;
}

LqrModuleBank::LqrModuleBank(std::vector<LqrModule> modules, double tau, double action_cost, double action_limit)
    : modules_(std::move(modules)), tau_(tau), action_cost_(action_cost), action_limit_(action_limit) {
  delta_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(modules_.size()));
}

const Eigen::VectorXd& LqrModuleBank::td_errors(const Eigen::Ref<const Eigen::VectorXd>& x, double r_hat,
                                                const Eigen::Ref<const Eigen::VectorXd>& xdot_hat) {
  for (int k = 0; k < modules(); ++k) {
    const QuadraticValue& V = modules_[k].value;
    const double tau = modules_[k].tau > 0.0 ? modules_[k].tau : tau_;
    delta_[k] = r_hat - V.value(x) / tau + V.gradient(x).dot(xdot_hat);  // Eq 20
  }
  return delta_;
}

const Eigen::MatrixXd& LqrModuleBank::greedy_actions(const Eigen::Ref<const Eigen::VectorXd>& x) {
  const Eigen::Index m = modules_.empty() ? 1 : modules_[0].B.cols();
  actions_.resize(m, modules());
  for (int k = 0; k < modules(); ++k)
    actions_.col(k) = greedy_action(modules_[k].value.gradient(x), modules_[k].B, action_cost_, action_limit_);  // Eq 28
  return actions_;
}

std::string lqr_module_label(int forward, int reward) {
  static const char* roman[] = {"I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX", "X"};
  const std::string r = reward < 10 ? roman[reward] : std::to_string(reward + 1);
  return std::to_string(forward + 1) + "-" + r;
}

}  // namespace mosaic
