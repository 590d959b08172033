// RL modules derived analytically for the walker (rl/lqr.hpp, Section 4), the
// conversion of reward and forward modules into LQR terms, and selection of
// the matching module through the arbiter (Eqs 17-24, 28, 29).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "walker_agent.hpp"
#include "walker_experiment.hpp"
#include "mosaic/core/lqr.hpp"

using namespace mosaic;

namespace {

AffineModel random_model(std::mt19937_64& rng, int n, int m) {
  std::normal_distribution<double> g(0.0, 1.0);
  AffineModel a{Eigen::MatrixXd(n, n), Eigen::MatrixXd(n, m), Eigen::VectorXd(n)};
  for (int i = 0; i < n; ++i) {
    a.c[i] = g(rng);
    for (int j = 0; j < n; ++j) a.A(i, j) = g(rng);
    for (int j = 0; j < m; ++j) a.B(i, j) = g(rng);
  }
  return a;
}

QuadraticReward random_reward(std::mt19937_64& rng, int n) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd L(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) L(i, j) = g(rng);
  QuadraticReward r;
  r.Q = L * L.transpose() / n;
  r.q = Eigen::VectorXd(n);
  for (int i = 0; i < n; ++i) r.q[i] = g(rng);
  r.r0 = g(rng);
  r.action_cost = 0.1;
  return r;
}

double reward_of(const QuadraticReward& r, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
  return -x.dot(r.Q * x) + 2 * r.q.dot(x) + r.r0 - 0.5 * r.action_cost * u.squaredNorm();
}

}  // namespace

TEST(Lqr, ScalarSolutionIsTheClosedForm) {
  // n = m = 1: 2 (a - 1/2tau) P + Q - (2/c) b^2 P^2 = 0, the positive root.
  const double a = 0.7, b = 2.0, Q = 1.5, c = 0.1, tau = 0.5;
  const AffineModel m{Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b), Eigen::VectorXd::Zero(1)};
  QuadraticReward r{Eigen::MatrixXd::Constant(1, 1, Q), Eigen::VectorXd::Zero(1), 0.0, c};
  const QuadraticValue V = solve_discounted_lqr(m, r, tau);
  const double at = a - 0.5 / tau, g = 2.0 / c * b * b;
  EXPECT_NEAR(V.P(0, 0), (at + std::sqrt(at * at + g * Q)) / g, 1e-12);
}

TEST(Lqr, SolutionSatisfiesTheRiccatiAndHjbEquations) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 4, mu = 1 + trial % 2;
    const AffineModel m = random_model(rng, n, mu);
    const QuadraticReward r = random_reward(rng, n);
    const double tau = 0.2 + 0.1 * trial;
    const QuadraticValue V = solve_discounted_lqr(m, r, tau);
    const double scale = std::max({1.0, V.P.cwiseAbs().maxCoeff(), r.Q.cwiseAbs().maxCoeff()});
    EXPECT_LT(riccati_residual(m, r, tau, V.P), 1e-9 * scale) << "trial " << trial;
    // HJB at random states: V/tau = max_u r + dV/dx (A x + B u + c), attained by Eq 28.
    std::normal_distribution<double> g(0.0, 1.0);
    for (int s = 0; s < 5; ++s) {
      Eigen::VectorXd x(n);
      for (int i = 0; i < n; ++i) x[i] = g(rng);
      const Eigen::VectorXd dV = V.gradient(x);
      const Eigen::VectorXd u = m.B.transpose() * dV / r.action_cost;  // Eq 28, unclipped
      const double rhs = reward_of(r, x, u) + dV.dot(m.A * x + m.B * u + m.c);
      EXPECT_NEAR(V.value(x) / tau, rhs, 1e-7 * std::max(1.0, std::abs(rhs))) << "trial " << trial;
      // Any other action does worse (the greedy action is the argmax).
      const Eigen::VectorXd u2 = u + Eigen::VectorXd::Constant(mu, 0.1);
      EXPECT_LT(reward_of(r, x, u2) + dV.dot(m.A * x + m.B * u2 + m.c), rhs);
    }
    // The closed loop with the discount is stable: A - G P - I/2tau Hurwitz.
    const Eigen::MatrixXd Acl = m.A - (2.0 / r.action_cost) * m.B * m.B.transpose() * V.P -
                                Eigen::MatrixXd::Identity(n, n) / (2 * tau);
    EXPECT_LT(Acl.eigenvalues().real().maxCoeff(), 0.0);
  }
}

