// The episode-aware batch fit (LocalModelBank::fit_episodes) and its E-step,
// each episode tied to one group of modules (episode_group_posterior): the
// temporal continuity of Eqs 4-5 / 14-15 over a whole episode.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "mosaic/core/forward_module_bank.hpp"
#include "mosaic/core/responsibility.hpp"

using namespace mosaic;

namespace {

// Brute force over every module path of the episode that stays in one group:
// p(path) = (1/G) prod_t (1/P) e_t(m_t), all m_t in the same group.
void brute_force(const Eigen::MatrixXd& log_e, int P, Eigen::MatrixXd& posterior, double& log_p) {
  const int M = static_cast<int>(log_e.rows()), T = static_cast<int>(log_e.cols()), G = M / P;
  posterior.setZero(M, T);
  double total = 0.0;
  int paths = 1;
  for (int t = 0; t < T; ++t) paths *= P;
  std::vector<int> path(T);
  for (int g = 0; g < G; ++g)
    for (int n = 0; n < paths; ++n) {
      int code = n;
      double p = 1.0 / G;
      for (int t = 0; t < T; ++t) {
        path[t] = g * P + code % P;
        code /= P;
        p *= std::exp(log_e(path[t], t)) / P;
      }
      total += p;
      for (int t = 0; t < T; ++t) posterior(path[t], t) += p;
    }
  posterior /= total;
  log_p = std::log(total);
}

}  // namespace

TEST(EpisodeGroupPosterior, MatchesBruteForceOverEveryPathInsideAGroup) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 2.0);
  for (const auto [M, P] : {std::pair{2, 1}, std::pair{4, 2}, std::pair{6, 3}, std::pair{6, 2}}) {
    Eigen::MatrixXd log_e(M, 5);
    for (int i = 0; i < log_e.size(); ++i) log_e.data()[i] = n(rng) - 40.0;  // far below 0: the scaling matters
    Eigen::MatrixXd got(M, 5), want;
    const double log_p = episode_group_posterior(log_e, P, got);
    double want_log_p = 0.0;
    brute_force(log_e, P, want, want_log_p);
    EXPECT_NEAR(log_p, want_log_p, 1e-9) << "M " << M << " P " << P;
    EXPECT_LT((got - want).cwiseAbs().maxCoeff(), 1e-12) << "M " << M << " P " << P;
    // Every step's responsibilities sum to 1; a group's share is the same at every step.
    for (int t = 0; t < 5; ++t) EXPECT_NEAR(got.col(t).sum(), 1.0, 1e-12);
    for (int g = 0; g < M / P; ++g)
      EXPECT_NEAR(got.block(g * P, 0, P, 1).sum(), got.block(g * P, 4, P, 1).sum(), 1e-12);
  }
}

