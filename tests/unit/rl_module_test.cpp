// NGNet value functions and the RL module bank: Eqs 20, 25-28.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "mosaic/core/rl_module_bank.hpp"

using namespace mosaic;
constexpr double pi = std::numbers::pi;

namespace {

RLModuleBankParams params(int K) {
  RLModuleBankParams p;
  p.modules = K;
  p.tau = 1.0;
  p.learning_rate = 0.5;
  p.initial_weight_std = 0.3;
  return p;
}

double value_at(const NGNet2D& net, const Eigen::MatrixXd& W, const Eigen::Vector2d& x) {
  NGNetBasis b;
  net.evaluate(x, b);
  return NGNet2D::value(W, b);
}

}  // namespace

TEST(NGNet, BasisIsNormalisedAndPeriodicInTheta) {
  NGNet2D net{NGNetGrid{}};
  EXPECT_EQ(net.parameters(), 225);
  std::mt19937_64 rng(1);
  Eigen::MatrixXd W = Eigen::MatrixXd::Random(15, 15);
  NGNetBasis b;
  for (const Eigen::Vector2d x : {Eigen::Vector2d(0.1, 2.0), Eigen::Vector2d(-3.1, -8.0), Eigen::Vector2d(3.0, 9.0)}) {
    net.evaluate(x, b);
    EXPECT_NEAR(b.a.sum() * b.c.sum(), 1.0, 1e-12);
    EXPECT_NEAR(value_at(net, W, x), value_at(net, W, Eigen::Vector2d(x[0] + 2 * pi, x[1])), 1e-12);
  }
}

TEST(NGNet, GradientMatchesFiniteDifferences) {
  NGNet2D net{NGNetGrid{}};
  Eigen::MatrixXd W = Eigen::MatrixXd::Random(15, 15);
  NGNetBasis b;
  const double h = 1e-6;
  for (const Eigen::Vector2d x : {Eigen::Vector2d(0.3, 1.0), Eigen::Vector2d(-3.0, -4.0), Eigen::Vector2d(3.13, 0.0)}) {
    net.evaluate(x, b);
    const Eigen::Vector2d g = NGNet2D::gradient(W, b);
    for (int d = 0; d < 2; ++d) {
      Eigen::Vector2d e = Eigen::Vector2d::Zero();
      e[d] = h;
      const double fd = (value_at(net, W, x + e) - value_at(net, W, x - e)) / (2 * h);
      EXPECT_NEAR(g[d], fd, 1e-6);
    }
  }
}

TEST(RLModuleBank, TdErrorIsEq20) {
  std::mt19937_64 rng(2);
  RLModuleBank bank(params(3), rng);
  const Eigen::Vector2d x(0.7, -2.0), xdot(-2.0, 3.5);
  const double r_hat = 0.4;
  const auto& delta = bank.td_errors(x, r_hat, xdot);
  for (int k = 0; k < 3; ++k) {
    const double V = bank.value(k, x);
    const Eigen::Vector2d dV = bank.value_gradient(k, x);
    EXPECT_NEAR(delta[k], r_hat - V / 1.0 + dV.dot(xdot), 1e-12);
  }
}

