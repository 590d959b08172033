// Arbiter: Eqs 17, 19, 23, 24, 29.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "mosaic/core/arbiter.hpp"

using namespace mosaic;

namespace {
double gauss(double sq, double var) { return std::exp(-0.5 * sq / var) / std::sqrt(2 * std::numbers::pi * var); }
ArbiterParams params() {
  ArbiterParams p;
  p.rl_modules = 3;
  p.reward_modules = 2;
  p.forward_modules = 2;
  return p;
}
}  // namespace

TEST(Arbiter, PosteriorIsBayesWithSelectionFrequencyAndContinuity) {
  Arbiter a(params());
  const Eigen::Vector2d lr(0.8, 0.2), lf(0.3, 0.7);
  Eigen::Vector3d d1(0.5, -0.1, 0.3), d2(0.2, 0.4, -0.05);
  const Eigen::VectorXd l1 = a.observe(d1, lr, lf);
  // First step: counts uniform -> frequency prior uniform; E = 0.
  Eigen::Vector3d e1;
  for (int k = 0; k < 3; ++k) e1[k] = gauss(d1[k] * d1[k], 0.15);
  e1 /= e1.sum();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(l1[k], e1[k], 1e-12);
  // Counts after step 1: N[j,i,k] = 1 + lr_j lf_i l1_k.
  Eigen::Vector3d freq = Eigen::Vector3d::Zero();
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const double w = lr[j] * lf[i];
      Eigen::Vector3d cell = Eigen::Vector3d::Ones() + w * l1;
      freq += w * cell / cell.sum();
    }
  const Eigen::VectorXd l2 = a.observe(d2, lr, lf);
  Eigen::Vector3d e2;
  for (int k = 0; k < 3; ++k) e2[k] = freq[k] * gauss(d1[k] * d1[k], 0.15) * gauss(d2[k] * d2[k], 0.15);
  e2 /= e2.sum();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(l2[k], e2[k], 1e-12);
  EXPECT_NEAR(l2.sum(), 1.0, 1e-14);
}

TEST(Arbiter, SmallerTdErrorWinsAndHugeErrorsStayFinite) {
  Arbiter a(params());
  const Eigen::Vector2d lr(0.5, 0.5), lf(0.5, 0.5);
  const Eigen::VectorXd l = a.observe(Eigen::Vector3d(1e4, 2e4, 1e5), lr, lf);
  ASSERT_TRUE(l.allFinite());
  EXPECT_GT(l[0], 0.999);
  const Eigen::VectorXd m = a.observe(Eigen::Vector3d(0.1, 0.1, 0.1), lr, lf);
  EXPECT_GT(m[0], 0.999);  // temporal continuity remembers the 1e4 vs 2e4 step
}

TEST(Arbiter, SelectionFrequencyLearnsTheModuleUsedInACell) {
  auto p = params();
  p.responsibility.alpha = 1e-9;  // isolate the frequency prior
  Arbiter a(p);
  const Eigen::Vector2d lr(1.0, 0.0), lf(0.0, 1.0);
  for (int t = 0; t < 200; ++t) a.observe(Eigen::Vector3d(0.0, 2.0, 2.0), lr, lf);  // module 0 always wins in (0, 1)
  const Eigen::VectorXd f = a.selection_frequency(lr, lf);
  EXPECT_GT(f[0], 0.95);
  EXPECT_NEAR(f.sum(), 1.0, 1e-12);
  // An untouched cell (1, 0) stays uniform.
  const Eigen::VectorXd g = a.selection_frequency(Eigen::Vector2d(0.0, 1.0), Eigen::Vector2d(1.0, 0.0));
  EXPECT_NEAR(g[0], 1.0 / 3.0, 1e-12);
}

TEST(Arbiter, MixIsEq29) {
  Eigen::MatrixXd u(1, 3);
  u << 10.0, -4.0, 2.0;
  EXPECT_NEAR(Arbiter::mix(u, Eigen::Vector3d(0.5, 0.25, 0.25))[0], 5.0 - 1.0 + 0.5, 1e-15);
}
