#include "pendulum_config.hpp"

#include "mosaic/task/experiment_io.hpp"

#include <cmath>
#include <numbers>

#include "mosaic/task/yaml_reader.hpp"

namespace mosaic {

using sim::SubEnvironment;

SubEnvironment Schedule::at(int block) const {
  if (block <= part1_blocks) return static_cast<SubEnvironment>((block - 1) % 4);
  if (block <= part1_blocks + part2_blocks)
    return ((block - part1_blocks - 1) % 2 == 0) ? SubEnvironment::purple : SubEnvironment::cyan;
  return ((block - part1_blocks - part2_blocks - 1) % 2 == 0) ? SubEnvironment::blue : SubEnvironment::green;
}

int Schedule::compare_block(SubEnvironment s) const {
  for (int b = blocks(); b >= 1; --b)
    if (at(b) == s) return b;
  return 0;
}

PendulumExperimentConfig::PendulumExperimentConfig() {
  // Reward modules (Eq 33): quadratic in the wrapped theta deviation, spatial
  // prior over theta. sigma_r^2 and alpha_r are not given in the paper.
  reward.bank.modules = 4;
  reward.bank.responsibility = {0.05, 0.001, 0.05};
  reward.bank.spatial_dims = {0};
  reward.bank.min_spatial_variance = 0.01;
  reward.bank.features = {{0}, 2, false};
  // Forward modules (Eq 34): linear in (theta deviation, theta_dot, T), spatial prior over theta.
  forward.bank.modules = 4;
  forward.bank.responsibility = {4.0, 0.001, 0.05};
  forward.bank.spatial_dims = {0};
  forward.bank.min_spatial_variance = 0.01;
  forward.bank.features = {{0, 1}, 1, true};
  // Eq 10 during RL: the pretrained linear pieces fit sin(theta) poorly where
  // the swing-up trajectories go; learning on keeps them accurate there.
  forward.bank.online_learning_rate = 0.001;
  // Figure 3c/d: the pretraining episodes each keep one dynamics, so the
  // batch fit uses them (LocalModelBank::fit_episodes): two groups of
  // modules (f_1, f_2 and f_3, f_4 of Figure 3d), each episode tied to one.
  forward.bank.episode_groups = 2;
  // RL modules (Section 3.2): tau = 1, four modules, NGNet 15 x 15.
  agent.rl.modules = 4;
  agent.rl.tau = 1.0;
  agent.rl.learning_rate = 0.5;
  agent.rl.initial_weight_std = 0.01;
  // Arbiter: sigma_c^2 = 0.15, alpha_c = 0.9 (Section 3.2).
  agent.arbiter.responsibility = {0.15, 0.9, 0.05};
  propagate();
}

void PendulumExperimentConfig::propagate() {
  reward.bank.responsibility.dt = plant.dt;
  forward.bank.responsibility.dt = plant.dt;
  reward.action_cost = task.action_cost;
  agent.dt = plant.dt;
  agent.rl.dt = plant.dt;
  agent.rl.action_cost = task.action_cost;
  agent.rl.action_limit = plant.torque_limit;
  agent.arbiter.responsibility.dt = plant.dt;
  agent.arbiter.rl_modules = agent.rl.modules;
  agent.arbiter.reward_modules = reward.bank.modules;
  agent.arbiter.forward_modules = forward.bank.modules;
  agent.analytic_input_jacobian = sim::Pendulum(plant).input_jacobian();
}

namespace {

void read_schedule(YamlMap m, Schedule& s) {
  m.integer("part1_blocks", s.part1_blocks, [](int v) { return v >= 4 && v % 4 == 0 && v <= kMaxTrials ? "" : "must be a positive multiple of 4, at most " + std::to_string(kMaxTrials); });
  m.integer("part2_blocks", s.part2_blocks, [](int v) { return v >= 2 && v % 2 == 0 && v <= kMaxTrials ? "" : "must be a positive multiple of 2, at most " + std::to_string(kMaxTrials); });
  m.integer("part3_blocks", s.part3_blocks, [](int v) { return v >= 2 && v % 2 == 0 && v <= kMaxTrials ? "" : "must be a positive multiple of 2, at most " + std::to_string(kMaxTrials); });
  m.integer("trials_per_block", s.trials_per_block, positive_up_to(kMaxTrials));
  m.finish();
}

void read_pretraining(YamlMap m, PretrainingParams& p) {
  m.integer("trials", p.trials, positive_up_to(kMaxTrials));
  m.number("trial_seconds", p.trial_seconds, positive);
  m.integer("em_iterations", p.em_iterations, positive_up_to(kMaxIterations));
  m.integer("restarts", p.restarts, positive_up_to(kMaxRestarts));
  m.finish();
}

}  // namespace

PendulumExperimentConfig load_pendulum_config(const std::string& path) {
  PendulumExperimentConfig c;
  c.source = path;
  try {
    YamlMap top(load_yaml_file(path), path, "");
    read_experiment_head(top, "pendulum", c.seeds, c.first_seed);
    std::string algorithm = name(c.agent.algorithm);
    top.string("algorithm", algorithm);
    if (!parse_algorithm(algorithm, c.agent.algorithm)) top.fail("algorithm", "expected mosaic-mr, flat or mmrl, got '" + algorithm + "'");
    if (top.has("plant")) {
      YamlMap p = top.map("plant");
      p.number("mass", c.plant.mass, positive);
      p.number("length", c.plant.length, positive);
      p.number("friction", c.plant.friction, non_negative);
      p.number("gravity", c.plant.gravity, non_negative);
      p.number("torque_limit", c.plant.torque_limit, positive);
      p.number("noise_std", c.plant.noise_std, non_negative);
      p.number("dt", c.plant.dt, positive);
      p.number("wind", c.plant.wind, non_negative);
      p.finish();
    }
    if (top.has("task_params")) {
      YamlMap t = top.map("task_params");
      double goal_deg = c.task.goal_angle * 180.0 / std::numbers::pi;
      t.number("goal_angle_deg", goal_deg);
      c.task.goal_angle = goal_deg * std::numbers::pi / 180.0;
      t.number("action_cost", c.task.action_cost, positive);
      t.number("trial_seconds", c.task.trial_seconds, positive);
      t.number("over_rotation_speed", c.task.over_rotation_speed, positive);
      t.number("over_rotation_penalty", c.task.over_rotation_penalty, non_negative);
      t.number("over_rotation_penalty_seconds", c.task.over_rotation_penalty_seconds, non_negative);
      t.number("initial_theta_range", c.task.initial_theta_range, non_negative);
      t.number("initial_theta_dot_range", c.task.initial_theta_dot_range, non_negative);
      t.finish();
    }
    if (top.has("schedule")) read_schedule(top.map("schedule"), c.schedule);
    if (top.has("quick_schedule")) read_schedule(top.map("quick_schedule"), c.quick_schedule);
    if (top.has("pretraining")) read_pretraining(top.map("pretraining"), c.pretraining);
    if (top.has("quick_pretraining")) read_pretraining(top.map("quick_pretraining"), c.quick_pretraining);
    if (top.has("reward_modules")) read_bank(top.map("reward_modules"), c.reward.bank);
    if (top.has("forward_modules")) read_bank(top.map("forward_modules"), c.forward.bank);
    if (top.has("rl_modules")) {
      YamlMap r = top.map("rl_modules");
      r.integer("count", c.agent.rl.modules, positive_up_to(kMaxModules));
      r.number("tau", c.agent.rl.tau, positive);
      r.number("learning_rate", c.agent.rl.learning_rate, positive);
      r.number("initial_weight_std", c.agent.rl.initial_weight_std, non_negative);
      if (r.has("ngnet")) {
        YamlMap g = r.map("ngnet");
        g.integer("theta_centres", c.agent.rl.grid.axis0.centres, [](int v) { return v >= 2 && v <= kMaxGridCentres ? "" : "must lie in [2, " + std::to_string(kMaxGridCentres) + "]"; });
        g.integer("theta_dot_centres", c.agent.rl.grid.axis1.centres, [](int v) { return v >= 2 && v <= kMaxGridCentres ? "" : "must lie in [2, " + std::to_string(kMaxGridCentres) + "]"; });
        double wmax = c.agent.rl.grid.axis1.high;
        g.number("theta_dot_max", wmax, positive);
        c.agent.rl.grid.axis1.low = -wmax;
        c.agent.rl.grid.axis1.high = wmax;
        g.finish();
      }
      r.finish();
    }
    if (top.has("arbiter")) read_arbiter(top.map("arbiter"), c.agent.arbiter);
    top.finish();
  } catch (const YamlError& e) {
    throw ConfigError(e.what());
  }
  c.propagate();
  return c;
}

}  // namespace mosaic
