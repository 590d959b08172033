// PretrainingSamples and mean_responsibility_by: the packing both experiments
// use for their banks' pretraining data (Sections 3.1 and 4).
#include <gtest/gtest.h>

#include "mosaic/task/pretraining_data.hpp"

using namespace mosaic;

TEST(PretrainingSamples, PacksRewardAndForwardDataOverTheSameSamplesAndEpisodeStarts) {
  PretrainingSamples s(2);
  s.start_episode();
  s.add(Eigen::Vector2d(1, 2), 0.5, -1.0, Eigen::Vector2d(10, 20));
  s.add(Eigen::Vector2d(3, 4), -0.5, -2.0, Eigen::Vector2d(30, 40));
  s.start_episode();
  s.add(Eigen::Vector2d(5, 6), 0.25, -3.0, Eigen::Vector2d(50, 60));
  ASSERT_EQ(s.size(), 3);
  const TransitionData r = s.reward_data(), f = s.forward_data();
  Eigen::MatrixXd X(2, 3), U(1, 3), R(1, 3), Xd(2, 3);
  X << 1, 3, 5, 2, 4, 6;
  U << 0.5, -0.5, 0.25;
  R << -1, -2, -3;
  Xd << 10, 30, 50, 20, 40, 60;
  EXPECT_EQ(r.X, X);
  EXPECT_EQ(r.U, U);
  EXPECT_EQ(r.Y, R);  // Eq 3's target: the reward
  EXPECT_EQ(f.X, X);
  EXPECT_EQ(f.U, U);
  EXPECT_EQ(f.Y, Xd);  // Eq 13's target: the state's rate
  EXPECT_EQ(r.trial_start, (std::vector<int>{0, 2}));
  EXPECT_EQ(f.trial_start, r.trial_start);
  EXPECT_THROW(s.add(Eigen::Vector3d(1, 2, 3), 0, 0, Eigen::Vector3d(1, 2, 3)), std::invalid_argument);
}

TEST(PretrainingSamples, MeanResponsibilityIsPerLabelAndAnEmptyLabelStaysZero) {
  Eigen::MatrixXd lambda(2, 4);  // 2 modules x 4 samples
  lambda << 0.9, 0.7, 0.2, 0.4,
            0.1, 0.3, 0.8, 0.6;
  const Eigen::MatrixXd m = mean_responsibility_by(lambda, {0, 0, 1, 1}, 3);
  ASSERT_EQ(m.rows(), 3);
  ASSERT_EQ(m.cols(), 2);
  EXPECT_DOUBLE_EQ(m(0, 0), 0.8);
  EXPECT_DOUBLE_EQ(m(0, 1), 0.2);
  EXPECT_DOUBLE_EQ(m(1, 0), 0.3);
  EXPECT_DOUBLE_EQ(m(1, 1), 0.7);
  EXPECT_EQ(m.row(2).norm(), 0.0);
  EXPECT_THROW(mean_responsibility_by(lambda, {0, 1}, 2), std::invalid_argument);
}
