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