TEST(RLModuleBank, LearningIsGradientDescentOnEq25) {
  // Eqs 25-27: W <- W - eta dt lambda delta d delta / d W. Check the step
  // against a finite-difference gradient of D = 1/2 lambda delta^2 in every
  // weight, with a per-module xdot_hat (MMRL) to cover that path too.
  std::mt19937_64 rng(3);
  auto p = params(2);
  RLModuleBank bank(p, rng);
  const Eigen::Vector2d x(-1.2, 3.0);
  Eigen::MatrixXd xdot(2, 2);
  xdot << 3.0, -1.0, -6.0, 2.0;
  const double r_hat = -0.3;
  const Eigen::Vector2d lambda(0.7, 0.3);
  const std::vector<Eigen::MatrixXd> W0 = {bank.weights(0), bank.weights(1)};
  bank.td_errors(x, r_hat, xdot);
  bank.learn(lambda);
  const double h = 1e-6;
  for (int k = 0; k < 2; ++k) {
    auto D = [&](const Eigen::MatrixXd& W) {
      NGNetBasis b;
      bank.net().evaluate(x, b);
      const double delta = r_hat - NGNet2D::value(W, b) / p.tau + NGNet2D::gradient(W, b).dot(xdot.col(k));
      return 0.5 * lambda[k] * delta * delta;
    };
    double max_err = 0, max_step = 0;
    for (int i = 0; i < 15; ++i)
      for (int j = 0; j < 15; ++j) {
        Eigen::MatrixXd Wp = W0[k], Wm = W0[k];
        Wp(i, j) += h;
        Wm(i, j) -= h;
        const double grad = (D(Wp) - D(Wm)) / (2 * h);
        const double expected_step = -p.learning_rate * p.dt * grad;
        const double step = bank.weights(k)(i, j) - W0[k](i, j);
        max_err = std::max(max_err, std::abs(step - expected_step));
        max_step = std::max(max_step, std::abs(expected_step));
      }
    EXPECT_GT(max_step, 1e-4);
    EXPECT_LT(max_err, 1e-8 + 1e-5 * max_step);
  }
}

TEST(GreedyAction, EqualsTheClosedFormForQuadraticValueAndLinearModel) {
  // V = -1/2 x^T P x, xdot = A x + B u: Eq 28 gives u = B^T (-P x) / c, clipped.
  Eigen::Matrix2d P;
  P << 2.0, 0.5, 0.5, 1.0;
  const Eigen::Vector2d B(0.0, 1.0);
  const double c = 0.001;
  for (const Eigen::Vector2d x : {Eigen::Vector2d(0.001, -0.002), Eigen::Vector2d(0.5, 0.5)}) {
    const Eigen::Vector2d dV = -P * x;
    const double closed = std::clamp(B.dot(dV) / c, -10.0, 10.0);
    EXPECT_NEAR(greedy_action(dV, B, c, 10.0)[0], closed, 1e-12);
  }
  // Inside the box the action maximises r + dV/dx xdot = -1/2 c u^2 + dV B u.
  const Eigen::Vector2d dV(0.0, 0.004);
  const double u = greedy_action(dV, B, c, 10.0)[0];
  auto objective = [&](double v) { return -0.5 * c * v * v + dV.dot(B) * v; };
  EXPECT_NEAR(u, 4.0, 1e-12);
  EXPECT_GT(objective(u), objective(u + 1e-3));
  EXPECT_GT(objective(u), objective(u - 1e-3));
}

TEST(RLModuleBank, GreedyActionsUseEachModulesValueGradient) {
  std::mt19937_64 rng(4);
  auto p = params(3);
  p.initial_weight_std = 1e-3;
  RLModuleBank bank(p, rng);
  const Eigen::Vector2d x(0.2, 0.1), J(0.02, 0.9);
  const auto& u = bank.greedy_actions(x, Eigen::MatrixXd(J));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(u(0, k), greedy_action(bank.value_gradient(k, x), J, p.action_cost, 10.0)[0], 1e-12);
}

TEST(RLModuleBank, TerminalUpdateMovesValueTowardThePenalty) {
  std::mt19937_64 rng(5);
  auto p = params(1);
  p.initial_weight_std = 0.0;
  RLModuleBank bank(p, rng);
  const Eigen::Vector2d x(0.0, 9.5);
  bank.terminal_update(x, -1.0, 20, Eigen::VectorXd::Ones(1));
  EXPECT_LT(bank.value(0, x), -0.05);
}

