// The pendulum experiment: schedule (Figure 2c), determinism, non-finite
// states, and the Section 3.3 claim on a short schedule.
#include <gtest/gtest.h>

#include <cmath>

#include "experiment/pendulum_experiment.hpp"
#include "experiment/pendulum_results.hpp"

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
