// Spatial locality prior (Eqs 6, 16) and its weighted fit (Eq 7), with theta periodic.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "mosaic/core/spatial_prior.hpp"

using namespace mosaic;
constexpr double pi = std::numbers::pi;

TEST(SpatialPrior, IsTheGaussianDensityOfEq6) {
  SpatialPrior p(StateSpace{{false, false}}, {0, 1});
  Eigen::Matrix2d S;
  S << 2.0, 0.3, 0.3, 0.5;
  p.set(Eigen::Vector2d(1.0, -1.0), S);
  const Eigen::Vector2d x(0.2, 0.4);
  const Eigen::Vector2d d = x - Eigen::Vector2d(1.0, -1.0);
  const double expect = -0.5 * (2 * std::log(2 * pi) + std::log(S.determinant())) - 0.5 * d.dot(S.inverse() * d);
  EXPECT_NEAR(p.log_density(x), expect, 1e-12);
}

TEST(SpatialPrior, WrapsThePeriodicCoordinate) {
  SpatialPrior p(StateSpace{{true, false}}, {0});
  p.set(Eigen::VectorXd::Constant(1, -pi + 0.1), Eigen::MatrixXd::Identity(1, 1) * 0.04);
  // theta = pi - 0.1 is 0.2 rad from the centre across the wrap, not 2 pi - 0.2.
  const double across = p.log_density(Eigen::Vector2d(pi - 0.1, 5.0));
  const double direct = p.log_density(Eigen::Vector2d(-pi + 0.3, -5.0));
  EXPECT_NEAR(across, direct, 1e-9);
}

TEST(SpatialPrior, WeightedFitUsesTheCircularMean) {
  // Data clustered around theta = pi: an arithmetic mean would land near 0.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.2);
  Eigen::MatrixXd X(2, 2000);
  for (int i = 0; i < X.cols(); ++i) X.col(i) << std::remainder(pi + n(rng), 2 * pi), n(rng);
  SpatialPrior p(StateSpace{{true, false}}, {0});
  p.fit(X, Eigen::VectorXd::Ones(X.cols()), 1e-4);
  EXPECT_NEAR(std::abs(p.centre()[0]), pi, 0.02);
  EXPECT_NEAR(p.covariance()(0, 0), 0.04, 0.005);
}

TEST(SpatialPrior, ResponsibilityWeightsSelectTheData) {
  // Eq 7: x_j = <x>_j / <1>_j: weight 0 removes a sample.
  Eigen::MatrixXd X(1, 3);
  X << 1.0, 2.0, 10.0;
  Eigen::Vector3d w(1.0, 3.0, 0.0);
  SpatialPrior p(StateSpace{{false}}, {0});
  p.fit(X, w, 1e-6);
  EXPECT_NEAR(p.centre()[0], (1.0 + 6.0) / 4.0, 1e-12);
}

TEST(SpatialPrior, DensityOfManySamplesIsLogDensityOfEach) {
  // log_density_of (the batch form EM uses) gives log_density's bits, across the wrap too.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  Eigen::MatrixXd X(2, 50);
  for (int i = 0; i < X.cols(); ++i) X.col(i) << u(rng), u(rng);
  for (const bool periodic : {true, false}) {
    SpatialPrior p(StateSpace{{periodic, false}}, {0});
    p.set(Eigen::VectorXd::Constant(1, 3.0), Eigen::MatrixXd::Identity(1, 1) * 0.3);
    Eigen::MatrixXd out(3, X.cols());
    p.log_density_of(X, out.data() + 1, 3);
    for (int i = 0; i < X.cols(); ++i) EXPECT_EQ(out(1, i), p.log_density(X.col(i))) << i;
    const double far = p.log_density(Eigen::Vector2d(-3.0, 0.0)), near = p.log_density(Eigen::Vector2d(3.2, 0.0));
    if (periodic) EXPECT_GT(far, near - 1.0);  // -3 is 0.28 rad from 3 across the wrap
    else EXPECT_LT(far, near - 10.0);
  }
  SpatialPrior p2(StateSpace{{false, false}}, {0, 1});  // two coordinates: the general path
  Eigen::Matrix2d S;
  S << 2.0, 0.3, 0.3, 0.5;
  p2.set(Eigen::Vector2d(1.0, -1.0), S);
  Eigen::VectorXd out2(X.cols());
  p2.log_density_of(X, out2.data(), 1);
  for (int i = 0; i < X.cols(); ++i) EXPECT_EQ(out2[i], p2.log_density(X.col(i))) << i;
}

TEST(SpatialPrior, WeightedCovarianceIsEq7sSecondMoment) {
  // Sigma = sum_n w_n d_n^2 / sum_n w_n about the circular mean, d wrapped.
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0.0, 0.3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::MatrixXd X(2, 500);
  Eigen::VectorXd w(X.cols());
  for (int i = 0; i < X.cols(); ++i) {
    X.col(i) << std::remainder(pi - 0.2 + n(rng), 2 * pi), n(rng);
    w[i] = i % 7 == 0 ? 0.0 : u(rng);
  }
  SpatialPrior p(StateSpace{{true, false}}, {0});
  p.fit(X, w, 1e-6);
  double ss = 0, cs = 0, total = 0;
  for (int i = 0; i < X.cols(); ++i) {
    ss += w[i] * std::sin(X(0, i));
    cs += w[i] * std::cos(X(0, i));
    total += w[i];
  }
  const double c = std::atan2(ss, cs);
  double s2 = 0;
  for (int i = 0; i < X.cols(); ++i) s2 += w[i] * std::pow(std::remainder(X(0, i) - c, 2 * pi), 2);
  EXPECT_NEAR(p.centre()[0], c, 1e-12);
  EXPECT_NEAR(p.covariance()(0, 0), s2 / total, 1e-12);
  EXPECT_NEAR(p.covariance()(0, 0), 0.09, 0.02);
}
