// The contract between a task (sim/<task>/) and the generic learner
// components (components/reward, forward, rl, arbiter): everything those
// components need to run MOSAIC-MR's stages on the task's messages, and
// nothing about the plant. A task's component library registers a factory
// under the task's name (MOSAIC_REGISTER_LEARNER_TASK); a generic component
// picks the task named by the experiment file's `task:` key (or its `task`
// parameter), so the same plug-ins serve every task.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "framework/component.hpp"
#include "framework/parameters.hpp"
#include "mosaic/core/arbiter.hpp"
#include "mosaic/core/forward_module_bank.hpp"
#include "mosaic/core/reward_module_bank.hpp"
#include "mosaic/core/state_space.hpp"
#include "mosaic/core/value_modules.hpp"

namespace mosaic {

class LearnerTask {
 public:
  virtual ~LearnerTask() = default;
  virtual std::string name() const = 0;
  /// The state space (which coordinates are periodic) and the step Delta t [s].
  virtual StateSpace state_space() const = 0;
  virtual double dt() const = 0;
  /// m, the size of the action u.
  virtual int action_dim() const = 0;
  /// Whether the task's value modules read d xdot_hat / d u (ValueModules::needs_input_jacobian).
  virtual bool needs_input_jacobian() const = 0;

  /// Pretrains every seed of the run into the process's cache (one thread per
  /// core), before the lock-step run: no Action deadline covers it.
  virtual void pretrain_all() = 0;
  /// Seed `seed`'s pretrained reward and forward modules (Section 3.1 / 4).
  virtual const RewardModuleBank& reward_modules(int seed) = 0;
  virtual const ForwardModuleBank& forward_modules(int seed) = 0;
  /// Seed `seed`'s value modules at the start of the run.
  virtual std::unique_ptr<ValueModules> value_modules(int seed) = 0;
  virtual ArbiterParams arbiter() const = 0;
  /// What the value modules learn when a trial ends in a terminal state
  /// (State.terminal: the pendulum's over-rotation, the walker's fall).
  virtual TerminalReward terminal_reward() const = 0;
  /// How many components read reward/responsibility and forward/responsibility:
  /// the arbiter, and the task's plant if it reads them too (the walker's
  /// keeps its trial books from them). The reward and forward components wait
  /// for that many matched readers before the run starts: a writer that has
  /// matched fewer sends a volatile reader nothing of the steps before its
  /// match, and the lock-step chain stalls at the first lost step.
  virtual int responsibility_readers() const { return 1; }
  /// The run's id: messages with another are not this run's.
  virtual std::string run_id() const = 0;
  /// Labels of the RL modules in messages and files (e.g. A, B, ...); their
  /// count is the number of RL modules.
  virtual std::vector<std::string> rl_module_ids() const = 0;
  /// The run-wide parameters the component was given (checkpoint folder,
  /// resume cuts, ...); a task that does not override it has no checkpoints.
  virtual RunParameters run_parameters() const { return {}; }
};

using LearnerTaskFactory = std::unique_ptr<LearnerTask> (*)(const ComponentContext&);

/// Task name -> factory; filled when a task's component library is loaded.
std::map<std::string, LearnerTaskFactory>& learner_task_registry();

/// The task of this component's run: the `task` parameter, else the
/// experiment file's `task:` key (file from the container's --config or the
/// `config` parameter), else "pendulum". Throws naming the known tasks.
std::unique_ptr<LearnerTask> make_learner_task(const ComponentContext& context);

struct LearnerTaskRegistrar {
  LearnerTaskRegistrar(const char* name, LearnerTaskFactory f) { learner_task_registry()[name] = f; }
};

}  // namespace mosaic

#define MOSAIC_REGISTER_LEARNER_TASK(Factory, Name) \
  namespace {                                       \
  const ::mosaic::LearnerTaskRegistrar mosaic_task_registrar_##Factory(Name, &Factory); \
  }
