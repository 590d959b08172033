#include "mosaic/core/forward_module_bank.hpp"

#include <stdexcept>

namespace mosaic {

ForwardModuleBank::ForwardModuleBank(const StateSpace& space, int action_dim, ForwardModuleBankParams params)
    : bank_(space, space.dim(), action_dim, params.bank), action_dim_(action_dim) {
  const auto& f = params.bank.features;
  if (f.degree != 1 || !f.action || static_cast<int>(f.state_dims.size()) != space.dim())
    throw std::invalid_argument("forward modules are linear in the whole state and the action (Eq 34)");
}

Eigen::MatrixXd ForwardModuleBank::input_matrix(int i) const {
  const int off = bank_.params().features.action_offset();
  return bank_.weights(i).middleCols(off, action_dim_);
}

Eigen::MatrixXd ForwardModuleBank::input_jacobian(const Eigen::Ref<const Eigen::VectorXd>& w) const {
  Eigen::MatrixXd J;
  input_jacobian(w, J);
  return J;
}

void ForwardModuleBank::input_jacobian(const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::MatrixXd& J) const {
  const int off = bank_.params().features.action_offset();
  J.setZero(bank_.output_dim(), action_dim_);
  for (int i = 0; i < modules(); ++i) J.noalias() += w[i] * bank_.weights(i).middleCols(off, action_dim_);
}

ForwardModuleReport ForwardModuleBank::report(int i) const {
  ForwardModuleReport rep;
  rep.centre = bank_.spatial(i).centre();
  rep.covariance = bank_.spatial(i).covariance();
  const Eigen::MatrixXd& W = bank_.weights(i);
  const int n = bank_.output_dim();
  rep.A = W.middleCols(1, n);
  rep.B = input_matrix(i);
  rep.c = W.col(0) - rep.A * bank_.origin(i);
  return rep;
}

}  // namespace mosaic
