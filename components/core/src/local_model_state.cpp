// LocalModelBank's learned model as a whole (module_state / set_module_state).
#include <stdexcept>
#include <string>

#include "mosaic/core/local_model_bank.hpp"

namespace mosaic {

LocalModelBank::ModuleState LocalModelBank::module_state(int m) const {
  ModuleState s;
  if (!params_.spatial_dims.empty()) {
    s.centre = spatial_[m].centre();
    s.covariance = spatial_[m].covariance();
  }
  s.W = W_[m];
  s.Szz = Szz_[m];
  s.Syz = Syz_[m];
  return s;
}

void LocalModelBank::set_module_state(int m, const ModuleState& s) {
  if (m < 0 || m >= modules()) throw std::invalid_argument("module " + std::to_string(m) + " is not in the bank");
  const auto d = static_cast<Eigen::Index>(params_.spatial_dims.size());
  const auto expect = [](const char* what, const Eigen::MatrixXd& M, Eigen::Index r, Eigen::Index c) {
    if (M.rows() != r || M.cols() != c)
      throw std::invalid_argument(std::string(what) + " is " + std::to_string(M.rows()) + " x " + std::to_string(M.cols()) +
                                  ", the bank needs " + std::to_string(r) + " x " + std::to_string(c));
  };
  expect("the spatial centre", s.centre, d, d ? 1 : s.centre.cols());
  expect("the spatial covariance", s.covariance, d, d ? d : s.covariance.cols());
  expect("W", s.W, output_dim_, feature_dim_);
  expect("<z z^T>", s.Szz, feature_dim_, feature_dim_);
  expect("<y z^T>", s.Syz, output_dim_, feature_dim_);
  if (!s.W.allFinite() || !s.Szz.allFinite() || !s.Syz.allFinite() || !s.centre.allFinite() || !s.covariance.allFinite())
    throw std::invalid_argument("a learned value is not finite");
  if (d) spatial_[m].set(s.centre, s.covariance);
  fit_data_ = nullptr;
  W_[m] = s.W;
  Szz_[m] = s.Szz;
  Syz_[m] = s.Syz;
}

}  // namespace mosaic
