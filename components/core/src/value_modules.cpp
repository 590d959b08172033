#include "mosaic/core/value_modules.hpp"

#include <stdexcept>
#include <string>

namespace mosaic {

void ValueModules::set_learned_model(const std::vector<Eigen::MatrixXd>& W) {
  if (!W.empty())
    throw std::invalid_argument("these value modules learn nothing on-line, the model has " + std::to_string(W.size()) + " matrices");
}

const Eigen::VectorXd& NgnetValueModules::td_errors(const Eigen::Ref<const Eigen::VectorXd>& x, double r_hat,
                                                    const Eigen::Ref<const Eigen::MatrixXd>& xdot_hat) {
  xdot_hat_ = xdot_hat;
  return bank_.td_errors(Eigen::Vector2d(x[0], x[1]), r_hat, xdot_hat_);
}

const Eigen::MatrixXd& NgnetValueModules::greedy_actions(const Eigen::Ref<const Eigen::VectorXd>& x,
                                                         const Eigen::MatrixXd& J) {
  action_dim_ = static_cast<int>(J.cols());
  return bank_.greedy_actions(Eigen::Vector2d(x[0], x[1]), J);
}

void NgnetValueModules::terminal(const Eigen::Ref<const Eigen::VectorXd>& x_T, const TerminalReward& t,
                                 const Eigen::VectorXd& lambda_c) {
  bank_.terminal_update(Eigen::Vector2d(x_T[0], x_T[1]), t.reward_rate, t.steps, lambda_c);
}

}  // namespace mosaic
