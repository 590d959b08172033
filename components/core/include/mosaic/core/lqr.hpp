// RL modules derived analytically (Section 4): for a quadratic reward module
// and a linear forward module, the value function of the discounted
// continuous-time problem is quadratic and the greedy action (Eq 28) is the
// LQR feedback law.
//
// Problem, for one (reward j, forward i) pair:
//   reward  r(x, u) = -x^T Q x + 2 q^T x + r0 - 1/2 c |u|^2   (reward module j, Eq 3)
//   model   xdot = A x + B u + c0                             (forward module i, Eq 13)
//   value   V(x) = max E[ int_0^inf e^{-s/tau} r ds ]         (Eq 18's V, discount 1/tau)
// The HJB equation V/tau = max_u [r + dV/dx xdot] with V(x) = -(x^T P x + 2 p^T x + v):
//   quadratic : P (A - I/2tau) + (A - I/2tau)^T P + Q - (2/c) P B B^T P = 0   (Riccati)
//   linear    : (A_cl^T - I/tau) p = q - P c0,  A_cl = A - (2/c) B B^T P
//   constant  : v = -tau (r0 + (2/c) |B^T p|^2 - 2 p^T c0)
//   action    : u = S'^-1(B^T dV/dx^T) = -(2/c) B^T (P x + p)                 (Eq 28)
// The Riccati equation is solved from the stable invariant subspace of its
// Hamiltonian matrix.
#pragma once

#include <Eigen/Dense>
#include <stdexcept>
#include <string>
#include <vector>

namespace mosaic {

struct QuadraticReward {
  Eigen::MatrixXd Q;   // n x n, symmetric
  Eigen::VectorXd q;   // n
  double r0 = 0.0;
  double action_cost = 0.1;  // c of S(u) = 1/2 c |u|^2
};

struct AffineModel {
  Eigen::MatrixXd A;   // n x n
  Eigen::MatrixXd B;   // n x m
  Eigen::VectorXd c;   // n
};

struct QuadraticValue {
  Eigen::MatrixXd P;   // n x n, symmetric
  Eigen::VectorXd p;   // n
  double v = 0.0;
  double value(const Eigen::Ref<const Eigen::VectorXd>& x) const { return -(x.dot(P * x) + 2.0 * p.dot(x) + v); }
  /// dV/dx as a column: -2 (P x + p).
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& x) const { return -2.0 * (P * x + p); }
};

struct LqrError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Solves the discounted problem above. Throws LqrError when the Hamiltonian
/// has no n-dimensional stable subspace with an invertible top block (the pair
/// is not stabilisable), or Q is not positive semidefinite.
QuadraticValue solve_discounted_lqr(const AffineModel& model, const QuadraticReward& reward, double tau);

/// Largest absolute entry of the Riccati equation's left-hand side at P.
double riccati_residual(const AffineModel& model, const QuadraticReward& reward, double tau, const Eigen::MatrixXd& P);

/// Q projected onto the positive-semidefinite cone (negative eigenvalues set
/// to 0) plus `floor` on the diagonal: a learned quadratic reward module may
/// come out slightly indefinite.
Eigen::MatrixXd psd_projection(const Eigen::MatrixXd& Q, double floor);

/// The bank of analytically derived RL modules: module k = j * forward + i
/// pairs reward module j with forward module i (the paper's "i-J" label:
/// forward i, reward J in Roman numerals).
struct LqrModule {
  int reward = 0, forward = 0;
  QuadraticValue value;
  Eigen::MatrixXd B;   // forward module i's input matrix, for Eq 28
  double tau = 0.0;    // this module's own time constant [s] (its value was derived with it); 0: the bank's
};

class LqrModuleBank {
 public:
  LqrModuleBank() = default;
  LqrModuleBank(std::vector<LqrModule> modules, double tau, double action_cost, double action_limit);

  int modules() const { return static_cast<int>(modules_.size()); }
  const LqrModule& module(int k) const { return modules_[k]; }
  double tau() const { return tau_; }

  /// Eq 20 for every module: delta_k = r_hat - V_k(x)/tau_k + dV_k/dx xdot_hat
  /// (tau_k: the module's own tau when set, else the bank's).
  const Eigen::VectorXd& td_errors(const Eigen::Ref<const Eigen::VectorXd>& x, double r_hat,
                                   const Eigen::Ref<const Eigen::VectorXd>& xdot_hat);
  const Eigen::VectorXd& last_td_errors() const { return delta_; }
  /// Eq 28 for every module at x with its own forward module's B: columns are u_k.
  const Eigen::MatrixXd& greedy_actions(const Eigen::Ref<const Eigen::VectorXd>& x);

 private:
  std::vector<LqrModule> modules_;
  double tau_ = 1.0, action_cost_ = 0.1, action_limit_ = 1.0;
  Eigen::VectorXd delta_;
  Eigen::MatrixXd actions_;
};

/// "3-I": forward module 3 (1-based), reward module I (Roman, 1-based).
std::string lqr_module_label(int forward, int reward);

}  // namespace mosaic
