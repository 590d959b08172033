// Reward module bank (Section 2.1, Eqs 1-10; the pendulum's Eq 33).
//
// Module j approximates the immediate reward as a local quadratic of the state
// deviation from its centre plus the known action cost:
//     r_hat_j(x, u) = W_j z(x ⊖ x_j^r) - S(u),   S(u) = 1/2 c |u|^2  (Eqs 3, 33)
// For the pendulum z = [1, d, d^2] with d the wrapped theta deviation [rad], so
// W_j = [q', b, -Q_j/2]; report() gives Eq 33's Q_j, q_j and vertex.
// Selection: Eq 1 with the Gaussian likelihood (Eq 2, sigma_r^2 [reward^2]),
// temporal continuity (Eqs 4-5) times spatial locality (Eq 6).
#pragma once

#include <vector>

#include "mosaic/core/local_model_bank.hpp"

namespace mosaic {

struct RewardModuleBankParams {
  LocalModelBankParams bank;
  /// c in the action cost S(u) = 1/2 c |u|^2 [reward / (N m)^2] (Eq 31: 0.001).
  double action_cost = 0.001;
};

/// One fitted reward module in Eq 33's terms, for reports (Figure 3a).
struct RewardModuleReport {
  Eigen::VectorXd centre;      // x_j^r (Eq 7) on the spatial coordinates
  Eigen::MatrixXd covariance;  // Sigma_j^r (Eq 6)
  double Q = 0.0;              // curvature: -1/2 Q d^2 (first reward coordinate)
  double q = 0.0;              // value at the vertex
  double vertex = 0.0;         // location of the extremum [rad]
  Eigen::MatrixXd W;           // raw regression weights (Eq 8)
};

class RewardModuleBank {
 public:
  RewardModuleBank() = default;
  RewardModuleBank(const StateSpace& space, int action_dim, RewardModuleBankParams params);

  int modules() const { return bank_.modules(); }
  void reset() { bank_.reset(); }

  double action_cost(const Eigen::Ref<const Eigen::VectorXd>& u) const { return 0.5 * params_.action_cost * u.squaredNorm(); }

  /// Posterior lambda^r for the observed reward r of (x, u) (Eqs 1-5).
  const Eigen::VectorXd& observe(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                                 double r);
  /// r_hat_j of the last observation (Eq 3), into rj (in its storage once it has the size).
  void module_rewards(Eigen::VectorXd& rj) const;
  /// r_hat = sum_j lambda_j^r r_hat_j (Eq 21) of the last observation.
  double reward_estimate() const;
  /// Prior P(j) for the next observation at x (Eqs 4, 6).
  const Eigen::VectorXd& prior(const Eigen::Ref<const Eigen::VectorXd>& x) { return bank_.prior(x); }
  const ResponsibilitySignal& signal() const { return bank_.signal(); }

  /// Batch EM on (x, u, r) samples; data.Y holds r (1 x T).
  double fit(TransitionData data, int iterations, int restarts, std::mt19937_64& rng, Eigen::MatrixXd* lambda);

  RewardModuleReport report(int j) const;
  const LocalModelBank& bank() const { return bank_; }
  /// Direct access for tests and for loading saved modules.
  LocalModelBank& bank_for_test() { return bank_; }

 private:
  RewardModuleBankParams params_;
  LocalModelBank bank_;
  double last_cost_ = 0.0;
  Eigen::VectorXd y_{1};
};

}  // namespace mosaic
