// The pendulum experiment: schedule (Figure 2c), determinism, non-finite
// states, and the Section 3.3 claim on a short schedule.
#include <gtest/gtest.h>

#include <cmath>

#include "mosaic/task/experiment_io.hpp"
#include "pendulum_experiment.hpp"
#include "pendulum_results.hpp"

using namespace mosaic;
using sim::SubEnvironment;

TEST(Schedule, MatchesFigure2cAndFootnote2) {
  const Schedule s;
  EXPECT_EQ(s.blocks(), 80);
  EXPECT_EQ(s.at(1), SubEnvironment::purple);
  EXPECT_EQ(s.at(2), SubEnvironment::cyan);
  EXPECT_EQ(s.at(3), SubEnvironment::blue);
  EXPECT_EQ(s.at(4), SubEnvironment::green);
  EXPECT_EQ(s.at(40), SubEnvironment::green);
  EXPECT_EQ(s.at(41), SubEnvironment::purple);
  EXPECT_EQ(s.at(42), SubEnvironment::cyan);
  EXPECT_EQ(s.at(61), SubEnvironment::blue);
  EXPECT_EQ(s.at(62), SubEnvironment::green);
  EXPECT_EQ(s.compare_block(SubEnvironment::purple), 59);
  EXPECT_EQ(s.compare_block(SubEnvironment::cyan), 60);
  EXPECT_EQ(s.compare_block(SubEnvironment::blue), 79);
  EXPECT_EQ(s.compare_block(SubEnvironment::green), 80);
}

TEST(LearningCurveFit, RecoversAKnownExponential) {
  std::vector<double> x, y;
  for (int b = 1; b <= 37; b += 4) {
    x.push_back(b);
    y.push_back(4.0 * (1.0 - std::exp(-0.12 * b)) + 2.5);
  }
  const auto f = fit_learning_curve(x, y);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.e2, 0.12, 1e-4);
  EXPECT_NEAR(f.e1, 4.0, 1e-3);
  EXPECT_NEAR(f.e3, 2.5, 1e-3);
}

namespace {
PendulumExperimentConfig tiny_config(Algorithm a) {
  PendulumExperimentConfig c;
  c.agent.algorithm = a;
  c.propagate();
  return c;
}
const Schedule kTiny{4, 2, 2, 3};
const PretrainingParams kTinyPre{60, 1.0, 4, 1};
}  // namespace

TEST(Experiment, SameSeedGivesIdenticalTrials) {
  for (Algorithm a : {Algorithm::mosaic_mr, Algorithm::flat, Algorithm::mmrl}) {
    const auto c = tiny_config(a);
    const SeedResult r1 = run_pendulum_seed(c, kTiny, kTinyPre, 7);
    const SeedResult r2 = run_pendulum_seed(c, kTiny, kTinyPre, 7);
    ASSERT_EQ(r1.trials.size(), r2.trials.size());
    for (size_t i = 0; i < r1.trials.size(); ++i) {
      EXPECT_EQ(r1.trials[i].cumulative_reward, r2.trials[i].cumulative_reward) << name(a) << " trial " << i;
      EXPECT_EQ(r1.trials[i].mean_lambda_c, r2.trials[i].mean_lambda_c);
      EXPECT_EQ(r1.trials[i].mean_td2, r2.trials[i].mean_td2);
    }
    const SeedResult other = run_pendulum_seed(c, kTiny, kTinyPre, 8);
    EXPECT_NE(other.trials[0].cumulative_reward, r1.trials[0].cumulative_reward);
  }
}

TEST(Experiment, CumulativeRewardIsTheSumOfRdtAndCountsOverRotation) {
  const auto c = tiny_config(Algorithm::flat);
  const SeedResult r = run_pendulum_seed(c, kTiny, kTinyPre, 3);
  ASSERT_EQ(r.trials.size(), 8u * 3u);
  long long steps = 0;
  for (const auto& t : r.trials) {
    // |r| <= 1 + S(10) per step, plus the over-rotation penalty.
    EXPECT_LE(std::abs(t.cumulative_reward), t.steps * c.plant.dt * (1.0 + 0.05) + (t.over_rotated ? 1.0 : 0.0) + 1e-12);
    EXPECT_TRUE(t.over_rotated || t.steps == 200);
    steps += t.steps;
  }
  EXPECT_EQ(steps, r.control_steps);
}

TEST(Experiment, NonFiniteStateStopsTheSeedNamingTheStep) {
  auto c = tiny_config(Algorithm::flat);
  c.plant.mass = 1e-300;  // theta_ddot overflows to infinity in the first step
  c.propagate();
  try {
    run_pendulum_seed(c, kTiny, PretrainingParams{2, 0.1, 1, 1}, 0);
    FAIL() << "expected NonFiniteState";
  } catch (const NonFiniteState& e) {
    EXPECT_NE(std::string(e.what()).find("step"), std::string::npos) << e.what();
  } catch (const std::exception& e) {
    // Pretraining on the broken plant may fail first; it must still say what is wrong.
    EXPECT_NE(std::string(e.what()).find("finite"), std::string::npos) << e.what();
  }
}

TEST(Experiment, MosaicMrBeatsFlatRlRightAfterRewardSwitches) {
  // Section 3.3: flat RL has one value function for both reward functions, so
  // each switch between purple (R_l) and cyan (R_r) makes it relearn; MOSAIC-MR
  // keeps a module per reward function. Schedule: 8 blocks of part 1, 16 of
  // part 2 (purple/cyan alternating), 25 trials each, seeds 0-2. Measure: mean
  // cumulative reward over the first five trials of blocks 17-24. Measured at
  // commit time: MOSAIC-MR 7.48, flat RL 6.11. Tolerance: MOSAIC-MR must lead
  // by at least 0.5 (a third of the measured gap; seed-to-seed spread of this
  // mean is about 0.3).
  const Schedule schedule{8, 16, 2, 25};
  auto mean_after_switch = [&](Algorithm a) {
    auto c = tiny_config(a);
    double sum = 0;
    int n = 0;
    for (int seed = 0; seed < 3; ++seed) {
      const SeedResult r = run_pendulum_seed(c, schedule, c.pretraining, seed);
      for (const auto& t : r.trials)
        if (t.block >= 17 && t.block <= 24 && t.trial <= 5) {
          sum += t.cumulative_reward;
          ++n;
        }
    }
    return sum / n;
  };
  const double mosaic = mean_after_switch(Algorithm::mosaic_mr);
  const double flat = mean_after_switch(Algorithm::flat);
  RecordProperty("mosaic_mr", std::to_string(mosaic));
  RecordProperty("flat", std::to_string(flat));
  EXPECT_GT(mosaic, flat + 0.5) << "MOSAIC-MR " << mosaic << " vs flat RL " << flat;
}

TEST(ExperimentIo, MeanAndSampleStdUseTheNMinusOneDivisor) {
  const MeanStd a = mean_and_sample_std({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(a.mean, 2.5);
  EXPECT_DOUBLE_EQ(a.std, std::sqrt(5.0 / 3.0));  // sum of squares 5, n - 1 = 3
  const MeanStd one = mean_and_sample_std({7.0});
  EXPECT_DOUBLE_EQ(one.mean, 7.0);
  EXPECT_EQ(one.std, 0.0);
  const MeanStd none = mean_and_sample_std({});
  EXPECT_EQ(none.mean, 0.0);
  EXPECT_EQ(none.std, 0.0);
}