TEST(Lqr, UnstabilisablePairAndIndefiniteQAreErrors) {
  // An unstable mode (a = 3 > 1/2tau) with no input is not stabilisable.
  AffineModel m{Eigen::MatrixXd::Identity(2, 2) * 3.0, Eigen::MatrixXd::Zero(2, 1), Eigen::VectorXd::Zero(2)};
  m.B(0, 0) = 1.0;
  QuadraticReward r{Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Zero(2), 0.0, 0.1};
  EXPECT_THROW(solve_discounted_lqr(m, r, 1.0), LqrError);
  m.B(1, 0) = 1.0;
  m.A(1, 1) = -1.0;
  EXPECT_NO_THROW(solve_discounted_lqr(m, r, 1.0));
  r.Q(1, 1) = -1.0;
  EXPECT_THROW(solve_discounted_lqr(m, r, 1.0), LqrError);
  const Eigen::MatrixXd P = psd_projection(r.Q, 1e-6);
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues().minCoeff(), 1e-6 - 1e-15);
}

TEST(Lqr, ConversionsReproduceTheBanksPredictions) {
  // quadratic_reward / affine_model must reproduce what the banks predict.
  WalkerExperimentConfig c;
  RewardModuleBank reward(walker_state_space(), 1, c.reward);
  ForwardModuleBank forward(walker_state_space(), 1, c.forward);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  // Reward module: W over z = [1, d0, d1, d0^2, d0 d1, d1^2]; no spatial prior.
  Eigen::MatrixXd Wr(1, 6);
  Wr << 0.3, 0.5, -0.2, -1.1, 0.4, -0.7;
  reward.bank_for_test().set_module(0, Eigen::VectorXd(0), Eigen::MatrixXd(0, 0), Wr);
  // Forward module: spatial centre on the angles.
  Eigen::MatrixXd Wf(4, 6);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 6; ++j) Wf(i, j) = g(rng);
  forward.bank_for_test().set_module(0, Eigen::Vector2d(0.1, -0.2), Eigen::Matrix2d::Identity() * 0.01, Wf);
  const QuadraticReward q = quadratic_reward(reward, 0, c.task.action_cost);
  const AffineModel a = affine_model(forward, 0);
  Eigen::MatrixXd Yr(1, 2), Yf(4, 20);
  for (int s = 0; s < 10; ++s) {
    Eigen::Vector4d x;
    for (int i = 0; i < 4; ++i) x[i] = 0.3 * g(rng);
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 0.02 * g(rng));
    reward.bank().predict(x, u, Yr);
    EXPECT_NEAR(-x.dot(q.Q * x) + 2 * q.q.dot(x) + q.r0, Yr(0, 0), 1e-12);  // the state part (Eq 3)
    forward.bank().predict(x, u, Yf);
    EXPECT_LT((a.A * x + a.B * u + a.c - Yf.col(0)).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Lqr, ArbiterPicksTheModuleWhoseModelMatchesTheData) {
  // Three linear forward models, one quadratic reward; the data come from
  // model 1. The forward bank finds model 1 (Eqs 11-15) and the TD errors
  // (Eq 20) of the RL module derived from it are smallest, so the arbiter
  // (Eqs 17-24) gives it the responsibility.
  WalkerExperimentConfig c;
  c.reward.bank.modules = 1;
  c.forward.bank.modules = 3;
  c.forward.bank.spatial_dims.clear();
  c.forward.bank.responsibility.variance = 0.05;
  // sigma_c^2 on the scale of these TD errors (1e-3 to 5e-2 for the wrong
  // modules here); Section 3.2's 0.15 would need many seconds to decide.
  c.arbiter.responsibility.variance = 1e-3;
  c.propagate();
  RewardModuleBank reward(walker_state_space(), 1, c.reward);
  ForwardModuleBank forward(walker_state_space(), 1, c.forward);
  Eigen::MatrixXd Wr = Eigen::MatrixXd::Zero(1, 6);
  Wr(0, 3) = -1.0;  // -theta_L^2 - theta_R^2
  Wr(0, 5) = -1.0;
  reward.bank_for_test().set_module(0, Eigen::VectorXd(0), Eigen::MatrixXd(0, 0), Wr);
  std::vector<AffineModel> models;
  for (int i = 0; i < 3; ++i) {
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(4, 6);
    W(0, 3) = 1.0;  // theta_dot integrates
    W(1, 4) = 1.0;
    W(2, 1) = -4.0 + 3.0 * i;  // stiffness differs: -4, -1, +2
    W(3, 2) = -2.0 - 2.0 * i;
    W(2, 5) = 1.0 - 1.5 * i;   // input gain differs: 1, -0.5, -2
    W(3, 5) = -1.0 + 0.8 * i;
    W(2, 3) = -0.5;            // damping
    W(3, 4) = -0.5;
    forward.bank_for_test().set_module(i, Eigen::VectorXd(0), Eigen::MatrixXd(0, 0), W);
    models.push_back(affine_model(forward, i));
  }
  LqrDerivation d;
  d.tau = 1.0;
  d.action_cost = c.task.action_cost;
  d.action_limit = 100.0;
  WalkerAgent agent(c.plant.dt, c.arbiter, reward, forward, derive_lqr_modules(reward, forward, d));
  ASSERT_EQ(agent.rl_modules(), 3);
  const int truth = 1;
  Eigen::Vector4d x(0.4, -0.3, 0.0, 0.0);
  WalkerObservation o;
  agent.begin_trial();
  double lambda_truth = 0.0;
  for (int k = 0; k < 200; ++k) {
    o.x = x;
    const double u = agent.step(o);
    if (k >= 100) lambda_truth += agent.rl_responsibility()[truth] / 100.0;
    const Eigen::VectorXd uu = Eigen::VectorXd::Constant(1, u);
    const Eigen::Vector4d xn = x + c.plant.dt * (models[truth].A * x + models[truth].B * uu + models[truth].c);
    o.has_transition = true;
    o.x_prev = x;
    o.u_prev = Eigen::VectorXd::Constant(1, u);
    o.r_prev = -x[0] * x[0] - x[1] * x[1] - 0.5 * c.task.action_cost * u * u;
    x = xn;
  }
  EXPECT_GT(agent.forward_responsibility()[truth], 0.99);
  EXPECT_GT(lambda_truth, 0.9) << "mean lambda_c of the matching RL module over the last 100 steps";
}