TEST(EpisodeGroupPosterior, OneModulePerGroupIsOneModulePerEpisodeAndOneGroupIsBayesRulePerStep) {
  Eigen::MatrixXd log_e(3, 4);
  log_e << -1, -2, -0.5, -3,  //
      -2, -1, -2.5, -0.1,     //
      -3, -3, -1.0, -2;
  Eigen::MatrixXd got(3, 4);
  // P = 1: the episode's module, weighted by its summed log evidence (Eq 15 with alpha = 1).
  episode_group_posterior(log_e, 1, got);
  Eigen::VectorXd whole(3);
  normalize_log_weights(log_e.rowwise().sum(), whole);
  for (int t = 0; t < 4; ++t) EXPECT_LT((got.col(t) - whole).cwiseAbs().maxCoeff(), 1e-12);
  // One group of three: each step is Bayes' rule alone (Eq 1 with a flat prior).
  const double log_p = episode_group_posterior(log_e, 3, got);
  double want_log_p = 0.0;
  for (int t = 0; t < 4; ++t) {
    Eigen::VectorXd p(3);
    want_log_p += normalize_log_weights(log_e.col(t), p) - std::log(3.0);
    EXPECT_LT((got.col(t) - p).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_NEAR(log_p, want_log_p, 1e-12);
  EXPECT_THROW(episode_group_posterior(log_e, 2, got), std::invalid_argument);
}

namespace {

// Two dynamics switched in episodes of `length` steps over the same states:
// y = [x1, k_g sin(x0) - 0.1 x1 + u] (a pendulum whose gravity gain is k_0 or
// k_1). Returns the data and each sample's dynamics.
TransitionData switched_episodes(int episodes, int length, double k0, double k1, std::mt19937_64& rng,
                                 std::vector<int>& label) {
  std::uniform_real_distribution<double> th(-std::numbers::pi, std::numbers::pi), om(-6, 6), T(-5, 5);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::bernoulli_distribution windy(0.5);
  const int n = episodes * length;
  TransitionData d;
  d.X.resize(2, n);
  d.U.resize(1, n);
  d.Y.resize(2, n);
  label.assign(n, 0);
  for (int e = 0; e < episodes; ++e) {
    d.trial_start.push_back(e * length);
    const int g = windy(rng) ? 1 : 0;
    const double k = g ? k1 : k0;
    for (int s = 0; s < length; ++s) {
      const int t = e * length + s;
      d.X.col(t) << th(rng), om(rng);  // the same state distribution under both dynamics
      d.U(0, t) = T(rng);
      d.Y.col(t) << d.X(1, t), k * std::sin(d.X(0, t)) - 0.1 * d.X(1, t) + d.U(0, t) + noise(rng);
      label[t] = g;
    }
  }
  return d;
}

Eigen::MatrixXd mean_by(const Eigen::MatrixXd& lambda, const std::vector<int>& label) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(2, lambda.rows());
  Eigen::Vector2d count = Eigen::Vector2d::Zero();
  for (Eigen::Index t = 0; t < lambda.cols(); ++t) {
    m.row(label[t]) += lambda.col(t).transpose();
    count[label[t]] += 1;
  }
  m.row(0) /= count[0];
  m.row(1) /= count[1];
  return m;
}

ForwardModuleBankParams params(int modules, int groups) {
  ForwardModuleBankParams p;
  p.bank.modules = modules;
  p.bank.responsibility = {4.0, 0.001, 0.05};
  p.bank.spatial_dims = {0};
  p.bank.features = {{0, 1}, 1, true};
  p.bank.episode_groups = groups;
  return p;
}

}  // namespace

TEST(EpisodeFit, TwoLinearSystemsInLongEpisodesAreRecoveredAndSeparated) {
  // Linear systems: y1 = k_g x0 (|x0| small, sin x0 ~ x0 is not used: the
  // target is exactly linear), one module per system, no spatial split.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> pos(-1, 1), vel(-2, 2), T(-5, 5);
  std::normal_distribution<double> noise(0.0, 0.05);
  const int episodes = 60, length = 20, n = episodes * length;
  TransitionData d;
  d.X.resize(2, n);
  d.U.resize(1, n);
  d.Y.resize(2, n);
  std::vector<int> label(n);
  const double k[2] = {2.0, 3.5};
  for (int e = 0; e < episodes; ++e) {
    d.trial_start.push_back(e * length);
    const int g = (e * 7) % 3 == 0 ? 1 : 0;  // uneven groups, interleaved
    for (int s = 0; s < length; ++s) {
      const int t = e * length + s;
      d.X.col(t) << pos(rng), vel(rng);
      d.U(0, t) = T(rng);
      d.Y.col(t) << d.X(1, t), k[g] * d.X(0, t) - 0.2 * d.X(1, t) + 0.5 * d.U(0, t) + noise(rng);
      label[t] = g;
    }
  }
  auto p = params(2, 2);
  p.bank.spatial_dims = {};
  p.bank.responsibility.variance = 1.0;
  ForwardModuleBank bank(StateSpace{{false, false}}, 1, p);
  Eigen::MatrixXd lambda;
  bank.fit(d, 20, 2, rng, &lambda);
  const Eigen::MatrixXd mean = mean_by(lambda, label);
  // Group 0 (the lower gain) is module 0.
  EXPECT_GT(mean(0, 0), 0.99) << mean;
  EXPECT_GT(mean(1, 1), 0.99) << mean;
  for (int g = 0; g < 2; ++g) {
    const auto r = bank.report(g);
    EXPECT_NEAR(r.A(1, 0), k[g], 0.02) << "module " << g;
    EXPECT_NEAR(r.A(1, 1), -0.2, 0.02);
    EXPECT_NEAR(r.B(1, 0), 0.5, 0.01);
    EXPECT_NEAR(r.A(0, 1), 1.0, 1e-6);
  }
  // The learned sigma_m^2 is the noise variance (0.05^2) of the system each module took.
  EXPECT_NEAR(bank.bank().fitted_variance()[0], 0.0025, 0.0005);
  EXPECT_NEAR(bank.bank().fitted_variance()[1], 0.0025, 0.0005);
  // Every episode's group is its dynamics.
  for (int e = 0; e < episodes; ++e) EXPECT_EQ(bank.bank().episode_group()[e], label[e * length]) << e;
}

TEST(EpisodeFit, OverlappingNonlinearDynamicsSplitByDynamicsNotByAngle) {
  // Four linear modules on a periodic angle, two dynamics (gain 9.81 or
  // 14.81 on sin theta, as F_nowind and F_wind): the random-start EM splits
  // by angle (each module serves both dynamics); the episode fit gives two
  // modules per dynamics.
  std::mt19937_64 rng(11);
  std::vector<int> label;
  const TransitionData d = switched_episodes(300, 20, 9.81, 14.81, rng, label);
  const StateSpace space{{true, false}};
  ForwardModuleBank plain(space, 1, params(4, 0)), episodic(space, 1, params(4, 2));
  Eigen::MatrixXd l_plain, l_episodic;
  std::mt19937_64 rng_a(5), rng_b(5);
  plain.fit(d, 20, 2, rng_a, &l_plain);
  episodic.fit(d, 20, 2, rng_b, &l_episodic);
  const Eigen::MatrixXd m_plain = mean_by(l_plain, label), m_episodic = mean_by(l_episodic, label);
  // Modules 0, 1 (the lower gain group) carry F_k0, modules 2, 3 carry F_k1.
  EXPECT_GT(m_episodic(0, 0) + m_episodic(0, 1), 0.9) << m_episodic;
  EXPECT_GT(m_episodic(1, 2) + m_episodic(1, 3), 0.9) << m_episodic;
  // Within a group the two modules split the circle: one about upright (cos > 0), one hanging.
  for (int m = 0; m < 4; ++m) {
    const double centre = episodic.report(m).centre[0];
    EXPECT_EQ(std::cos(centre) > 0, m % 2 == 0) << "module " << m << " centre " << centre;
  }
  // The plain EM has no pair of modules carrying 0.9 of one dynamics and little of the other.
  int plain_pairs = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b)
      plain_pairs += m_plain(0, a) + m_plain(0, b) > 0.9 && m_plain(1, a) + m_plain(1, b) < 0.1;
  EXPECT_EQ(plain_pairs, 0) << m_plain;
}

TEST(EpisodeFit, RejectsGroupsThatDoNotDivideTheModules) {
  const StateSpace space{{true, false}};
  EXPECT_THROW(ForwardModuleBank(space, 1, params(4, 3)), std::invalid_argument);
  EXPECT_THROW(ForwardModuleBank(space, 1, params(4, 1)), std::invalid_argument);
  auto p = params(4, 2);
  p.bank.spatial_dims = {};
  EXPECT_THROW(ForwardModuleBank(space, 1, p), std::invalid_argument);
}
