// Reward and forward module banks: Eqs 3, 8, 10, 13, 21, 22, 33, 34.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "mosaic/core/forward_module_bank.hpp"
#include "mosaic/core/reward_module_bank.hpp"

using namespace mosaic;
constexpr double pi = std::numbers::pi;

namespace {

RewardModuleBankParams reward_params(int modules) {
  RewardModuleBankParams p;
  p.bank.modules = modules;
  p.bank.responsibility = {0.01, 0.1, 0.05};
  p.bank.spatial_dims = {0};
  p.bank.features = {{0}, 2, false};
  p.action_cost = 0.001;
  return p;
}

ForwardModuleBankParams forward_params(int modules) {
  ForwardModuleBankParams p;
  p.bank.modules = modules;
  p.bank.responsibility = {0.05, 0.5, 0.05};
  p.bank.spatial_dims = {};
  p.bank.features = {{0, 1}, 1, true};
  return p;
}

}  // namespace

TEST(RewardModuleBank, EmRecoversAKnownQuadraticReward) {
  // Eq 33 with Q = 2, x^r = 0.5, q = 0.8, S(u) = 1/2 0.001 T^2, one module.
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> th(-1.5, 2.5), om(-3, 3), T(-10, 10);
  TransitionData d;
  const int n = 500;
  d.X.resize(2, n);
  d.U.resize(1, n);
  d.Y.resize(1, n);
  for (int i = 0; i < n; ++i) {
    d.X.col(i) << th(rng), om(rng);
    d.U(0, i) = T(rng);
    d.Y(0, i) = -0.5 * 2.0 * std::pow(d.X(0, i) - 0.5, 2) + 0.8 - 0.5 * 0.001 * d.U(0, i) * d.U(0, i);
  }
  d.trial_start = {0};
  RewardModuleBank bank(StateSpace{{true, false}}, 1, reward_params(1));
  bank.fit(d, 5, 1, rng, nullptr);
  const auto rep = bank.report(0);
  EXPECT_NEAR(rep.Q, 2.0, 1e-6);
  EXPECT_NEAR(rep.q, 0.8, 1e-6);
  EXPECT_NEAR(rep.vertex, 0.5, 1e-6);
  // Eq 3 / 21 after observing: r_hat equals r for a perfect model.
  Eigen::VectorXd u(1);
  u << 3.0;
  bank.observe(Eigen::Vector2d(0.1, 0.0), u, -0.16 + 0.8 - 0.0045);
  EXPECT_NEAR(bank.reward_estimate(), -0.16 + 0.8 - 0.0045, 1e-6);
}

TEST(RewardModuleBank, EmSeparatesTwoRewardFunctionsByTrial) {
  // Two quadratics with the same support but different peaks, each trial from
  // one of them: temporal continuity lets EM assign whole trials (Eqs 4-5, 7-9).
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> th(-1.0, 1.0);
  TransitionData d;
  const int trials = 40, len = 20, n = trials * len;
  d.X.resize(2, n);
  d.U = Eigen::MatrixXd::Zero(1, n);
  d.Y.resize(1, n);
  for (int t = 0; t < trials; ++t) {
    d.trial_start.push_back(t * len);
    const double peak = (t % 2) ? 0.5 : -0.5;
    for (int k = 0; k < len; ++k) {
      const int i = t * len + k;
      d.X.col(i) << th(rng), 0.0;
      d.Y(0, i) = 1.0 - std::pow(d.X(0, i) - peak, 2);
    }
  }
  auto p = reward_params(2);
  p.bank.spatial_dims = {};
  p.bank.responsibility.alpha = 0.9;
  RewardModuleBank bank(StateSpace{{true, false}}, 1, p);
  Eigen::MatrixXd lambda;
  bank.fit(d, 30, 4, rng, &lambda);
  std::vector<double> vertices = {bank.report(0).vertex, bank.report(1).vertex};
  std::sort(vertices.begin(), vertices.end());
  EXPECT_NEAR(vertices[0], -0.5, 0.02);
  EXPECT_NEAR(vertices[1], 0.5, 0.02);
}

