// The RL layer's value modules (Section 2.3) behind one interface, so that the
// one control step (control_step.hpp) drives NGNet value functions learned by
// TD (the pendulum, Eqs 25-27) and value functions derived analytically from a
// quadratic reward module and a linear forward module (the walker, Section 4)
// alike. The task chooses which (sim/<task>/).
//
// Per control step k the caller does, in this order (the order that makes a
// distributed run, where lambda_c(k) arrives from another process, give the
// numbers of an in-process one):
//   td_errors(x(k-1), r_hat(k-1), xdot_hat(k-1))   Eq 20, with the weights W(k)
//   greedy_actions(x(k), d xdot_hat / d u at x(k))  Eq 28, with the weights W(k)
//   learn(lambda_c(k))                               Eqs 25-27, W(k) -> W(k+1)
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <vector>

#include "mosaic/core/lqr.hpp"
#include "mosaic/core/rl_module_bank.hpp"

namespace mosaic {

/// How a trial that ended in a terminal state is learned from: `steps` more
/// TD updates at the final state x_T with reward rate `reward_rate` and
/// xdot = 0 (the pendulum's over-rotation, Doya 2000's "-1 for 1 s").
/// steps == 0: nothing to learn.
struct TerminalReward {
  double reward_rate = 0.0;  // [reward / s]
  int steps = 0;
};

class ValueModules {
 public:
  virtual ~ValueModules() = default;
  virtual int modules() const = 0;
  /// m, the size of each module's greedy action.
  virtual int action_dim() const = 0;

  /// Eq 20 for every module: delta_k = r_hat - V_k(x)/tau + dV_k/dx xdot_hat_k.
  /// x = x(k-1) (n); xdot_hat: n x 1 (shared by all modules) or n x K.
  virtual const Eigen::VectorXd& td_errors(const Eigen::Ref<const Eigen::VectorXd>& x, double r_hat,
                                           const Eigen::Ref<const Eigen::MatrixXd>& xdot_hat) = 0;
  virtual const Eigen::VectorXd& last_td_errors() const = 0;

  /// True when greedy_actions() reads J, the mixed input Jacobian of the
  /// forward models at x(k); modules with their own input matrix ignore it,
  /// and the caller may then pass an empty matrix.
  virtual bool needs_input_jacobian() const = 0;
  /// Eq 28 for every module at x = x(k): column k is u_k (m x K).
  virtual const Eigen::MatrixXd& greedy_actions(const Eigen::Ref<const Eigen::VectorXd>& x,
                                                const Eigen::MatrixXd& J) = 0;

  /// Eqs 25-27 with the responsibilities of the last transition; modules that
  /// do not learn on-line (derived ones) ignore it.
  virtual void learn(const Eigen::VectorXd& lambda_c) = 0;
  /// The trial ended in a terminal state x_T (see TerminalReward).
  virtual void terminal(const Eigen::Ref<const Eigen::VectorXd>& x_T, const TerminalReward& t,
                        const Eigen::VectorXd& lambda_c) = 0;

  /// What the modules have learned, as a whole, for checkpoints: one matrix
  /// per module (the NGNet weights W_k), empty for modules that do not learn
  /// on-line. Restored at a trial boundary, a run continues bit for bit.
  virtual std::vector<Eigen::MatrixXd> learned_model() const { return {}; }
  /// Throws std::invalid_argument when the count or a shape differs from the modules'.
  virtual void set_learned_model(const std::vector<Eigen::MatrixXd>& W);
};

/// NGNet value functions over a 2-D state learned by the TD rule (Eqs 20, 25-28).
class NgnetValueModules final : public ValueModules {
 public:
  explicit NgnetValueModules(RLModuleBank bank) : bank_(std::move(bank)) {}

  int modules() const override { return bank_.modules(); }
  int action_dim() const override { return action_dim_; }
  const Eigen::VectorXd& td_errors(const Eigen::Ref<const Eigen::VectorXd>& x, double r_hat,
                                   const Eigen::Ref<const Eigen::MatrixXd>& xdot_hat) override;
  const Eigen::VectorXd& last_td_errors() const override { return bank_.last_td_errors(); }
  bool needs_input_jacobian() const override { return true; }
  const Eigen::MatrixXd& greedy_actions(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::MatrixXd& J) override;
  void learn(const Eigen::VectorXd& lambda_c) override { bank_.learn(lambda_c); }
  void terminal(const Eigen::Ref<const Eigen::VectorXd>& x_T, const TerminalReward& t,
                const Eigen::VectorXd& lambda_c) override;

  const RLModuleBank& bank() const { return bank_; }
  std::vector<Eigen::MatrixXd> learned_model() const override { return bank_.model(); }
  void set_learned_model(const std::vector<Eigen::MatrixXd>& W) override { bank_.set_model(W); }

 private:
  RLModuleBank bank_;
  int action_dim_ = 1;
  Eigen::MatrixXd xdot_hat_;
};

/// LQR-derived value functions (core/lqr.hpp): fixed during control, each
/// module's greedy action with its own forward module's input matrix.
class LqrValueModules final : public ValueModules {
 public:
  explicit LqrValueModules(LqrModuleBank bank) : bank_(std::move(bank)) {}

  int modules() const override { return bank_.modules(); }
  int action_dim() const override { return bank_.modules() ? static_cast<int>(bank_.module(0).B.cols()) : 0; }
  const Eigen::VectorXd& td_errors(const Eigen::Ref<const Eigen::VectorXd>& x, double r_hat,
                                   const Eigen::Ref<const Eigen::MatrixXd>& xdot_hat) override {
    return bank_.td_errors(x, r_hat, xdot_hat.col(0));
  }
  const Eigen::VectorXd& last_td_errors() const override { return bank_.last_td_errors(); }
  bool needs_input_jacobian() const override { return false; }
  const Eigen::MatrixXd& greedy_actions(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::MatrixXd&) override {
    return bank_.greedy_actions(x);
  }
  void learn(const Eigen::VectorXd&) override {}
  void terminal(const Eigen::Ref<const Eigen::VectorXd>&, const TerminalReward&, const Eigen::VectorXd&) override {}

  const LqrModuleBank& bank() const { return bank_; }

 private:
  LqrModuleBank bank_;
};

}  // namespace mosaic
