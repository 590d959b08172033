#include "pendulum_run.hpp"

#include <algorithm>
#include <stdexcept>
#include <cstdio>
#include <filesystem>
#include <map>
#include <tuple>

#include "pendulum_agents.hpp"
#include "framework/seed_cache.hpp"
#include "mosaic/task/modules_file.hpp"

namespace mosaic {

PendulumRun load_pendulum_run(const ComponentContext& ctx) {
  const YAML::Node p = ctx.parameters;
  if (ctx.config.empty() && (!p || !p["config"] || !p["config"].IsScalar()))
    throw std::runtime_error(ctx.source + ": component '" + ctx.name + "': parameter 'config' (the experiment YAML) is required");
  PendulumRun run;
  run.config = load_pendulum_config(ctx.config.empty() ? p["config"].as<std::string>() : ctx.config);
  // algorithm and tau: the container's --algorithm / --tau, else the
  // component's parameters, else the experiment file.
  std::string algorithm = ctx.algorithm;
  if (algorithm.empty() && p && p["algorithm"]) algorithm = p["algorithm"].as<std::string>();
  if (!algorithm.empty() && !parse_algorithm(algorithm, run.config.agent.algorithm))
    throw std::runtime_error(ctx.source + ": component '" + ctx.name + "': algorithm: expected mosaic-mr, flat or mmrl, got '" +
                             algorithm + "'");
  if (p && p["tau"] && !(p["tau"].as<double>() > 0.0))
    throw std::runtime_error(ctx.source + ": component '" + ctx.name + "': tau: must be > 0 [s]");
  if (ctx.tau > 0.0) run.config.agent.rl.tau = ctx.tau;
  else if (p && p["tau"]) run.config.agent.rl.tau = p["tau"].as<double>();
  if (ctx.seeds > 0) run.config.seeds = ctx.seeds;
  if (ctx.first_seed >= 0) run.config.first_seed = ctx.first_seed;
  run.schedule = ctx.quick ? run.config.quick_schedule : run.config.schedule;
  run.pretraining = ctx.quick ? run.config.quick_pretraining : run.config.pretraining;
  run.run_id = p["run_id"] ? p["run_id"].as<std::string>() : "run";
  if (ctx.pipelines > 1 && ctx.pipeline >= 0) {
    if (ctx.pipelines > run.config.seeds)
      throw std::runtime_error("--pipelines " + std::to_string(ctx.pipelines) + " is more than the " +
                               std::to_string(run.config.seeds) + " seeds: every pipeline needs a seed");
    const auto [first, count] = pipeline_seeds(run.config.first_seed, run.config.seeds, ctx.pipeline, ctx.pipelines);
    run.config.first_seed = first;
    run.config.seeds = count;
  }
  for (const auto& kv : p) {
    const std::string k = kv.first.as<std::string>();
    if (k != "config" && k != "run_id" && k != "algorithm" && k != "tau")
      throw std::runtime_error(ctx.source + ": component '" + ctx.name + "': unknown parameter '" + k +
                               "' (known: config, run_id, algorithm, tau)");
  }
  return run;
}

void require_mosaic_mr(const PendulumRun& run, const ComponentContext& ctx) {
  if (run.config.agent.algorithm != Algorithm::mosaic_mr)
    throw std::runtime_error(std::string("this component is part of MOSAIC-MR; algorithm ") + name(run.config.agent.algorithm) +
                             " runs as the mosaic::PendulumAgent component (launch_scripts/pendulum_agent.yaml)");
}

namespace {
using PretrainKey = std::tuple<std::string, int, double, int, int, int>;
SeedCache<PretrainKey, PretrainedModules>& pretrain_cache() {
  static SeedCache<PretrainKey, PretrainedModules> cache;
  return cache;
}
PretrainKey pretrain_key(const PendulumRun& run, int seed) {
  const auto& p = run.pretraining;
  return std::make_tuple(run.config.source, p.trials, p.trial_seconds, p.em_iterations, p.restarts, seed);
}
PretrainedModules compute_seed(const PendulumRun& run, int seed) {
  std::mt19937_64 rng = seed_stream(seed, 1);
  return pretrain_pendulum_modules(run.config, run.pretraining, rng);
}
Eigen::MatrixXd scalar(double v) { return Eigen::MatrixXd::Constant(1, 1, v); }
double scalar_of(const std::map<std::string, Eigen::MatrixXd>& extras, const std::string& name, const std::string& file) {
  const auto it = extras.find(name);
  if (it == extras.end() || it->second.size() != 1) throw ModulesFileError(file + ": has no scalar '" + name + "'");
  return it->second(0, 0);
}
/// Seed `seed`'s modules from the modules folder (modules_file.hpp) when an
/// earlier process made them for the same experiment file, pretraining amounts
/// and seed, else pretrained here and written there for the next process.
PretrainedModules pretrain_seed(const PendulumRun& run, int seed) {
  const std::string dir = modules_dir();
  if (dir.empty()) return compute_seed(run, seed);
  const PretrainingParams& a = run.pretraining;
  char amounts[160];
  std::snprintf(amounts, sizeof amounts, "trials=%d trial_seconds=%a em_iterations=%d restarts=%d", a.trials,
                a.trial_seconds, a.em_iterations, a.restarts);
  const ModulesHeader header{"pendulum", modules_key("pendulum", run.config.source, amounts, seed), seed};
  const std::string path =
      (std::filesystem::path(dir) / ("pendulum-" + header.key + "-s" + std::to_string(seed) + ".modules")).string();
  PretrainedModules m{RewardModuleBank(pendulum_state_space(), 1, run.config.reward),
                      ForwardModuleBank(pendulum_state_space(), 1, run.config.forward), {}, {}, 0.0, 0.0, 0};
  load_or_make(
      path,
      [&] {
        const auto extras = read_modules_file(path, header, {{"reward", &m.reward.bank_for_test()}, {"forward", &m.forward.bank_for_test()}});
        for (const char* t : {"reward_responsibility", "forward_responsibility"})
          if (!extras.count(t)) throw ModulesFileError(path + ": has no matrix '" + t + "'");
        m.reward_responsibility = extras.at("reward_responsibility");
        m.forward_responsibility = extras.at("forward_responsibility");
        m.reward_log_evidence = scalar_of(extras, "reward_log_evidence", path);
        m.forward_log_evidence = scalar_of(extras, "forward_log_evidence", path);
        m.samples = static_cast<int>(scalar_of(extras, "samples", path));
      },
      [&] { m = compute_seed(run, seed); },
      [&] {
        write_modules_file(path, header, {{"reward", &m.reward.bank()}, {"forward", &m.forward.bank()}},
                           {{"reward_responsibility", m.reward_responsibility},
                            {"forward_responsibility", m.forward_responsibility},
                            {"reward_log_evidence", scalar(m.reward_log_evidence)},
                            {"forward_log_evidence", scalar(m.forward_log_evidence)},
                            {"samples", scalar(m.samples)}});
      });
  return m;
}
}  // namespace

const PretrainedModules& pretrained_modules(const PendulumRun& run, int seed) {
  // Components of one process (reward, forward and recorder each need a
  // seed's modules) share one pretraining: it is deterministic in (experiment
  // file, pretraining amounts, seed), and costs about 1.4 s per seed.
  return pretrain_cache().get(pretrain_key(run, seed), [&] { return pretrain_seed(run, seed); });
}

void pretrain_all(const PendulumRun& run) {
  std::vector<PretrainKey> keys;
  for (int s = run.config.first_seed; s < run.config.first_seed + run.config.seeds; ++s) keys.push_back(pretrain_key(run, s));
  pretrain_cache().compute_all(keys, [&](const PretrainKey& k) { return pretrain_seed(run, std::get<5>(k)); });
}

}  // namespace mosaic
