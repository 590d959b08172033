// The learned model of the RL bank and the arbiter as a whole (model /
// set_model, counts / set_counts); the banks' scratch stays where it is.
#include <stdexcept>
#include <string>

#include "mosaic/core/arbiter.hpp"
#include "mosaic/core/responsibility.hpp"
#include "mosaic/core/rl_module_bank.hpp"

namespace mosaic {

void RLModuleBank::set_model(const std::vector<Eigen::MatrixXd>& W) {
  if (static_cast<int>(W.size()) != modules())
    throw std::invalid_argument("the RL bank has " + std::to_string(modules()) + " modules, the model " + std::to_string(W.size()));
  for (size_t k = 0; k < W.size(); ++k) {
    if (W[k].rows() != W_[k].rows() || W[k].cols() != W_[k].cols())
      throw std::invalid_argument("RL module " + std::to_string(k) + ": weights " + std::to_string(W[k].rows()) + " x " +
                                  std::to_string(W[k].cols()) + ", the NGNet needs " + std::to_string(W_[k].rows()) + " x " +
                                  std::to_string(W_[k].cols()));
    if (!W[k].allFinite()) throw std::invalid_argument("RL module " + std::to_string(k) + ": a weight is not finite");
  }
  W_ = W;
  pending_.assign(W_.size(), false);  // an update pending on the old weights is theirs
  proj_valid_ = false;  // the projections belonged to the old weights
}

void Arbiter::set_counts(const Eigen::MatrixXd& counts) {
  if (counts.rows() != counts_.rows() || counts.cols() != counts_.cols())
    throw std::invalid_argument("selection counts " + std::to_string(counts.rows()) + " x " + std::to_string(counts.cols()) +
                                ", the arbiter needs " + std::to_string(counts_.rows()) + " x " + std::to_string(counts_.cols()));
  if (!counts.allFinite() || (counts.array() <= 0.0).any())
    throw std::invalid_argument("selection counts must be finite and positive");
  counts_ = counts;
}

void ResponsibilitySignal::set_low_passed_error(const Eigen::VectorXd& E) {
  if (E.size() != E_.size())
    throw std::invalid_argument("low-passed errors of " + std::to_string(E.size()) + " modules, the signal has " + std::to_string(E_.size()));
  if (!E.allFinite() || (E.array() < 0.0).any()) throw std::invalid_argument("low-passed errors must be finite and >= 0");
  E_ = E;
}

}  // namespace mosaic
