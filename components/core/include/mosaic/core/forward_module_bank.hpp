// Forward module bank (Section 2.2, Eqs 11-16; the pendulum's Eq 34).
//
// Module i predicts the state derivative with a linear model about its centre:
//     xdot_hat_i = A_i (x ⊖ x_i^f) + B_i u + c'_i                 (Eqs 13, 34)
// (Eq 34's A x + B u + c with c = c'_i - A_i x_i^f in unwrapped coordinates).
// xdot is the Euler derivative (x(t + dt) - x(t)) / dt (Figure 2 caption).
// Selection: Eq 11, Gaussian likelihood of ||xdot_hat_i - xdot||^2 (Eq 12,
// sigma_f^2 [(state/s)^2]), temporal continuity (Eqs 14-15), spatial (Eq 16).
#pragma once

#include "mosaic/core/local_model_bank.hpp"

namespace mosaic {

struct ForwardModuleBankParams {
  LocalModelBankParams bank;  // features: degree 1 over all state coordinates, with action
};

/// One fitted forward module in Eq 34's terms, for reports (Figure 3c).
struct ForwardModuleReport {
  Eigen::VectorXd centre;
  Eigen::MatrixXd covariance;
  Eigen::MatrixXd A, B;
  Eigen::VectorXd c;
};

class ForwardModuleBank {
 public:
  ForwardModuleBank() = default;
  ForwardModuleBank(const StateSpace& space, int action_dim, ForwardModuleBankParams params);

  int modules() const { return bank_.modules(); }
  void reset() { bank_.reset(); }

  /// Posterior lambda^f for the observed derivative xdot of (x, u) (Eqs 11-15).
  const Eigen::VectorXd& observe(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                                 const Eigen::Ref<const Eigen::VectorXd>& xdot) {
    return bank_.observe(x, u, xdot);
  }
  /// xdot_hat = sum_i lambda_i^f xdot_hat_i (Eq 22) of the last observation.
  Eigen::VectorXd prediction() const { return bank_.mixed_prediction(); }
  void prediction(Eigen::VectorXd& out) const { bank_.mixed_prediction(out); }
  const Eigen::MatrixXd& module_predictions() const { return bank_.predictions(); }
  /// Prior P(i) for the next observation at x (Eqs 14, 16).
  const Eigen::VectorXd& prior(const Eigen::Ref<const Eigen::VectorXd>& x) { return bank_.prior(x); }
  /// d xdot_hat / d u = sum_i w_i B_i (n x m) for weights w (Eq 28 needs it).
  Eigen::MatrixXd input_jacobian(const Eigen::Ref<const Eigen::VectorXd>& w) const;
  void input_jacobian(const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::MatrixXd& J) const;
  /// B_i alone.
  Eigen::MatrixXd input_matrix(int i) const;
  const ResponsibilitySignal& signal() const { return bank_.signal(); }

  double fit(const TransitionData& data, int iterations, int restarts, std::mt19937_64& rng, Eigen::MatrixXd* lambda) {
    return bank_.fit_em(data, iterations, restarts, rng, lambda);
  }
  ForwardModuleReport report(int i) const;
  const LocalModelBank& bank() const { return bank_; }
  /// Direct access for tests and for loading saved modules.
  LocalModelBank& bank_for_test() { return bank_; }

 private:
  LocalModelBank bank_;
  int action_dim_ = 0;
};

}  // namespace mosaic
