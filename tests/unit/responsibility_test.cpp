// Bayes' rule with priors in log space (Eqs 1-5, 11-15, 17-19, 23-24): the
// machinery all three banks share.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "mosaic/core/responsibility.hpp"

using namespace mosaic;

namespace {
double gauss(double sq, double var) { return std::exp(-0.5 * sq / var) / std::sqrt(2 * std::numbers::pi * var); }
}  // namespace

TEST(LogSumExp, NormalisesLikeSoftmax) {
  Eigen::VectorXd lw(3), p(3);
  lw << -1.0, 0.5, 2.0;
  const double lse = normalize_log_weights(lw, p);
  const double z = std::exp(-1.0) + std::exp(0.5) + std::exp(2.0);
  EXPECT_NEAR(lse, std::log(z), 1e-12);
  EXPECT_NEAR(p[0], std::exp(-1.0) / z, 1e-12);
  EXPECT_NEAR(p[2], std::exp(2.0) / z, 1e-12);
  EXPECT_NEAR(p.sum(), 1.0, 1e-15);
}

TEST(LogSumExp, StaysFiniteWhenEveryWeightUnderflows) {
  // exp(-1e6) is 0 in double: a linear-space softmax would give 0/0.
  Eigen::VectorXd lw(2), p(2);
  lw << -1e6, -1e6 - 2.0;
  normalize_log_weights(lw, p);
  ASSERT_TRUE(p.allFinite());
  EXPECT_NEAR(p[0], 1.0 / (1.0 + std::exp(-2.0)), 1e-12);
}

TEST(LogSumExp, FourEntriesTheBanksUseAndInPlace) {
  // Four entries (the size compiled in for the pendulum's banks): softmax,
  // a NaN and a -inf entry getting probability 0, the same numbers with the
  // weights normalised in place (log_w and p one vector) as into another.
  Eigen::VectorXd lw(4), p(4);
  lw << 0.3, std::numeric_limits<double>::quiet_NaN(), -2.0, -std::numeric_limits<double>::infinity();
  const double lse = normalize_log_weights(lw, p);
  const double z = std::exp(0.3) + std::exp(-2.0);
  EXPECT_NEAR(lse, std::log(z), 1e-12);
  EXPECT_NEAR(p[0], std::exp(0.3) / z, 1e-12);
  EXPECT_EQ(p[1], 0.0);
  EXPECT_NEAR(p[2], std::exp(-2.0) / z, 1e-12);
  EXPECT_EQ(p[3], 0.0);
  Eigen::VectorXd in_place = lw;
  EXPECT_EQ(normalize_log_weights(in_place, in_place), lse);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(in_place[i], p[i]) << i;
}

TEST(LogSumExp, AllImpossibleGivesUniform) {
  Eigen::VectorXd lw = Eigen::VectorXd::Constant(4, -std::numeric_limits<double>::infinity()), p(4);
  EXPECT_EQ(normalize_log_weights(lw, p), -std::numeric_limits<double>::infinity());
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(p[i], 0.25);
}

TEST(ResponsibilitySignal, PosteriorIsBayesWithTemporalAndExtraPrior) {
  const ResponsibilityParams params{0.15, 0.9, 0.05};
  ResponsibilitySignal s(3, params);
  Eigen::VectorXd e1(3), e2(3), extra(3);
  e1 << 0.1, 0.4, 0.9;
  e2 << 0.3, 0.05, 0.2;
  extra << std::log(0.2), std::log(0.5), std::log(0.3);
  s.observe(e1, Eigen::VectorXd());  // E(t1) = e1 (trial start: E = 0)
  const Eigen::VectorXd& lambda = s.observe(e2, extra);
  // Eq 1 in linear space: P(m) ∝ extra_m N(E_m(t1)) (Eq 4), lambda ∝ P(m) N(e2_m) (Eq 2).
  Eigen::VectorXd expect(3);
  for (int m = 0; m < 3; ++m) expect[m] = std::exp(extra[m]) * gauss(e1[m], 0.15) * gauss(e2[m], 0.15);
  expect /= expect.sum();
  for (int m = 0; m < 3; ++m) EXPECT_NEAR(lambda[m], expect[m], 1e-12);
  EXPECT_NEAR(lambda.sum(), 1.0, 1e-14);
  // The prior of the second step alone.
  Eigen::VectorXd prior(3);
  for (int m = 0; m < 3; ++m) prior[m] = std::exp(extra[m]) * gauss(e1[m], 0.15);
  prior /= prior.sum();
  for (int m = 0; m < 3; ++m) EXPECT_NEAR(s.last_prior()[m], prior[m], 1e-12);
  // log evidence: log sum_m P(m) p(e2 | m)
  double ev = 0;
  for (int m = 0; m < 3; ++m) ev += prior[m] * gauss(e2[m], 0.15);
  EXPECT_NEAR(s.log_evidence(), std::log(ev), 1e-12);
}

TEST(ResponsibilitySignal, LowPassedErrorFollowsEq5) {
  const ResponsibilityParams params{1.0, 0.9, 0.05};
  ResponsibilitySignal s(2, params);
  Eigen::VectorXd a(2), b(2), c(2);
  a << 1.0, 2.0;
  b << 0.5, 0.25;
  c << 3.0, 0.0;
  s.observe(a, Eigen::VectorXd());
  s.observe(b, Eigen::VectorXd());
  s.observe(c, Eigen::VectorXd());
  const double d = std::pow(0.9, 0.05);
  for (int m = 0; m < 2; ++m) EXPECT_NEAR(s.low_passed_error()[m], c[m] + d * (b[m] + d * a[m]), 1e-12);
  s.reset();
  EXPECT_EQ(s.low_passed_error().norm(), 0.0);
}

TEST(ResponsibilitySignal, HugeErrorsStayFiniteAndPickTheSmallest) {
  // sigma^2 = 0.15 with TD errors of 1e3: every linear-space likelihood is 0.
  ResponsibilitySignal s(4, {0.15, 0.9, 0.05});
  Eigen::VectorXd sq(4);
  sq << 1e6, 1e6 + 1.0, 2e6, 1e7;
  for (int t = 0; t < 50; ++t) s.observe(sq, Eigen::VectorXd());
  const auto& l = s.responsibility();
  ASSERT_TRUE(l.allFinite());
  EXPECT_NEAR(l.sum(), 1.0, 1e-12);
  EXPECT_GT(l[0], 0.999);
}

TEST(ResponsibilitySignal, TemporalContinuityFavoursThePastWinner) {
  // Same error now; the module that did better before keeps more responsibility (Eq 4).
  ResponsibilitySignal s(2, {1.0, 0.9, 0.05});
  Eigen::VectorXd past(2), now(2);
  past << 0.0, 1.0;
  now << 0.5, 0.5;
  s.observe(past, Eigen::VectorXd());
  const auto& l = s.observe(now, Eigen::VectorXd());
  EXPECT_NEAR(l[0], 1.0 / (1.0 + std::exp(-0.5)), 1e-12);
}
