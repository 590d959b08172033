// The on-line forward responsibility (Eqs 11-16, as MosaicMrLearner computes
// it during RL) after the episode fit of the pretraining (Figure 3d): does
// the agent tell the wind from no wind while it learns to swing up?
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "mosaic/core/control_step.hpp"
#include "pendulum_experiment.hpp"
#include "pendulum_results.hpp"

using namespace mosaic;

TEST(OnlineForwardResponsibility, TheWindPairCarriesMoreOfTheWindyTrialsButFarFromAll) {
  // Seed 0's pretraining as the experiment runs it; then the MOSAIC-MR
  // learner over 4 rounds of 10 trials in each sub-environment (purple,
  // cyan, blue, green in turn, as part 1 of the schedule, shortened).
  const PendulumExperimentConfig c;
  std::mt19937_64 pre = seed_stream(0, 1), agent = seed_stream(0, 2), plant_rng = seed_stream(0, 3);
  const PretrainedModules m = pretrain_pendulum_modules(c, c.pretraining, pre);
  // The episode fit puts the higher-gain group (F_wind) on modules 2, 3.
  ASSERT_GT(m.forward_responsibility(1, 2) + m.forward_responsibility(1, 3), 0.9) << m.forward_responsibility;
  const StateSpace space = pendulum_state_space();
  MosaicMrLearner learner(space, c.plant.dt, m.reward, m.forward,
                          std::make_unique<NgnetValueModules>(RLModuleBank(c.agent.rl, agent)), c.agent.arbiter);
  const sim::Pendulum plant(c.plant);
  const int steps = static_cast<int>(std::lround(c.task.trial_seconds / c.plant.dt));
  double wind_share[2] = {0, 0};
  long count[2] = {0, 0};
  for (int round = 0; round < 4; ++round)
    for (int e = 0; e < sim::kSubEnvironments; ++e)
      for (int trial = 0; trial < 10; ++trial) {
        const auto env = static_cast<sim::SubEnvironment>(e);
        const bool wind = sim::windy(env);
        Eigen::Vector2d x = random_initial_state(c.task, plant_rng);
        Observation o;
        o.x = x;
        o.u_prev.resize(1);
        for (int k = 0; k <= steps; ++k) {
          o.wants_action = k < steps;
          const double T = plant.clip(learner.step(o)[0]);
          if (o.has_transition) {  // lambda^f of the transition k-1 -> k (Eq 11)
            const Eigen::VectorXd& lf = learner.forward_responsibility();
            wind_share[wind] += lf[2] + lf[3];
            ++count[wind];
          }
          if (k == steps) break;
          const double r = sim::pendulum_reward(c.task, env, x, T);
          const Eigen::Vector2d next = plant.step(x, T, wind, plant_rng);
          o.has_transition = true;
          o.x_prev = x;
          o.u_prev[0] = T;
          o.r_prev = r;
          o.x = next;
          x = next;
          if (std::abs(x[1]) > c.task.over_rotation_speed) {
            o.wants_action = false;
            learner.step(o);
            break;
          }
        }
      }
  const double no_wind = wind_share[0] / count[0], windy = wind_share[1] / count[1];
  std::printf("mean lambda_f of the wind pair (f_3 + f_4): F_nowind %.3f, F_wind %.3f\n", no_wind, windy);
  // Measured (seed 0): 0.334 and 0.506. The wind pair's share is higher
  // under F_wind, but far from the batch fit's 0.99: with two linear pieces
  // per dynamics, near the goal postures (+-45 deg) the wind pair's upright
  // piece predicts F_nowind about as well as the no-wind pair's (README,
  // Section 3.1), and the on-line prior (alpha_f) remembers about 3 steps.
  EXPECT_GT(windy - no_wind, 0.1);
  EXPECT_LT(windy, 0.9);
}

TEST(ForwardSplitByDynamics, TwoDisjointPairsCarryingMoreThanPointEightEach) {
  Eigen::MatrixXd m(2, 4);
  m << 0.47, 0.53, 0.00, 0.00,  // seed 0 after the episode fit
      0.00, 0.00, 0.46, 0.54;
  EXPECT_TRUE(forward_split_by_dynamics(m));
  m << 0.30, 0.08, 0.37, 0.25,  // the angle split of the random-start EM
      0.18, 0.05, 0.16, 0.61;
  EXPECT_FALSE(forward_split_by_dynamics(m));
  m << 0.45, 0.45, 0.05, 0.05,  // both dynamics on the same pair
      0.40, 0.50, 0.05, 0.05;
  EXPECT_FALSE(forward_split_by_dynamics(m));
  m << 0.45, 0.30, 0.25, 0.00,  // top pair 0.75 < 0.8
      0.00, 0.05, 0.45, 0.50;
  EXPECT_FALSE(forward_split_by_dynamics(m));
  EXPECT_FALSE(forward_split_by_dynamics(Eigen::MatrixXd::Constant(2, 2, 0.5)));
}
