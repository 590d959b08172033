// The walker as a LearnerTask (components/framework/learner_task.hpp): the
// generic reward, forward, rl and arbiter components run MOSAIC-MR on it with
// the modules the library runner builds (walker_modules: pretraining from
// seed streams 0 and 1, 40 LQR-derived value modules, one per (reward,
// forward) pair). The value modules do not learn, so a fall teaches nothing.
#include "framework/learner_task.hpp"
#include "walker_run.hpp"

namespace mosaic {
namespace {

class WalkerLearnerTask final : public LearnerTask {
 public:
  explicit WalkerLearnerTask(const ComponentContext& ctx) {
    Parameters p(ctx);
    run_ = load_walker_run(p);
    p.finish();
  }
  std::string name() const override { return "walker"; }
  StateSpace state_space() const override { return walker_state_space(); }
  double dt() const override { return run_.config.plant.dt; }
  int action_dim() const override { return 1; }
  bool needs_input_jacobian() const override { return false; }
  void pretrain_all() override { mosaic::pretrain_all(run_); }
  const RewardModuleBank& reward_modules(int seed) override { return walker_modules(run_, seed).reward; }
  const ForwardModuleBank& forward_modules(int seed) override { return walker_modules(run_, seed).forward; }
  std::unique_ptr<ValueModules> value_modules(int seed) override {
    return std::make_unique<LqrValueModules>(walker_modules(run_, seed).rl);
  }
  ArbiterParams arbiter() const override { return run_.config.arbiter; }
  TerminalReward terminal_reward() const override { return {}; }
  int responsibility_readers() const override { return 2; }  // the arbiter and the walker plant
  std::string run_id() const override { return run_.run_id; }
  RunParameters run_parameters() const override { return run_.params; }
  std::vector<std::string> rl_module_ids() const override {
    std::vector<std::string> ids;
    for (int j = 0; j < run_.config.reward.bank.modules; ++j)
      for (int i = 0; i < run_.config.forward.bank.modules; ++i) ids.push_back(lqr_module_label(i, j));
    return ids;
  }

 private:
  WalkerRun run_;
};

std::unique_ptr<LearnerTask> make_walker_task(const ComponentContext& ctx) { return std::make_unique<WalkerLearnerTask>(ctx); }

}  // namespace

MOSAIC_REGISTER_LEARNER_TASK(make_walker_task, "walker")

}  // namespace mosaic
