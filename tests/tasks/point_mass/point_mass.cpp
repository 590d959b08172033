#include "point_mass.hpp"

#include <algorithm>
#include <cmath>

#include "mosaic/core/control_step.hpp"
#include "mosaic/core/value_modules.hpp"
#include "mosaic/task/experiment_io.hpp"
#include "mosaic/task/pretraining_data.hpp"
#include "mosaic/task/seed_stream.hpp"
#include "mosaic/task/yaml_reader.hpp"

namespace mosaic::point_mass {

Config::Config() {
  // Reward modules: quadratic in the position deviation (z = [1, d, d^2]),
  // spatial prior over p (Eqs 3, 6); the action cost is known (Eq 3's S(u)).
  reward.bank.modules = 2;
  reward.bank.responsibility = {0.01, 0.1, 0.05};
  reward.bank.spatial_dims = {0};
  reward.bank.min_spatial_variance = 0.01;
  reward.bank.features = {{0}, 2, false};
  // Forward modules: linear in (p, v, u) (Eq 13). The two frictions differ
  // everywhere in the same way, so a spatial prior says nothing: none.
  forward.bank.modules = 2;
  forward.bank.responsibility = {0.01, 0.1, 0.05};
  forward.bank.spatial_dims = {};
  forward.bank.features = {{0, 1}, 1, true};
  // Value modules: NGNet over (p, v), neither periodic.
  rl.modules = 4;
  rl.tau = 1.0;
  rl.learning_rate = 0.5;
  rl.initial_weight_std = 0.01;
  rl.grid.axis0 = {9, -2.0, 2.0, false};
  rl.grid.axis1 = {9, -2.5, 2.5, false};
  arbiter.responsibility = {0.15, 0.9, 0.05};
  propagate();
}

void Config::propagate() {
  reward.bank.responsibility.dt = dt;
  forward.bank.responsibility.dt = dt;
  reward.action_cost = action_cost;
  rl.dt = dt;
  rl.action_cost = action_cost;
  rl.action_limit = force_limit;
  arbiter.responsibility.dt = dt;
  arbiter.rl_modules = rl.modules;
  arbiter.reward_modules = reward.bank.modules;
  arbiter.forward_modules = forward.bank.modules;
}

int Config::steps_per_trial() const { return std::max(1, static_cast<int>(std::lround(trial_seconds / dt))); }

namespace {

void read_pair(YamlMap& m, const std::string& key, std::array<double, 2>& out) {
  if (!m.has(key)) return;
  const YAML::Node n = m.raw(key);
  if (!n.IsSequence() || n.size() != 2) m.fail(key, "expected a list of two numbers");
  for (int i = 0; i < 2; ++i) {
    try {
      out[i] = n[i].as<double>();
    } catch (const YAML::Exception&) {
      m.fail(key, "expected a list of two numbers");
    }
  }
}

void read_axis(YamlMap& g, const std::string& prefix, NGNetAxis& a) {
  g.integer(prefix + "_centres", a.centres, [](int v) { return v >= 2 ? "" : "must be >= 2"; });
  g.number(prefix + "_min", a.low);
  g.number(prefix + "_max", a.high);
  if (!(a.high > a.low)) g.fail(prefix + "_max", "must be above " + prefix + "_min");
}

}  // namespace

Config load_config(const std::string& path) {
  Config c;
  c.source = path;
  try {
    YamlMap top(load_yaml_file(path), path, "");
    read_experiment_head(top, "point_mass", c.seeds, c.first_seed);
    if (top.has("plant")) {
      YamlMap p = top.map("plant");
      p.number("mass", c.mass, positive);
      read_pair(p, "frictions", c.frictions);
      p.number("force_limit", c.force_limit, positive);
      p.number("dt", c.dt, positive);
      p.finish();
      for (double mu : c.frictions)
        if (!(mu >= 0)) throw ConfigError(path + ": plant.frictions: must be >= 0");
    }
    if (top.has("task_params")) {
      YamlMap t = top.map("task_params");
      read_pair(t, "targets", c.targets);
      t.number("action_cost", c.action_cost, positive);
      t.number("trial_seconds", c.trial_seconds, positive);
      t.number("initial_position_range", c.initial_position_range, non_negative);
      t.number("initial_velocity_range", c.initial_velocity_range, non_negative);
      t.finish();
    }
    if (top.has("schedule")) {
      YamlMap s = top.map("schedule");
      s.integer("blocks", c.blocks, [](int v) { return v >= 4 && v % 4 == 0 ? "" : "must be a positive multiple of 4"; });
      s.integer("trials_per_block", c.trials_per_block, positive_int);
      s.finish();
    }
    if (top.has("pretraining")) {
      YamlMap p = top.map("pretraining");
      p.integer("trials", c.pretraining_trials, positive_int);
      p.number("trial_seconds", c.pretraining_trial_seconds, positive);
      p.integer("em_iterations", c.em_iterations, positive_int);
      p.integer("restarts", c.em_restarts, positive_int);
      p.finish();
    }
    if (top.has("reward_modules")) read_bank(top.map("reward_modules"), c.reward.bank);
    if (top.has("forward_modules")) read_bank(top.map("forward_modules"), c.forward.bank);
    if (top.has("rl_modules")) {
      YamlMap r = top.map("rl_modules");
      r.integer("count", c.rl.modules, positive_int);
      r.number("tau", c.rl.tau, positive);
      r.number("learning_rate", c.rl.learning_rate, positive);
      r.number("initial_weight_std", c.rl.initial_weight_std, non_negative);
      if (r.has("ngnet")) {
        YamlMap g = r.map("ngnet");
        read_axis(g, "position", c.rl.grid.axis0);
        read_axis(g, "velocity", c.rl.grid.axis1);
        g.finish();
      }
      r.finish();
    }
    if (top.has("arbiter")) read_arbiter(top.map("arbiter"), c.arbiter);
    top.finish();
  } catch (const YamlError& e) {
    throw ConfigError(e.what());
  }
  c.rl.grid.axis0.periodic = c.rl.grid.axis1.periodic = false;
  c.propagate();
  return c;
}

StateSpace state_space() { return StateSpace{{false, false}}; }

int target_of(int env) { return env / 2; }
int friction_of(int env) { return env % 2; }
std::string sub_environment_name(int env) {
  return "target" + std::to_string(target_of(env) + 1) + "-friction" + std::to_string(friction_of(env) + 1);
}
int sub_environment_of_block(int block) { return (block - 1) % kSubEnvironments; }

double clip_force(const Config& c, double u) { return std::min(std::max(u, -c.force_limit), c.force_limit); }

Eigen::Vector2d step(const Config& c, const Eigen::Vector2d& x, double u, double mu) {
  const double p = x[0], v = x[1];
  const double a = (u - mu * v) / c.mass;
  return {p + c.dt * v, v + c.dt * a};
}

double reward(const Config& c, int env, const Eigen::Vector2d& x, double u) {
  const double d = x[0] - c.targets[target_of(env)];
  return -(d * d) - 0.5 * c.action_cost * u * u;
}

std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

Eigen::Vector2d initial_state(const Config& c, int seed, int n) {
  const std::uint64_t base = (static_cast<std::uint64_t>(seed) << 32) + 2 * static_cast<std::uint64_t>(n);
  const double w0 = static_cast<double>(splitmix64(base) >> 11) * 0x1p-53;
  const double w1 = static_cast<double>(splitmix64(base + 1) >> 11) * 0x1p-53;
  return {c.initial_position_range * (2.0 * w0 - 1.0), c.initial_velocity_range * (2.0 * w1 - 1.0)};
}

Modules pretrain(const Config& c, int seed) {
  std::mt19937_64 rng = seed_stream(seed, 1);
  std::uniform_real_distribution<double> force(-c.force_limit, c.force_limit);
  std::uniform_real_distribution<double> p0(-c.initial_position_range, c.initial_position_range);
  std::uniform_real_distribution<double> v0(-c.initial_velocity_range, c.initial_velocity_range);
  std::uniform_int_distribution<int> env_pick(0, kSubEnvironments - 1);
  const int steps = std::max(1, static_cast<int>(std::lround(c.pretraining_trial_seconds / c.dt)));
  PretrainingSamples samples(2);
  for (int t = 0; t < c.pretraining_trials; ++t) {
    const int env = env_pick(rng);
    Eigen::Vector2d x(p0(rng), v0(rng));
    samples.start_episode();
    for (int k = 0; k < steps; ++k) {
      const double u = force(rng);
      const Eigen::Vector2d next = step(c, x, u, c.frictions[friction_of(env)]);
      samples.add(x, u, reward(c, env, x, u), (next - x) / c.dt);
      x = next;
    }
  }
  Modules m{RewardModuleBank(state_space(), 1, c.reward), ForwardModuleBank(state_space(), 1, c.forward)};
  m.reward.fit(samples.reward_data(), c.em_iterations, c.em_restarts, rng, nullptr);
  m.forward.fit(samples.forward_data(), c.em_iterations, c.em_restarts, rng, nullptr);
  return m;
}

RLModuleBank value_modules(const Config& c, int seed) {
  std::mt19937_64 rng = seed_stream(seed, 2);
  return RLModuleBank(c.rl, rng);
}

std::vector<std::string> rl_module_ids(const Config& c) {
  std::vector<std::string> ids;
  for (int k = 0; k < c.rl.modules; ++k) ids.push_back(k < 26 ? std::string(1, static_cast<char>('A' + k)) : "M" + std::to_string(k + 1));
  return ids;
}

void write_trials(const std::filesystem::path& dir, const Config& c, const std::vector<TrialRecord>& trials) {
  std::filesystem::create_directories(dir);
  AtomicFile f(dir / "trials.csv");
  f.out() << "seed,block,trial,sub_environment,cumulative_reward,steps";
  for (const auto& id : rl_module_ids(c)) f.out() << ",lambda_c_" << id;
  f.out() << '\n';
  for (const auto& t : trials) {
    f.out() << t.seed << ',' << t.block << ',' << t.trial << ',' << sub_environment_name(t.env) << ',' << t.cumulative_reward
            << ',' << t.steps;
    for (double l : t.mean_lambda_c) f.out() << ',' << l;
    f.out() << '\n';
  }
  f.commit();
}

std::vector<TrialRecord> run_seed(const Config& c, int seed) {
  Modules m = pretrain(c, seed);
  MosaicMrLearner learner(state_space(), c.dt, std::move(m.reward), std::move(m.forward),
                          std::make_unique<NgnetValueModules>(value_modules(c, seed)), c.arbiter);
  const int steps = c.steps_per_trial();
  std::vector<TrialRecord> out;
  int n = 0;
  for (int block = 1; block <= c.blocks; ++block) {
    const int env = sub_environment_of_block(block);
    const double mu = c.frictions[friction_of(env)];
    for (int trial = 1; trial <= c.trials_per_block; ++trial, ++n) {
      TrialRecord rec{seed, block, trial, env, 0, 0.0, std::vector<double>(c.rl.modules, 0.0)};
      Eigen::Vector2d x = initial_state(c, seed, n);
      Observation o;
      o.x = x;
      o.u_prev.resize(1);
      for (int k = 0; k < steps; ++k) {
        const double u = clip_force(c, learner.step(o)[0]);
        for (int j = 0; j < c.rl.modules; ++j) rec.mean_lambda_c[j] += learner.rl_responsibility()[j];
        const double r = reward(c, env, x, u);
        rec.cumulative_reward += r * c.dt;
        const Eigen::Vector2d next = step(c, x, u, mu);
        o.has_transition = true;
        o.x_prev = x;
        o.u_prev[0] = u;
        o.r_prev = r;
        o.x = next;
        x = next;
        ++rec.steps;
      }
      o.wants_action = false;  // the trial's last transition is still learned from
      learner.step(o);
      for (double& l : rec.mean_lambda_c) l /= rec.steps;
      out.push_back(std::move(rec));
    }
  }
  return out;
}

}  // namespace mosaic::point_mass
