#include "walker_run.hpp"

#include <algorithm>
#include <stdexcept>

#include "framework/seed_cache.hpp"

namespace mosaic {

WalkerRun load_walker_run(const ComponentContext& ctx, const std::vector<std::string>& extra) {
  const YAML::Node p = ctx.parameters;
  if (ctx.config.empty() && (!p || !p["config"] || !p["config"].IsScalar()))
    throw std::runtime_error(ctx.source + ": component '" + ctx.name + "': parameter 'config' (the walker YAML) is required");
  WalkerRun run;
  run.config = load_walker_config(ctx.config.empty() ? p["config"].as<std::string>() : ctx.config);
  if (ctx.seeds > 0) run.config.seeds = ctx.seeds;
  if (ctx.first_seed >= 0) run.config.first_seed = ctx.first_seed;
  if (ctx.tau > 0.0) run.config.lqr.tau = ctx.tau;
  run.config.propagate();
  run.pretraining = ctx.quick ? run.config.quick_pretraining : run.config.pretraining;
  run.run_id = p && p["run_id"] ? p["run_id"].as<std::string>() : "run";
  if (ctx.pipelines > 1) throw std::runtime_error("the walker components do not run in --pipelines yet");
  for (const auto& kv : p) {
    const std::string k = kv.first.as<std::string>();
    if (k != "config" && k != "run_id" && std::find(extra.begin(), extra.end(), k) == extra.end())
      throw std::runtime_error(ctx.source + ": component '" + ctx.name + "': unknown parameter '" + k + "'");
  }
  return run;
}

namespace {
// Everything a seed's modules depend on: the experiment file (plant, task,
// banks), the pretraining amounts in use (full or quick), tau (the
// container's --tau overrides the file) and the seed.
struct ModulesKey {
  std::string source;
  int episodes, em_iterations, restarts;
  double episode_seconds, action_hold, angle_range, stance_rate_range, swing_rate_range, tau;
  int seed;
  auto operator<=>(const ModulesKey&) const = default;
};
SeedCache<ModulesKey, WalkerModules>& modules_cache() {
  static SeedCache<ModulesKey, WalkerModules> cache;
  return cache;
}
ModulesKey modules_key(const WalkerRun& run, int seed) {
  const WalkerPretraining& q = run.pretraining;
  return {run.config.source,  q.episodes,        q.em_iterations,       q.restarts,
          q.episode_seconds,  q.action_hold,     q.angle_range,         q.stance_rate_range,
          q.swing_rate_range, run.config.lqr.tau, seed};
}
}  // namespace

const WalkerModules& walker_modules(const WalkerRun& run, int seed) {
  return modules_cache().get(modules_key(run, seed), [&] { return pretrain_walker(run.config, run.pretraining, seed); });
}

void pretrain_all(const WalkerRun& run) {
  std::vector<ModulesKey> keys;
  for (int s = run.config.first_seed; s < run.config.first_seed + run.config.seeds; ++s) keys.push_back(modules_key(run, s));
  modules_cache().compute_all(keys, [&](const ModulesKey& k) {
    return pretrain_walker(run.config, run.pretraining, k.seed);
  });
}

}  // namespace mosaic
