// One control step of each learner on the pendulum (issue: Speed target).
// A step is what the experiment loop does per dt: the agent's step (reward,
// forward and RL banks, arbiter, learning on) plus the plant's RK4 step.
#include <benchmark/benchmark.h>

#include <cmath>

#include <unistd.h>

#include <filesystem>

#include "pendulum_checkpoint.hpp"
#include "pendulum_experiment.hpp"
#include "walker_checkpoint.hpp"
#include "walker_experiment.hpp"

using namespace mosaic;

namespace {

void control_step(benchmark::State& state, Algorithm algorithm, int rl_modules = 4) {
  PendulumExperimentConfig c;
  c.agent.algorithm = algorithm;
  c.agent.rl.modules = rl_modules;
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

/// MOSAIC-MR's step with K RL modules (4 reward, 4 forward modules): how the
/// cost grows with the RL bank (the argument is K).
void BM_MosaicMrControlStepRlModules(benchmark::State& s) {
  control_step(s, Algorithm::mosaic_mr, static_cast<int>(s.range(0)));
}

/// The walker's control step (Section 4): 2 reward, 20 forward and 2 x 20 = 40
/// LQR-derived RL modules, the arbiter and the plant, with quick pretraining.
void BM_WalkerControlStep(benchmark::State& state) {
  WalkerExperimentConfig c;
  c.propagate();
  const WalkerModules modules = pretrain_walker(c, c.quick_pretraining, 0);
  WalkerAgent agent(c.plant.dt, c.arbiter, modules.reward, modules.forward, modules.rl);
  std::mt19937_64 start_rng = seed_stream(0, 2);
  auto new_trial = [&] {
    agent.begin_trial();
    return WalkerTrial(c.plant, c.task, sim::random_walker_state(c.task, c.plant.slope, start_rng));
  };
  WalkerTrial run = new_trial();
  WalkerObservation obs;
  obs.u_prev.resize(1);
  for (auto _ : state) {
    obs.x = run.state().x;
    const double u = agent.step(obs);
    if (run.done()) {  // a new trial, as in the experiment
      run = new_trial();
      obs.has_transition = false;
      continue;
    }
    obs.x_prev = run.state().x;
    obs.r_prev = run.apply(u);
    obs.u_prev[0] = run.applied_torque();
    obs.has_transition = true;
    benchmark::DoNotOptimize(u);
  }
  state.counters["rl_modules"] = agent.rl_modules();
  state.SetItemsProcessed(state.iterations());
}

/// Section 3.1 pretraining of one seed (1000 one-second random-action trials, batch EM).
void BM_PretrainModules(benchmark::State& state) {
  PendulumExperimentConfig c;
  for (auto _ : state) {
    std::mt19937_64 rng = seed_stream(0, 1);
    benchmark::DoNotOptimize(pretrain_pendulum_modules(c, c.pretraining, rng).samples);
  }
}

}  // namespace

/// One block's checkpoint of a library-runner seed (MOSAIC-MR): its 100
/// trial rows appended to the log and synced, then the checkpoint (pretrained
/// modules, the agent's learned state, the random-number states) formatted,
/// written beside its name, fsynced, renamed, and the folder fsynced.
void BM_PendulumBlockCheckpoint(benchmark::State& state) {
  PendulumExperimentConfig c;
  c.propagate();
  std::mt19937_64 pre_rng = seed_stream(0, 1), agent_rng = seed_stream(0, 2), plant_rng = seed_stream(0, 3);
  const PretrainedModules modules = pretrain_pendulum_modules(c, c.quick_pretraining, pre_rng);
  auto agent = make_pendulum_agent(c.agent, modules.reward, modules.forward, agent_rng);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("mosaic-bench-ckpt-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  AppendLog log;
  log.open((dir / "seed_0.trials").string());
  TrialRecord t;
  t.mean_lambda_c.assign(4, 0.25);
  t.mean_td2.assign(4, 0.123456789);
  t.cumulative_reward = 8.123456789;
  t.steps = 200;
  for (auto _ : state) {
    for (int i = 0; i < c.schedule.trials_per_block; ++i) log.append(format_row(trial_row(t)));
    log.sync();
    Checkpoint ck;
    ck.header = {"pendulum", "0123456789abcdef", "seed", 0, 1};
    put_pretrained(ck, modules);
    agent->save_learned(ck);
    ck.put_rng("agent_rng", agent_rng);
    ck.put_rng("plant_rng", plant_rng);
    ck.put_integer("trials_bytes", static_cast<long long>(log.bytes()));
    write_checkpoint((dir / "seed_0.ckpt").string(), ck);
  }
  state.counters["ckpt_bytes"] = static_cast<double>(std::filesystem::file_size(dir / "seed_0.ckpt"));
  std::filesystem::remove_all(dir);
}

/// One trial's checkpoint of a walker library-runner seed (each trial is a
/// block): its trial row appended to the log and synced, then the checkpoint
/// (pretrained banks, the learner: banks, LQR fingerprint, arbiter) formatted,
/// written beside its name, fsynced, renamed, and the folder fsynced.
void BM_WalkerTrialCheckpoint(benchmark::State& state) {
  WalkerExperimentConfig c;
  c.propagate();
  const WalkerModules modules = pretrain_walker(c, c.quick_pretraining, 0);
  const WalkerAgent agent(c.plant.dt, c.arbiter, modules.reward, modules.forward, modules.rl);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("mosaic-bench-wckpt-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  AppendLog log;
  log.open((dir / "seed_0.trials").string());
  WalkerTrialRow t;
  t.record.sum_lambda_c.assign(agent.rl_modules(), 1.123456789);
  t.record.sum_lambda_c_left_swing = t.record.sum_lambda_c_right_swing = t.record.sum_lambda_c;
  t.record.cumulative_reward = -0.123456789;
  t.control_steps = 56;
  for (auto _ : state) {
    log.append(format_row(walker_trial_row(t)));
    log.sync();
    Checkpoint ck;
    ck.header = {"walker", "0123456789abcdef", "seed", 0, 1};
    put_walker_modules(ck, modules);
    agent.save_learned(ck);
    put_log_cut(ck, "trials", log);
    write_checkpoint((dir / "seed_0.ckpt").string(), ck);
  }
  state.counters["ckpt_bytes"] = static_cast<double>(std::filesystem::file_size(dir / "seed_0.ckpt"));
  std::filesystem::remove_all(dir);
}

BENCHMARK(BM_MosaicMrControlStep)->MinTime(2.0);
BENCHMARK(BM_FlatRlControlStep)->MinTime(2.0);
BENCHMARK(BM_MmrlControlStep)->MinTime(2.0);
BENCHMARK(BM_MosaicMrControlStepRlModules)->Arg(4)->Arg(8)->Arg(16)->Arg(40)->MinTime(2.0);
BENCHMARK(BM_WalkerControlStep)->MinTime(2.0);
BENCHMARK(BM_PretrainModules)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PendulumBlockCheckpoint)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_WalkerTrialCheckpoint)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK_MAIN();