TEST(ForwardModuleBank, EmRecoversKnownLinearDynamics) {
  // Eq 34: xdot = A x + B u + c, exactly linear, one module.
  Eigen::Matrix2d A;
  A << 0.0, 1.0, -4.0, -0.3;
  const Eigen::Vector2d B(0.0, 2.0), c(0.1, -0.5);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> s(-2, 2);
  TransitionData d;
  const int n = 300;
  d.X.resize(2, n);
  d.U.resize(1, n);
  d.Y.resize(2, n);
  for (int i = 0; i < n; ++i) {
    d.X.col(i) << s(rng), s(rng);
    d.U(0, i) = s(rng);
    d.Y.col(i) = A * d.X.col(i) + B * d.U(0, i) + c;
  }
  d.trial_start = {0};
  ForwardModuleBank bank(StateSpace{{false, false}}, 1, forward_params(1));
  bank.fit(d, 3, 1, rng, nullptr);
  const auto rep = bank.report(0);
  EXPECT_LT((rep.A - A).norm(), 1e-6);
  EXPECT_LT((rep.B - B).norm(), 1e-6);
  EXPECT_LT((rep.c - c).norm(), 1e-6);
  // Eq 28 needs d xdot_hat / d u = sum_i w_i B_i.
  EXPECT_LT((bank.input_jacobian(Eigen::VectorXd::Ones(1)) - B).norm(), 1e-6);
}

TEST(ForwardModuleBank, PosteriorPicksTheModuleThatPredicts) {
  // Two known models; data from the second: lambda^f -> module 1, and the
  // mixed prediction (Eq 22) equals that module's prediction.
  ForwardModuleBank bank(StateSpace{{false, false}}, 1, forward_params(2));
  Eigen::MatrixXd W0 = Eigen::MatrixXd::Zero(2, 4), W1 = Eigen::MatrixXd::Zero(2, 4);
  // z = [1, x0, x1, u]
  W0 << 0, 0, 1, 0, 0, -9.81, -0.1, 1;
  W1 << 0, 0, 1, 0, 0, -14.81, -0.1, 1;
  bank.bank_for_test().set_module(0, Eigen::VectorXd(), Eigen::MatrixXd(), W0);
  bank.bank_for_test().set_module(1, Eigen::VectorXd(), Eigen::MatrixXd(), W1);
  Eigen::VectorXd u(1);
  u << 0.5;
  const Eigen::Vector2d x(0.3, 1.0);
  const Eigen::Vector2d xdot = W1 * (Eigen::Vector4d() << 1, x[0], x[1], u[0]).finished();
  for (int k = 0; k < 5; ++k) bank.observe(x, u, xdot);
  EXPECT_GT(bank.signal().responsibility()[1], 0.999);
  EXPECT_LT((bank.prediction() - xdot).norm(), 1e-3);
}

TEST(LocalModelBank, OnlineRuleTracksANewModel) {
  // Eq 10: with eta > 0 the running statistics forget the old data at rate
  // (1 - eta) per step and W follows the data it now sees.
  auto p = forward_params(1);
  p.bank.online_learning_rate = 0.05;
  ForwardModuleBank bank(StateSpace{{false, false}}, 1, p);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> s(-2, 2);
  Eigen::MatrixXd Wtrue(2, 4);
  Wtrue << 0.2, 0, 1, 0, 0.3, -6.0, -0.2, 1.5;
  Eigen::VectorXd u(1);
  for (int t = 0; t < 2000; ++t) {
    const Eigen::Vector2d x(s(rng), s(rng));
    u << s(rng);
    const Eigen::Vector2d y = Wtrue * (Eigen::Vector4d() << 1, x[0], x[1], u[0]).finished();
    bank.observe(x, u, y);
  }
  EXPECT_LT((bank.bank().weights(0) - Wtrue).norm(), 1e-3);
}

