// The pendulum as a LearnerTask (components/framework/learner_task.hpp): the
// generic reward, forward, rl and arbiter components run MOSAIC-MR on it with
// the modules the library runner builds (pretraining from seed stream 1, RL
// initial weights from seed stream 2), NGNet value modules learned by TD and
// the over-rotation terminal (Doya 2000's "-1 for 1 s").
#include "framework/learner_task.hpp"
#include "pendulum_results.hpp"  // module_letter
#include "pendulum_run.hpp"

namespace mosaic {
namespace {

class PendulumLearnerTask final : public LearnerTask {
 public:
  explicit PendulumLearnerTask(const ComponentContext& ctx) {
    Parameters p(ctx);
    run_ = load_pendulum_run(p);
    p.finish();
    require_mosaic_mr(run_);
  }
  std::string name() const override { return "pendulum"; }
  StateSpace state_space() const override { return pendulum_state_space(); }
  double dt() const override { return run_.config.plant.dt; }
  int action_dim() const override { return 1; }
  bool needs_input_jacobian() const override { return true; }
  void pretrain_all() override { mosaic::pretrain_all(run_); }
  const RewardModuleBank& reward_modules(int seed) override { return pretrained_modules(run_, seed).reward; }
  const ForwardModuleBank& forward_modules(int seed) override { return pretrained_modules(run_, seed).forward; }
  std::unique_ptr<ValueModules> value_modules(int seed) override {
    std::mt19937_64 rng = seed_stream(seed, 2);
    return std::make_unique<NgnetValueModules>(RLModuleBank(run_.config.agent.rl, rng));
  }
  ArbiterParams arbiter() const override { return run_.config.agent.arbiter; }
  TerminalReward terminal_reward() const override {
    return over_rotation_terminal(run_.config.task, run_.config.plant.dt);
  }
  std::string run_id() const override { return run_.run_id; }
  RunParameters run_parameters() const override { return run_.params; }
  std::vector<std::string> rl_module_ids() const override {
    std::vector<std::string> ids;
    for (int k = 0; k < run_.config.agent.rl.modules; ++k) ids.push_back(module_letter(k));
    return ids;
  }

 private:
  PendulumRun run_;
};

std::unique_ptr<LearnerTask> make_pendulum_task(const ComponentContext& ctx) {
  return std::make_unique<PendulumLearnerTask>(ctx);
}

}  // namespace

MOSAIC_REGISTER_LEARNER_TASK(make_pendulum_task, "pendulum")

}  // namespace mosaic
