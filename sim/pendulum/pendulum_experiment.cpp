#include "pendulum_experiment.hpp"

#include <cmath>
#include <numbers>
#include <filesystem>
#include <optional>
#include <string>

#include "mosaic/task/pretraining_data.hpp"
#include "pendulum_checkpoint.hpp"

namespace mosaic {

using sim::SubEnvironment;

StateSpace pendulum_state_space() { return StateSpace{{true, false}}; }

Eigen::Vector2d random_initial_state(const sim::PendulumTaskParams& task, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> th(-task.initial_theta_range, task.initial_theta_range);
  std::uniform_real_distribution<double> om(-task.initial_theta_dot_range, task.initial_theta_dot_range);
  const double theta = th(rng);
  return {wrap_angle(theta), om(rng)};
}

OverRotationTerminal over_rotation_terminal(const sim::PendulumTaskParams& task, double dt) {
  OverRotationTerminal t;
  t.steps = static_cast<int>(std::lround(task.over_rotation_penalty_seconds / dt));
  t.reward_rate = task.over_rotation_penalty_seconds > 0 ? -task.over_rotation_penalty / task.over_rotation_penalty_seconds : 0.0;
  return t;
}

namespace {

void check_finite(const Eigen::Vector2d& x, int seed, int block, int trial, int step) {
  if (!x.allFinite())
    throw NonFiniteState("seed " + std::to_string(seed) + ", block " + std::to_string(block) + ", trial " +
                         std::to_string(trial) + ", step " + std::to_string(step) +
                         ": the pendulum state is not finite (theta=" + std::to_string(x[0]) +
                         ", theta_dot=" + std::to_string(x[1]) + ")");
}

ValueFunctionPanel value_panel(const PendulumAgent& agent, const std::vector<TrialRecord>& trials, SubEnvironment env,
                               int block, int trials_per_block, const std::vector<Eigen::Vector2d>& path) {
  // Runs after the block: reads the agent, changes nothing (the run's numbers stay as they are).
  ValueFunctionPanel p;
  p.sub_environment = env;
  p.block = block;
  const int K = agent.rl_modules();
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(K);
  for (size_t i = trials.size() - static_cast<size_t>(trials_per_block); i < trials.size(); ++i)
    for (int k = 0; k < K; ++k) mean[k] += trials[i].mean_lambda_c[static_cast<size_t>(k)] / trials_per_block;
  p.module_lambda = mean.maxCoeff(&p.module);
  constexpr int n = 61;  // grid nodes per axis
  for (int i = 0; i < n; ++i) {
    p.theta.push_back(-std::numbers::pi + 2.0 * std::numbers::pi * i / (n - 1));
    p.theta_dot.push_back(-3.0 * std::numbers::pi + 6.0 * std::numbers::pi * i / (n - 1));
  }
  p.value.resize(n, n);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) p.value(b, a) = agent.rl().value(p.module, Eigen::Vector2d(p.theta[a], p.theta_dot[b]));
  p.trajectory = path;
  return p;
}

}  // namespace

