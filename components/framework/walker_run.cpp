#include "walker_run.hpp"

#include <algorithm>
#include <map>
#include <mutex>
#include <stdexcept>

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

const WalkerModules& walker_modules(const WalkerRun& run, int seed) {
  static std::mutex m;
  static std::map<std::string, WalkerModules> cache;
  const WalkerPretraining& q = run.pretraining;
  const std::string key = run.config.source + "|" + std::to_string(q.episodes) + "|" + std::to_string(q.episode_seconds) + "|" +
                          std::to_string(q.em_iterations) + "|" + std::to_string(q.restarts) + "|" +
                          std::to_string(run.config.lqr.tau) + "|" + std::to_string(seed);
  std::lock_guard<std::mutex> lock(m);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, pretrain_walker(run.config, run.pretraining, seed)).first;
  return it->second;
}

}  // namespace mosaic
