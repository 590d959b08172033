// Learners that control the pendulum: MOSAIC-MR (Section 2) and the two
// baselines of Section 3.3 (flat RL, MMRL), behind one step interface.
//
// Step contract, once per observation x(k) of a trial (k = 0, 1, ...):
//   - when k > 0, the transition k-1 -> k is (x(k-1), u(k-1), r(k-1)); the
//     agent learns from it (xdot(k-1) = (x(k) ⊖ x(k-1)) / dt, Euler);
//   - when an action is wanted, step() returns u(k); after the last
//     observation of a trial no action is wanted.
// No learner reads the sub-environment label.
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <random>
#include <string>

#include "mosaic/core/control_step.hpp"
#include "mosaic/core/rl_module_bank.hpp"

namespace mosaic {

class Checkpoint;

/// The pendulum's learners see the core's Observation (x = [theta, theta_dot],
/// u = [T]).
using AgentObservation = Observation;

enum class Algorithm { mosaic_mr, flat, mmrl };
const char* name(Algorithm a);
bool parse_algorithm(const std::string& s, Algorithm& out);

class PendulumAgent {
 public:
  virtual ~PendulumAgent() = default;
  virtual void begin_trial() = 0;
  /// See the step contract above. Returns u(k) [N m] (0 when no action is wanted).
  virtual double step(const AgentObservation& obs) = 0;
  /// Over-rotation ended the trial at x_T (see RLModuleBank::terminal_update).
  virtual void terminal(const Eigen::Vector2d& x_T, double reward_rate, int steps) = 0;
  virtual int rl_modules() const = 0;
  /// Responsibility of each RL module for the last action (Eq 17; 1 for flat RL).
  virtual const Eigen::VectorXd& rl_responsibility() const = 0;
  /// TD error of each RL module for the last transition (Eq 20 / 18).
  virtual const Eigen::VectorXd& td_errors() const = 0;
  virtual const RLModuleBank& rl() const = 0;
  /// The learned state as a whole (every bank's model, the arbiter's counts and
  /// E^c), for checkpoints at a trial boundary: restored into an agent built
  /// the same way, the run continues bit for bit. restore_learned throws
  /// CheckpointError (mosaic/task/checkpoint.hpp) when a part does not fit;
  /// each part is checked before it is changed.
  virtual void save_learned(Checkpoint& c) const = 0;
  virtual void restore_learned(const Checkpoint& c) = 0;
};

/// Everything an agent is built from. The reward and forward banks come
/// pretrained (Section 3.1); MOSAIC-MR uses both, MMRL only the forward bank.
struct PendulumAgentSetup {
  Algorithm algorithm = Algorithm::mosaic_mr;
  double dt = 0.05;
  Eigen::Vector2d analytic_input_jacobian{0.0, 1.0};  // flat RL: d xdot / d u from Eq 32
  RLModuleBankParams rl;
  ArbiterParams arbiter;
};

std::unique_ptr<PendulumAgent> make_pendulum_agent(const PendulumAgentSetup& setup, const RewardModuleBank& reward,
                                                   const ForwardModuleBank& forward, std::mt19937_64& rng);

}  // namespace mosaic