PretrainedModules pretrain_pendulum_modules(const PendulumExperimentConfig& c, const PretrainingParams& pre,
                                            std::mt19937_64& rng) {
  const sim::Pendulum plant(c.plant);
  const int steps = std::max(1, static_cast<int>(std::lround(pre.trial_seconds / c.plant.dt)));
  std::uniform_real_distribution<double> torque(-c.plant.torque_limit, c.plant.torque_limit);
  std::uniform_int_distribution<int> env_pick(0, sim::kSubEnvironments - 1);
  PretrainingSamples samples(2);
  // Each sample's ground truth, for Figures 3b and 3d: reward function (0 R_l,
  // 1 R_r) and dynamics (0 no wind, 1 wind).
  std::vector<int> reward_truth, dynamics_truth;
  for (int t = 0; t < pre.trials; ++t) {
    const auto env = static_cast<SubEnvironment>(env_pick(rng));
    Eigen::Vector2d x = random_initial_state(c.task, rng);
    samples.start_episode();
    for (int k = 0; k < steps; ++k) {
      const double T = torque(rng);
      const Eigen::Vector2d next = plant.step(x, T, sim::windy(env), rng);
      if (!next.allFinite())
        throw NonFiniteState("pretraining trial " + std::to_string(t + 1) + ", step " + std::to_string(k + 1) +
                             ": the pendulum state is not finite");
      samples.add(x, T, sim::pendulum_reward(c.task, env, x, T),
                  Eigen::Vector2d(wrap_angle(next[0] - x[0]) / c.plant.dt, (next[1] - x[1]) / c.plant.dt));
      reward_truth.push_back(sim::leans_left(env) ? 0 : 1);
      dynamics_truth.push_back(sim::windy(env) ? 1 : 0);
      x = next;
      if (std::abs(x[1]) > c.task.over_rotation_speed) break;
    }
  }
  const int n = samples.size();
  PretrainedModules out{RewardModuleBank(pendulum_state_space(), 1, c.reward),
                        ForwardModuleBank(pendulum_state_space(), 1, c.forward), {}, {}, 0.0, 0.0, n};
  Eigen::MatrixXd lr, lf;
  out.reward_log_evidence = out.reward.fit(samples.reward_data(), pre.em_iterations, pre.restarts, rng, &lr);
  out.forward_log_evidence = out.forward.fit(samples.forward_data(), pre.em_iterations, pre.restarts, rng, &lf);
  // Figure 3b/3d: mean responsibility per ground-truth reward function / dynamics.
  out.reward_responsibility = mean_responsibility_by(lr, reward_truth, 2);
  out.forward_responsibility = mean_responsibility_by(lf, dynamics_truth, 2);
  return out;
}

namespace {

/// Figure 8's panels of the blocks before a checkpoint, so that a resumed run
/// writes the same figure8.json as one that was never stopped.
void put_value_panels(Checkpoint& ck, const std::vector<ValueFunctionPanel>& panels) {
  ck.put_integer("value_panels", static_cast<long long>(panels.size()));
  for (size_t i = 0; i < panels.size(); ++i) {
    const ValueFunctionPanel& p = panels[i];
    const std::string at = "value_panel." + std::to_string(i) + ".";
    ck.put_integer(at + "sub_environment", static_cast<long long>(p.sub_environment));
    ck.put_integer(at + "block", p.block);
    ck.put_integer(at + "module", p.module);
    ck.put_matrix(at + "module_lambda", Eigen::MatrixXd::Constant(1, 1, p.module_lambda));
    ck.put_matrix(at + "theta", Eigen::Map<const Eigen::VectorXd>(p.theta.data(), static_cast<Eigen::Index>(p.theta.size())));
    ck.put_matrix(at + "theta_dot", Eigen::Map<const Eigen::VectorXd>(p.theta_dot.data(), static_cast<Eigen::Index>(p.theta_dot.size())));
    ck.put_matrix(at + "value", p.value);
    Eigen::MatrixXd path(static_cast<Eigen::Index>(p.trajectory.size()), 2);
    for (size_t k = 0; k < p.trajectory.size(); ++k) path.row(static_cast<Eigen::Index>(k)) = p.trajectory[k].transpose();
    ck.put_matrix(at + "trajectory", path);
  }
}

std::vector<ValueFunctionPanel> restore_value_panels(const Checkpoint& ck) {
  std::vector<ValueFunctionPanel> panels;
  if (!ck.has("value_panels")) return panels;
  const long long n = ck.integer("value_panels");
  if (n < 0 || n > 2 * 1000) ck.fail("value_panels " + std::to_string(n) + " is out of range");
  for (long long i = 0; i < n; ++i) {
    const std::string at = "value_panel." + std::to_string(i) + ".";
    ValueFunctionPanel p;
    const long long env = ck.integer(at + "sub_environment");
    if (env < 0 || env >= sim::kSubEnvironments) ck.fail(at + "sub_environment " + std::to_string(env) + " is out of range");
    p.sub_environment = static_cast<sim::SubEnvironment>(env);
    p.block = static_cast<int>(ck.integer(at + "block"));
    p.module = static_cast<int>(ck.integer(at + "module"));
    p.module_lambda = ck.matrix(at + "module_lambda")(0, 0);
    const Eigen::MatrixXd& th = ck.matrix(at + "theta");
    const Eigen::MatrixXd& om = ck.matrix(at + "theta_dot");
    p.theta.assign(th.data(), th.data() + th.size());
    p.theta_dot.assign(om.data(), om.data() + om.size());
    p.value = ck.matrix(at + "value");
    const Eigen::MatrixXd& path = ck.matrix(at + "trajectory");
    if (path.cols() != 2 && path.size() != 0) ck.fail(at + "trajectory has " + std::to_string(path.cols()) + " columns, not 2");
    for (Eigen::Index k = 0; k < path.rows(); ++k) p.trajectory.emplace_back(path(k, 0), path(k, 1));
    panels.push_back(std::move(p));
  }
  return panels;
}

}  // namespace