TEST(RLModuleBank, TdErrorAfterLearningMatchesARecomputation) {
  // The bank carries W [c, c'] at the last action state through learn(); the
  // next TD error at that state must equal Eq 20 evaluated afresh.
  std::mt19937_64 rng(6);
  RLModuleBank bank(params(4), rng);
  const Eigen::Vector2d x0(0.4, 1.0), x1(0.55, 1.8), xdot(3.0, -2.0);
  bank.greedy_actions(x1, Eigen::MatrixXd(Eigen::Vector2d(0.0, 1.0)));
  bank.td_errors(x0, 0.2, xdot);
  bank.learn(Eigen::Vector4d(0.1, 0.2, 0.3, 0.4));
  const Eigen::VectorXd delta = bank.td_errors(x1, -0.1, xdot);
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(delta[k], -0.1 - bank.value(k, x1) + bank.value_gradient(k, x1).dot(xdot), 1e-12);
}

TEST(RLModuleBank, AnUpdateMadeInTheNextPassEqualsOneMadeAtOnce) {
  // learn() leaves Eq 27's update to the next pass over W (the next action's
  // projection makes it and projects in one go). Whatever reads the bank
  // next must see the updated weights: the same bits as a bank whose
  // weights are W - L c^T - R c'^T computed here, entry by entry.
  std::mt19937_64 rng(8);
  const auto p = params(3);
  RLModuleBank bank(p, rng);
  const Eigen::Vector2d x0(0.4, 1.0), x1(0.55, 1.8), x2(0.7, 2.1), xdot(3.0, -2.0);
  const Eigen::MatrixXd J = Eigen::Vector2d(0.0, 1.0);
  bank.greedy_actions(x0, J);
  bank.td_errors(x0, 0.2, xdot);
  const std::vector<Eigen::MatrixXd> W0 = bank.model();
  const Eigen::VectorXd delta = bank.last_td_errors();
  const Eigen::Vector3d lambda(0.2, 0.0, 0.8);  // module 1 takes no step
  bank.learn(lambda);
  NGNetBasis b;
  bank.net().evaluate(x0, b);
  std::vector<Eigen::MatrixXd> expected = W0;
  for (int k = 0; k < 3; ++k) {
    const double step = p.learning_rate * p.dt * lambda[k] * delta[k];
    if (step == 0.0) continue;
    const Eigen::VectorXd left = step * (-1.0 / p.tau * b.a + xdot[0] * b.da), right = (step * xdot[1]) * b.a;
    for (int j = 0; j < 15; ++j)
      for (int i = 0; i < 15; ++i) expected[k](i, j) -= left[i] * b.c[j] + right[i] * b.dc[j];
  }
  // A copy of the bank reads its weights at once; the bank itself projects first.
  RLModuleBank copy = bank;
  for (int k = 0; k < 3; ++k) EXPECT_EQ(copy.weights(k), expected[k]) << "module " << k;
  EXPECT_NE(expected[0], W0[0]);
  EXPECT_EQ(expected[1], W0[1]);
  const Eigen::MatrixXd actions = bank.greedy_actions(x1, J);
  RLModuleBank fresh = bank;
  fresh.set_model(expected);
  EXPECT_EQ(fresh.greedy_actions(x1, J), actions);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(bank.weights(k), expected[k]);
    EXPECT_EQ(bank.value(k, x2), fresh.value(k, x2));
  }
  // Learning twice without a projection between keeps both updates.
  bank.td_errors(x1, 0.1, xdot);
  bank.learn(lambda);
  bank.td_errors(x2, 0.1, xdot);
  bank.learn(lambda);
  fresh.td_errors(x1, 0.1, xdot);
  fresh.learn(lambda);
  const std::vector<Eigen::MatrixXd> after_one = fresh.model();
  fresh.td_errors(x2, 0.1, xdot);
  fresh.learn(lambda);
  EXPECT_EQ(bank.model(), fresh.model());
  EXPECT_NE(fresh.model()[0], after_one[0]);
}
