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

PendulumRun load_pendulum_run(Parameters& p) {
  PendulumRun run;
  run.params = declare_run_parameters(p);
  const RunParameters& r = run.params;
  run.config = load_pendulum_config(r.config);
  // algorithm and tau: the container's --algorithm / --tau (overrides), else
  // the component's parameters, else the experiment file.
  if (!r.algorithm.empty() && !parse_algorithm(r.algorithm, run.config.agent.algorithm))
    p.fail("algorithm", "expected mosaic-mr, flat or mmrl, got '" + r.algorithm + "'");
  if (r.tau > 0.0) run.config.agent.rl.tau = r.tau;
  if (r.seeds > 0) run.config.seeds = r.seeds;
  if (r.first_seed >= 0) run.config.first_seed = r.first_seed;
  run.schedule = r.quick ? run.config.quick_schedule : run.config.schedule;
  run.pretraining = r.quick ? run.config.quick_pretraining : run.config.pretraining;
  run.run_id = r.run_id;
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

void require_mosaic_mr(const PendulumRun& run) {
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
  // fit=2: the forward bank's episode fit (LocalModelBank::fit_episodes); files of the older fit do not load.
  std::snprintf(amounts, sizeof amounts, "trials=%d trial_seconds=%a em_iterations=%d restarts=%d fit=2", a.trials,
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

size_t reported_rl_modules(const PendulumRun& run) {
  const Algorithm alg = run.config.agent.algorithm;
  return static_cast<size_t>(alg == Algorithm::flat ? 1 : alg == Algorithm::mmrl ? run.config.forward.bank.modules : run.config.agent.rl.modules);
}

}  // namespace mosaic
