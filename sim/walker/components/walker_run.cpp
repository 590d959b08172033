#include "walker_run.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "framework/lockstep.hpp"
#include "framework/seed_cache.hpp"
#include "mosaic/task/modules_file.hpp"

namespace mosaic {

WalkerRun load_walker_run(Parameters& p) {
  const RunParameters r = declare_run_parameters(p);
  WalkerRun run;
  run.params = r;
  run.config = load_walker_config(r.config);
  if (r.seeds > 0) run.config.seeds = r.seeds;
  if (r.first_seed >= 0) run.config.first_seed = r.first_seed;
  if (r.tau > 0.0) run.config.lqr.tau = r.tau;
  run.config.propagate();
  run.pretraining = r.quick ? run.config.quick_pretraining : run.config.pretraining;
  run.run_id = r.run_id;
  run.out_dir = r.out_dir;
  if (!r.algorithm.empty() && r.algorithm != "mosaic-mr")
    p.fail("algorithm", "the walker runs MOSAIC-MR only, not '" + r.algorithm + "'");
  run.pipeline = r.pipeline;
  run.pipelines = r.pipelines;
  if (r.pipelines > 1 && r.pipeline >= 0) {
    if (r.pipelines > run.config.seeds)
      throw std::runtime_error("--pipelines " + std::to_string(r.pipelines) + " is more than the " +
                               std::to_string(run.config.seeds) + " seeds: every pipeline needs a seed");
    const auto [first, count] = pipeline_seeds(run.config.first_seed, run.config.seeds, r.pipeline, r.pipelines);
    run.config.first_seed = first;
    run.config.seeds = count;
  }
  return run;
}

namespace {
// Everything a seed's modules depend on: the experiment file (plant, task,
// banks), the pretraining amounts in use (full or quick), tau (the
// container's --tau overrides the file), the tau rule and the seed.
struct ModulesKey {
  std::string source;
  int episodes, em_iterations, restarts;
  double episode_seconds, action_hold, angle_range, stance_rate_range, swing_rate_range, tau;
  int tau_rule;
  double kappa;
  int seed;
  auto operator<=>(const ModulesKey&) const = default;
};
SeedCache<ModulesKey, WalkerModules>& modules_cache() {
  static SeedCache<ModulesKey, WalkerModules> cache;
  return cache;
}
ModulesKey cache_key(const WalkerRun& run, int seed) {
  const WalkerPretraining& q = run.pretraining;
  return {run.config.source,  q.episodes,        q.em_iterations,       q.restarts,
          q.episode_seconds,  q.action_hold,     q.angle_range,         q.stance_rate_range,
          q.swing_rate_range, run.config.lqr.tau, static_cast<int>(run.config.lqr.tau_rule), run.config.lqr.kappa, seed};
}
Eigen::MatrixXd scalar(double v) { return Eigen::MatrixXd::Constant(1, 1, v); }

/// Seed `seed`'s modules from the modules folder (modules_file.hpp) when an
/// earlier process made them for the same experiment file, pretraining amounts
/// and seed, else pretrained here and written there. The LQR-derived value
/// modules are derived from the loaded banks with this run's tau.
WalkerModules load_or_pretrain(const WalkerRun& run, int seed) {
  const std::string dir = modules_dir();
  if (dir.empty()) return pretrain_walker(run.config, run.pretraining, seed);
  const WalkerPretraining& q = run.pretraining;
  char amounts[320];
  std::snprintf(amounts, sizeof amounts,
                "episodes=%d episode_seconds=%a action_hold=%a angle_range=%a stance_rate_range=%a swing_rate_range=%a "
                "em_iterations=%d restarts=%d",
                q.episodes, q.episode_seconds, q.action_hold, q.angle_range, q.stance_rate_range, q.swing_rate_range,
                q.em_iterations, q.restarts);
  const ModulesHeader header{"walker", modules_key("walker", run.config.source, amounts, seed), seed};
  const std::string path =
      (std::filesystem::path(dir) / ("walker-" + header.key + "-s" + std::to_string(seed) + ".modules")).string();
  WalkerModules m;
  m.reward = RewardModuleBank(walker_state_space(), 1, run.config.reward);
  m.forward = ForwardModuleBank(walker_state_space(), 1, run.config.forward);
  load_or_make(
      path,
      [&] {
        const auto extras =
            read_modules_file(path, header, {{"reward", &m.reward.bank_for_test()}, {"forward", &m.forward.bank_for_test()}});
        for (const char* t : {"reward_by_swing", "forward_by_swing", "samples"})
          if (!extras.count(t)) throw ModulesFileError(path + ": has no matrix '" + t + "'");
        m.reward_by_swing = extras.at("reward_by_swing");
        m.forward_by_swing = extras.at("forward_by_swing");
        m.samples = static_cast<int>(extras.at("samples")(0, 0));
        m.rl = derive_lqr_modules(m.reward, m.forward, run.config.lqr);
      },
      [&] { m = pretrain_walker(run.config, run.pretraining, seed); },
      [&] {
        write_modules_file(path, header, {{"reward", &m.reward.bank()}, {"forward", &m.forward.bank()}},
                           {{"reward_by_swing", m.reward_by_swing},
                            {"forward_by_swing", m.forward_by_swing},
                            {"samples", scalar(m.samples)}});
      });
  return m;
}

struct StartsKey {
  std::string source;
  int trials, seed;
  auto operator<=>(const StartsKey&) const = default;
};
SeedCache<StartsKey, WalkerStarts>& starts_cache() {
  static SeedCache<StartsKey, WalkerStarts> cache;
  return cache;
}

}  // namespace

const WalkerStarts& walker_run_starts(const WalkerRun& run, int seed) {
  return starts_cache().get(StartsKey{run.config.source, run.config.trials, seed}, [&] {
    return walker_trial_starts(run.config.plant, run.config.task, run.config.trials, seed);
  });
}

const WalkerModules& walker_modules(const WalkerRun& run, int seed) {
  return modules_cache().get(cache_key(run, seed), [&] { return load_or_pretrain(run, seed); });
}

void pretrain_all(const WalkerRun& run) {
  std::vector<ModulesKey> keys;
  for (int s = run.config.first_seed; s < run.config.first_seed + run.config.seeds; ++s) keys.push_back(cache_key(run, s));
  modules_cache().compute_all(keys, [&](const ModulesKey& k) {
    return load_or_pretrain(run, k.seed);
  });
}

}  // namespace mosaic