TEST(Lqr, ModulesCarryingAShareCountsLargestFirst) {
  EXPECT_EQ(modules_carrying({0.5, 0.0, 0.3, 0.2}, 0.95), 3);
  EXPECT_EQ(modules_carrying({0.96, 0.02, 0.02}, 0.95), 1);
  EXPECT_EQ(modules_carrying({0.0, 0.0}, 0.95), 0);
}

TEST(WalkerRun, ShortSeededRunIsDeterministic) {
  WalkerExperimentConfig c;
  c.trials = 2;
  c.task.trial_seconds = 1.0;
  WalkerPretraining p{30, 0.5, 0.05, 0.6, 3.0, 6.0, 4, 1};
  const WalkerSeedResult a = run_walker_seed(c, p, 3), b = run_walker_seed(c, p, 3);
  ASSERT_EQ(a.trials.size(), 2u);
  EXPECT_EQ(a.modules.rl.modules(), 40);
  EXPECT_GT(a.modules.samples, 100);
  for (size_t t = 0; t < a.trials.size(); ++t) {
    EXPECT_EQ(a.trials[t].steps, b.trials[t].steps);
    EXPECT_EQ(a.trials[t].seconds, b.trials[t].seconds);
    EXPECT_EQ(a.trials[t].cumulative_reward, b.trials[t].cumulative_reward);
    EXPECT_EQ(a.trials[t].sum_lambda_c, b.trials[t].sum_lambda_c);
    double total = 0;
    for (double v : a.trials[t].sum_lambda_c) total += v;
    EXPECT_NEAR(total, a.trials[t].seconds / c.plant.dt, 1e-6);  // lambda_c sums to 1 each step
  }
  ASSERT_FALSE(a.trajectory.empty());
  EXPECT_EQ(a.trajectory.front().lambda_c.size(), 40);
  const WalkerSeedResult other = run_walker_seed(c, p, 4);
  EXPECT_NE(other.trials[0].cumulative_reward, a.trials[0].cumulative_reward);
}
