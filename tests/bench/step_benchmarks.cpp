// One control step of each learner on the pendulum (issue: Speed target).
// A step is what the experiment loop does per dt: the agent's step (reward,
// forward and RL banks, arbiter, learning on) plus the plant's RK4 step.
#include <benchmark/benchmark.h>

#include <cmath>

#include "pendulum_experiment.hpp"

using namespace mosaic;

namespace {

void control_step(benchmark::State& state, Algorithm algorithm) {
  PendulumExperimentConfig c;
  c.agent.algorithm = algorithm;
  c.propagate();
  std::mt19937_64 pre_rng = seed_stream(0, 1), agent_rng = seed_stream(0, 2), plant_rng = seed_stream(0, 3);
  const PretrainedModules modules = pretrain_pendulum_modules(c, c.quick_pretraining, pre_rng);
  auto agent = make_pendulum_agent(c.agent, modules.reward, modules.forward, agent_rng);
  const sim::Pendulum plant(c.plant);
  const auto env = sim::SubEnvironment::blue;
  std::uniform_real_distribution<double> th(-M_PI, M_PI), om(-2 * M_PI, 2 * M_PI);
  Eigen::Vector2d x(th(plant_rng), om(plant_rng));
  AgentObservation obs;
  obs.x = x;
  obs.u_prev.resize(1);
  agent->begin_trial();
  int k = 0;
  for (auto _ : state) {
    const double T = plant.clip(agent->step(obs));
    const double r = sim::pendulum_reward(c.task, env, x, T);
    const Eigen::Vector2d next = plant.step(x, T, true, plant_rng);
    obs.has_transition = true;
    obs.x_prev = x;
    obs.u_prev[0] = T;
    obs.r_prev = r;
    obs.x = next;
    x = next;
    if (++k == 200 || std::abs(x[1]) > c.task.over_rotation_speed) {  // a new trial, as in the experiment
      k = 0;
      x = Eigen::Vector2d(th(plant_rng), om(plant_rng));
      obs.has_transition = false;
      obs.x = x;
      agent->begin_trial();
    }
    benchmark::DoNotOptimize(T);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_MosaicMrControlStep(benchmark::State& s) { control_step(s, Algorithm::mosaic_mr); }
void BM_FlatRlControlStep(benchmark::State& s) { control_step(s, Algorithm::flat); }
void BM_MmrlControlStep(benchmark::State& s) { control_step(s, Algorithm::mmrl); }

/// Section 3.1 pretraining of one seed (1000 one-second random-action trials, batch EM).
void BM_PretrainModules(benchmark::State& state) {
  PendulumExperimentConfig c;
  for (auto _ : state) {
    std::mt19937_64 rng = seed_stream(0, 1);
    benchmark::DoNotOptimize(pretrain_pendulum_modules(c, c.pretraining, rng).samples);
  }
}

}  // namespace

BENCHMARK(BM_MosaicMrControlStep)->MinTime(2.0);
BENCHMARK(BM_FlatRlControlStep)->MinTime(2.0);
BENCHMARK(BM_MmrlControlStep)->MinTime(2.0);
BENCHMARK(BM_PretrainModules)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_MAIN();