TEST(LocalModelBank, OnlineRuleTracksANewModelAtSizesKnownOnlyAtRunTime) {
  // Eq 10 as above in a bank whose sizes are not among those compiled in
  // (3-D state: p = 5 features, q = 3 outputs; the pendulum's are p = 3,
  // q = 1 and p = 4, q = 2), so the run-time path does the sums and the solve.
  auto p = forward_params(1);
  p.bank.features = {{0, 1, 2}, 1, true};
  p.bank.online_learning_rate = 0.05;
  ForwardModuleBank bank(StateSpace{{false, false, false}}, 1, p);
  ASSERT_EQ(bank.bank().feature_dim(), 5);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> s(-2, 2);
  Eigen::MatrixXd Wtrue(3, 5);
  Wtrue << 0.2, 0, 1, 0, 0, 0.3, -6.0, -0.2, 0.5, 1.5, -0.1, 0.4, 0, -2.0, 0.7;
  Eigen::VectorXd u(1), z(5);
  for (int t = 0; t < 2000; ++t) {
    const Eigen::Vector3d x(s(rng), s(rng), s(rng));
    u << s(rng);
    z << 1, x[0], x[1], x[2], u[0];
    bank.observe(x, u, Wtrue * z);
  }
  EXPECT_LT((bank.bank().weights(0) - Wtrue).norm(), 1e-3);
}

TEST(LocalModelBank, FeaturesOfACoordinateOutsideTheStateAreRejected) {
  LocalModelBankParams p;
  p.features = {{0, 2}, 1, false};
  try {
    LocalModelBank bank(StateSpace{{true, false}}, 1, 0, p);
    FAIL() << "a feature of coordinate 2 in a 2-D state was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("state coordinate 2 of a 2-dimensional state"), std::string::npos) << e.what();
  }
}

TEST(LocalModelBank, OnlineSolveOfEq8HoldsForEveryModuleOfAPartLane) {
  // The on-line Eq 8 solve runs four modules side by side, with a dummy
  // system in the lanes past the last module (3 modules: one such lane; 5:
  // a second group with three). Every module's W must still solve its own
  // W (<z z^T> + ridge I) = <y z^T> from its own Eq 10 statistics.
  for (int modules : {3, 5}) {
    auto p = forward_params(modules);
    p.bank.online_learning_rate = 0.05;
    ForwardModuleBank bank(StateSpace{{false, false}}, 1, p);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> s(-2, 2);
    for (int m = 0; m < modules; ++m) {  // distinct modules, so each lane has its own responsibility
      Eigen::MatrixXd W = Eigen::MatrixXd::Zero(2, 4);
      W(1, 1) = -1.0 - m;
      bank.bank_for_test().set_module(m, Eigen::VectorXd(), Eigen::MatrixXd(), W);
    }
    Eigen::VectorXd u(1);
    for (int t = 0; t < 50; ++t) {
      const Eigen::Vector2d x(s(rng), s(rng));
      u << s(rng);
      bank.observe(x, u, Eigen::Vector2d(s(rng), s(rng)));
    }
    for (int m = 0; m < modules; ++m) {
      const auto st = bank.bank().module_state(m);
      const Eigen::MatrixXd Szz = st.Szz.selfadjointView<Eigen::Lower>();  // lower triangle current
      const Eigen::MatrixXd A = Szz + p.bank.ridge * Eigen::MatrixXd::Identity(Szz.rows(), Szz.cols());
      const Eigen::MatrixXd W = A.llt().solve(st.Syz.transpose()).transpose();
      ASSERT_TRUE(st.W.allFinite()) << modules << " modules, module " << m;
      EXPECT_LT((st.W - W).norm(), 1e-9 * (1.0 + W.norm())) << modules << " modules, module " << m;
    }
  }
}
