#include "mosaic/core/reward_module_bank.hpp"

namespace mosaic {

RewardModuleBank::RewardModuleBank(const StateSpace& space, int action_dim, RewardModuleBankParams params)
    : params_(params), bank_(space, 1, action_dim, params.bank) {}

const Eigen::VectorXd& RewardModuleBank::observe(const Eigen::Ref<const Eigen::VectorXd>& x,
                                                 const Eigen::Ref<const Eigen::VectorXd>& u, double r) {
  // The modules regress the state part of the reward, r + S(u); S is known.
  last_cost_ = action_cost(u);
  y_[0] = r + last_cost_;
  return bank_.observe(x, u, y_);
}

void RewardModuleBank::module_rewards(Eigen::VectorXd& rj) const {
  rj = bank_.predictions().row(0).transpose().array() - last_cost_;
}

double RewardModuleBank::reward_estimate() const {
  return bank_.predictions().row(0).dot(bank_.signal().responsibility()) - last_cost_;
}

double RewardModuleBank::fit(TransitionData data, int iterations, int restarts, std::mt19937_64& rng,
                             Eigen::MatrixXd* lambda) {
  for (int t = 0; t < data.size(); ++t) data.Y(0, t) += action_cost(data.U.col(t));
  return bank_.fit_em(data, iterations, restarts, rng, lambda);
}

RewardModuleReport RewardModuleBank::report(int j) const {
  RewardModuleReport rep;
  rep.centre = bank_.spatial(j).centre();
  rep.covariance = bank_.spatial(j).covariance();
  rep.W = bank_.weights(j);
  const auto& f = bank_.params().features;
  if (f.degree == 2 && !f.state_dims.empty()) {
    const int s = static_cast<int>(f.state_dims.size());
    const double c0 = rep.W(0, 0), b = rep.W(0, 1), a = rep.W(0, 1 + s);  // a d^2 + b d + c0
    rep.Q = -2.0 * a;
    const double d_star = (a != 0.0) ? -b / (2.0 * a) : 0.0;
    rep.q = c0 + b * d_star + a * d_star * d_star;
    const double centre0 = bank_.origin(j)[f.state_dims[0]];
    rep.vertex = bank_.space().periodic[f.state_dims[0]] ? wrap_angle(centre0 + d_star) : centre0 + d_star;
  }
  return rep;
}

}  // namespace mosaic