SeedResult run_pendulum_seed(const PendulumExperimentConfig& c, const Schedule& schedule,
                             const PretrainingParams& pretraining, int seed, std::atomic<int>* blocks_done,
                             const SeedCheckpointing* checkpoints) {
  SeedResult result;
  result.seed = seed;
  std::mt19937_64 pretrain_rng = seed_stream(seed, 1), agent_rng = seed_stream(seed, 2), plant_rng = seed_stream(seed, 3);
  // Resuming: the seed's last checkpoint, read and checked whole before anything is used.
  SeedCheckpoint ckpt(checkpoints, "pendulum", seed, {"trials"});
  const std::optional<Checkpoint> resumed = ckpt.resumed(schedule.blocks());
  if (resumed) {
    result.modules = PretrainedModules{RewardModuleBank(pendulum_state_space(), 1, c.reward),
                                       ForwardModuleBank(pendulum_state_space(), 1, c.forward), {}, {}, 0.0, 0.0, 0};
    restore_pretrained(*resumed, result.modules);  // Section 3.1 is not run again
  } else {
    try {
      result.modules = pretrain_pendulum_modules(c, pretraining, pretrain_rng);
    } catch (const NonFiniteState& e) {
      throw NonFiniteState("seed " + std::to_string(seed) + ", " + e.what());
    }
  }
  auto agent = make_pendulum_agent(c.agent, result.modules.reward, result.modules.forward, agent_rng);
  const sim::Pendulum plant(c.plant);
  const int steps = static_cast<int>(std::lround(c.task.trial_seconds / c.plant.dt));
  const int K = agent->rl_modules();
  const OverRotationTerminal terminal = over_rotation_terminal(c.task, c.plant.dt);
  result.trials.reserve(static_cast<size_t>(schedule.blocks()) * schedule.trials_per_block);
  int first_block = 1;
  if (resumed) {
    const Checkpoint& ck = *resumed;
    const long long trials = ck.integer("trials");
    if (trials != static_cast<long long>(ck.header.block) * schedule.trials_per_block)
      ck.fail(std::to_string(trials) + " trials for " + std::to_string(ck.header.block) + " blocks of " +
              std::to_string(schedule.trials_per_block));
    const std::string log_path = seed_trials_path(checkpoints->dir, seed);
    const auto rows = ckpt.rows(ck, 0, trial_row_width(K));
    if (static_cast<long long>(rows.size()) != trials)
      ck.fail(log_path + " holds " + std::to_string(rows.size()) + " trials, the checkpoint " + std::to_string(trials));
    for (size_t i = 0; i < rows.size(); ++i) {
      result.trials.push_back(trial_from_row(rows[i], K, log_path, i));
      if (result.trials.back().seed != seed) ck.fail(log_path + ": row " + std::to_string(i + 1) + " is not of seed " + std::to_string(seed));
    }
    agent->restore_learned(ck);
    result.value_panels = restore_value_panels(ck);
    agent_rng = ck.rng("agent_rng");
    plant_rng = ck.rng("plant_rng");
    result.control_steps = ck.integer("control_steps");
    first_block = ck.header.block + 1;
    if (first_block <= schedule.blocks()) ckpt.continue_logs(ck);
    if (blocks_done) blocks_done->fetch_add(ck.header.block, std::memory_order_relaxed);
  } else {
    ckpt.start();
  }
  // After block `block`: the trials of the blocks since the last cut go to the
  // log, then (on the background writer, in order) the log is fsynced and the
  // checkpoint that records its length is written.
  size_t logged = result.trials.size();
  const auto checkpoint = [&](int block) {
    for (; logged < result.trials.size(); ++logged) ckpt.append(0, trial_row(result.trials[logged]));
    Checkpoint ck;
    put_pretrained(ck, result.modules);
    agent->save_learned(ck);
    ck.put_rng("agent_rng", agent_rng);
    ck.put_rng("plant_rng", plant_rng);
    ck.put_integer("control_steps", result.control_steps);
    ck.put_integer("trials", static_cast<long long>(result.trials.size()));
    put_value_panels(ck, result.value_panels);
    ckpt.write(std::move(ck), block);
  };
  Eigen::VectorXd lambda_sum(K), td2_sum(K);
  std::vector<Eigen::Vector2d> path;  // Figure 8: the last trial of a comparison block
  for (int block = first_block; block <= schedule.blocks(); ++block) {
    const SubEnvironment env = schedule.at(block);
    const bool wind = sim::windy(env);
    const bool figure8 = (env == SubEnvironment::purple || env == SubEnvironment::blue) && block == schedule.compare_block(env);
    for (int trial = 1; trial <= schedule.trials_per_block; ++trial) {
      const bool keep_path = figure8 && trial == schedule.trials_per_block;
      path.clear();
      TrialRecord rec;
      rec.seed = seed;
      rec.block = block;
      rec.trial = trial;
      rec.sub_environment = env;
      Eigen::Vector2d x = random_initial_state(c.task, plant_rng);
      if (keep_path) path.push_back(x);
      agent->begin_trial();
      AgentObservation obs;
      obs.x = x;
      obs.u_prev.resize(1);
      lambda_sum.setZero();
      td2_sum.setZero();
      int actions = 0, transitions = 0;
      for (int k = 0; k < steps; ++k) {
        const double T = plant.clip(agent->step(obs));
        lambda_sum += agent->rl_responsibility();
        ++actions;
        if (obs.has_transition) {
          td2_sum += agent->td_errors().array().square().matrix();
          ++transitions;
        }
        const double r = sim::pendulum_reward(c.task, env, x, T);
        rec.cumulative_reward += r * c.plant.dt;
        const Eigen::Vector2d next = plant.step(x, T, wind, plant_rng);
        check_finite(next, seed, block, trial, k + 1);
        obs.has_transition = true;
        obs.x_prev = x;
        obs.u_prev[0] = T;
        obs.r_prev = r;
        obs.x = next;
        x = next;
        if (keep_path) path.push_back(x);
        ++rec.steps;
        if (std::abs(x[1]) > c.task.over_rotation_speed) {
          rec.over_rotated = true;
          break;
        }
      }
      obs.wants_action = false;  // the last transition of the trial is still learned from
      agent->step(obs);
      td2_sum += agent->td_errors().array().square().matrix();
      ++transitions;
      if (rec.over_rotated) {
        agent->terminal(x, terminal.reward_rate, terminal.steps);
        rec.cumulative_reward -= c.task.over_rotation_penalty;
      }
      result.control_steps += rec.steps;
      rec.mean_lambda_c.resize(K);
      rec.mean_td2.resize(K);
      for (int m = 0; m < K; ++m) {
        rec.mean_lambda_c[m] = lambda_sum[m] / actions;
        rec.mean_td2[m] = td2_sum[m] / transitions;
      }
      result.trials.push_back(std::move(rec));
    }
    if (figure8) result.value_panels.push_back(value_panel(*agent, result.trials, env, block, schedule.trials_per_block, path));
    if (ckpt.due(block, block == schedule.blocks())) checkpoint(block);
    if (blocks_done) blocks_done->fetch_add(1, std::memory_order_relaxed);
  }
  return result;
}

}  // namespace mosaic
