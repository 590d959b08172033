// The point mass as a LearnerTask (components/framework/learner_task.hpp):
// what the generic reward, forward, rl and arbiter components ask of a task.
// The modules are the library runner's (point_mass.hpp: pretraining from
// seed stream 1, NGNet value modules from seed stream 2), so a component run
// gives the library's numbers. No trial ends in a terminal state.
#include <tuple>

#include "framework/learner_task.hpp"
#include "framework/seed_cache.hpp"
#include "point_mass.hpp"
#include "point_mass_run.hpp"

namespace mosaic {
namespace {

using ModulesKey = std::tuple<std::string, int>;  // (experiment file, seed)
SeedCache<ModulesKey, point_mass::Modules>& modules_cache() {
  static SeedCache<ModulesKey, point_mass::Modules> cache;  // one pretraining per seed and process
  return cache;
}

class PointMassLearnerTask final : public LearnerTask {
 public:
  explicit PointMassLearnerTask(const ComponentContext& ctx) {
    Parameters p(ctx);
    run_ = load_point_mass_run(p);
    p.finish();
  }
  std::string name() const override { return "point_mass"; }
  StateSpace state_space() const override { return point_mass::state_space(); }
  double dt() const override { return run_.config.dt; }
  int action_dim() const override { return 1; }
  bool needs_input_jacobian() const override { return true; }  // NGNet modules read d xdot_hat / d u
  void pretrain_all() override {
    std::vector<ModulesKey> keys;
    for (int s = run_.config.first_seed; s < run_.config.first_seed + run_.config.seeds; ++s) keys.emplace_back(run_.config.source, s);
    modules_cache().compute_all(keys, [&](const ModulesKey& k) { return point_mass::pretrain(run_.config, std::get<1>(k)); });
  }
  const RewardModuleBank& reward_modules(int seed) override { return modules(seed).reward; }
  const ForwardModuleBank& forward_modules(int seed) override { return modules(seed).forward; }
  std::unique_ptr<ValueModules> value_modules(int seed) override {
    return std::make_unique<NgnetValueModules>(point_mass::value_modules(run_.config, seed));
  }
  ArbiterParams arbiter() const override { return run_.config.arbiter; }
  TerminalReward terminal_reward() const override { return {}; }  // terminal rule: none
  std::string run_id() const override { return run_.run_id; }
  std::vector<std::string> rl_module_ids() const override { return point_mass::rl_module_ids(run_.config); }

 private:
  const point_mass::Modules& modules(int seed) {
    return modules_cache().get({run_.config.source, seed}, [&] { return point_mass::pretrain(run_.config, seed); });
  }
  PointMassRun run_;
};

std::unique_ptr<LearnerTask> make_point_mass_task(const ComponentContext& ctx) {
  return std::make_unique<PointMassLearnerTask>(ctx);
}

}  // namespace

MOSAIC_REGISTER_LEARNER_TASK(make_point_mass_task, "point_mass")

}  // namespace mosaic
