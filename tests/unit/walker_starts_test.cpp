// The walker's trial starts (walker_starts.hpp): the first-step search over
// torque sequences, the feasible start distribution, and the tau_k rule of the
// LQR-derived RL modules (walker_agent.hpp, README Section 4).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "walker_agent.hpp"
#include "walker_experiment.hpp"
#include "walker_starts.hpp"

using namespace mosaic;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

// Just after a left heel strike with both feet on level ground: stance (left)
// leg at -a (in front of the hip), trailing leg at +a.
sim::WalkerState start(double a_deg, double stance_rate, double swing_rate) {
  sim::WalkerState s;
  s.x << -a_deg * kDeg, a_deg * kDeg, stance_rate, swing_rate;
  return s;
}

// The trial under a torque that depends on the control step only.
template <class Torque>
int steps_under(const sim::WalkerParams& p, const sim::WalkerTaskParams& t, const sim::WalkerState& s, Torque torque) {
  WalkerTrial run(p, t, s);
  for (int k = 0; !run.done() && run.steps() == 0; ++k) run.apply(torque(k));
  return run.steps();
}

// Every sequence of the search's class, each simulated from the start on its
// own: zero torque, +-limit held, and +-limit switched once at step k >= 1.
bool exhaustive_one_switch(const sim::WalkerParams& p, const sim::WalkerTaskParams& t, const sim::WalkerState& s) {
  if (steps_under(p, t, s, [](int) { return 0.0; }) > 0) return true;
  const int horizon = static_cast<int>(std::lround(t.trial_seconds / p.dt));
  for (double sign : {1.0, -1.0}) {
    const double T = sign * p.torque_limit;
    if (steps_under(p, t, s, [&](int) { return T; }) > 0) return true;
    for (int k = 1; k < horizon; ++k) {
      WalkerTrial run(p, t, s);  // stop once the run under T alone is over: later switches change nothing
      for (int i = 0; i < k && !run.done(); ++i) run.apply(T);
      if (run.done()) break;
      if (steps_under(p, t, s, [&](int i) { return i < k ? T : -T; }) > 0) return true;
    }
  }
  return false;
}

}  // namespace

TEST(WalkerStarts, FastStanceLegStepsUnderZeroTorque) {
  // Stance rate 3 rad/s from 8 deg: the stance leg vaults over its foot and
  // the free swing leg comes through in time (from 16 deg it falls back; at
  // 3.5 rad/s from 8 deg it falls forward before the swing foot lands); zero
  // torque is in the search's class.
  const sim::WalkerParams p;
  const sim::WalkerTaskParams t;
  const sim::WalkerState s = start(8.0, 3.0, 0.0);
  ASSERT_GE(steps_under(p, t, s, [](int) { return 0.0; }), 1);
  const FirstStepSearch f = search_first_step(p, t, s, 1);
  EXPECT_TRUE(f.zero_torque);
  EXPECT_TRUE(f.feasible());
}

TEST(WalkerStarts, AStartThatFallsBackAgainstAnEnergyBarrierIsInfeasible) {
  // At rest with the legs at +-16 deg the hip is behind the stance foot. A
  // heel strike needs the swing foot on the ground in front, i.e. the hip
  // ahead of the stance foot (theta_L > 0), so the hip must pass over the
  // foot (with both legs of length l on the ground, theta_R = -theta_L and
  // the swing foot is 2 l sin theta_L ahead). With (almost) no hip torque the
  // energy is conserved, and the potential energy with theta_L = 0 is at
  // least g (m a + m l - m b) = g m l = 0.498 J (uniform legs, a = b = l/2),
  // above the start's g m l cos 16 deg = 0.479 J: the stance leg falls back
  // whatever the sequence. A 1e-9 N m limit can do far less work than the
  // 0.019 J gap.
  sim::WalkerParams p;
  p.torque_limit = 1e-9;
  const sim::WalkerTaskParams t;
  const FirstStepSearch f = search_first_step(p, t, start(16.0, 0.0, 0.0), 1);
  EXPECT_FALSE(f.zero_torque);
  EXPECT_FALSE(f.bang_bang);
  EXPECT_FALSE(f.feasible());
  EXPECT_GT(f.sequences, 3);  // the bang-bang sequences were tried, not only zero torque
}

TEST(WalkerStarts, SearchFindsAStepOnlyTorqueMakesAndAgreesWithEveryRunOnItsOwn) {
  // The search shares prefixes between sequences; simulating each of them
  // from the start alone must give the same verdict, on the shipped random
  // starts, and some of them step only with torque (the search is not just
  // zero torque).
  const sim::WalkerParams p;
  sim::WalkerTaskParams t;
  t.trial_seconds = 2.0;  // every one of these starts is over (a step or a fall) well before
  std::mt19937_64 rng(7);
  int feasible = 0, torque_only = 0;
  for (int i = 0; i < 16; ++i) {
    const sim::WalkerState s = sim::random_walker_state(t, 0.0, rng);
    const FirstStepSearch f = search_first_step(p, t, s, 1);
    EXPECT_EQ(f.feasible(), exhaustive_one_switch(p, t, s)) << "start " << i;
    feasible += f.feasible() ? 1 : 0;
    torque_only += f.feasible() && !f.zero_torque ? 1 : 0;
  }
  EXPECT_GT(feasible, 0);
  EXPECT_LT(feasible, 16);
  EXPECT_GT(torque_only, 0);
}

TEST(WalkerStarts, FeasibleStartsAreTheFeasibleDrawsInOrder) {
  const sim::WalkerParams p;
  sim::WalkerTaskParams t;
  const WalkerStarts feasible = walker_trial_starts(p, t, 6, 3);
  ASSERT_EQ(feasible.states.size(), 6u);
  EXPECT_EQ(feasible.counts.starts, 6);
  EXPECT_EQ(feasible.counts.starts_feasible, 6);
  EXPECT_GT(feasible.counts.draws, 6);  // about half the draws are rejected
  // The same stream under the shipped distribution: every draw, in order.
  t.start_distribution = sim::WalkerTaskParams::StartDistribution::shipped;
  const WalkerStarts all = walker_trial_starts(p, t, feasible.counts.draws, 3);
  EXPECT_EQ(all.counts.draws, feasible.counts.draws);
  EXPECT_EQ(all.counts.draws_feasible, feasible.counts.draws_feasible);
  EXPECT_EQ(all.counts.starts_feasible, feasible.counts.draws_feasible);
  size_t j = 0;
  for (const sim::WalkerState& s : all.states)
    if (search_first_step(p, t, s, 1).feasible()) {
      ASSERT_LT(j, feasible.states.size());
      EXPECT_EQ(s.x, feasible.states[j++].x);
    }
  EXPECT_EQ(j, feasible.states.size());
  // No feasible start at all is an error, not a hang.
  sim::WalkerParams weak = p;
  weak.torque_limit = 1e-9;
  sim::WalkerTaskParams slow;
  slow.initial_stance_rate_min = slow.initial_stance_rate_max = 0.0;
  EXPECT_THROW(walker_trial_starts(weak, slow, 1, 0), std::runtime_error);
}

TEST(WalkerStarts, TauRuleGivesEachModuleKappaOverTwiceItsFastestUnstableRate) {
  // Three linear forward modules over the walker's state: theta_L_dd =
  // k theta_L - 0.5 theta_L_dot with k = -4, -1, 2 (theta_R stable in all).
  // Only k = 2 is unstable: lambda = (-0.5 + sqrt(0.25 + 8)) / 2.
  WalkerExperimentConfig c;
  c.reward.bank.modules = 1;
  c.forward.bank.modules = 3;
  c.forward.bank.spatial_dims.clear();
  c.propagate();
  RewardModuleBank reward(walker_state_space(), 1, c.reward);
  ForwardModuleBank forward(walker_state_space(), 1, c.forward);
  Eigen::MatrixXd Wr = Eigen::MatrixXd::Zero(1, 6);
  Wr(0, 3) = -1.0;  // -theta_L^2 - theta_R^2
  Wr(0, 5) = -1.0;
  reward.bank_for_test().set_module(0, Eigen::VectorXd(0), Eigen::MatrixXd(0, 0), Wr);
  for (int i = 0; i < 3; ++i) {
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(4, 6);
    W(0, 3) = 1.0;
    W(1, 4) = 1.0;
    W(2, 1) = -4.0 + 3.0 * i;
    W(2, 3) = -0.5;
    W(3, 2) = -2.0;
    W(3, 4) = -0.5;
    W(2, 5) = 1.0;
    W(3, 5) = -1.0;
    forward.bank_for_test().set_module(i, Eigen::VectorXd(0), Eigen::MatrixXd(0, 0), W);
  }
  const double lambda = (-0.5 + std::sqrt(0.25 + 8.0)) / 2.0;
  EXPECT_NEAR(fastest_unstable_rate(affine_model(forward, 2).A), lambda, 1e-9);
  EXPECT_NEAR(fastest_unstable_rate(affine_model(forward, 1).A), -0.25, 1e-9);

  LqrDerivation d;
  d.tau = 1.0;
  d.action_cost = 0.1;
  d.action_limit = 100.0;
  d.tau_rule = LqrDerivation::TauRule::unstable_rate;
  d.kappa = 0.9;
  LqrModuleBank rl = derive_lqr_modules(reward, forward, d);
  ASSERT_EQ(rl.modules(), 3);
  EXPECT_EQ(rl.module(0).tau, 1.0);  // stable: keeps tau
  EXPECT_EQ(rl.module(1).tau, 1.0);
  EXPECT_NEAR(rl.module(2).tau, 0.9 / (2.0 * lambda), 1e-9);
  // Each value is the LQR of its own tau, and Eq 20 divides by it.
  QuadraticReward r = quadratic_reward(reward, 0, d.action_cost);
  r.Q = psd_projection(r.Q, d.q_floor);
  const QuadraticValue V2 = solve_discounted_lqr(affine_model(forward, 2), r, rl.module(2).tau);
  EXPECT_LT((V2.P - rl.module(2).value.P).norm(), 1e-9);
  const Eigen::Vector4d x(0.2, -0.1, 0.3, 0.0), xdot(0.3, 0.0, -0.5, 0.1);
  const Eigen::VectorXd& delta = rl.td_errors(x, -0.05, xdot);
  for (int k = 0; k < 3; ++k) {
    const QuadraticValue& V = rl.module(k).value;
    EXPECT_NEAR(delta[k], -0.05 - V.value(x) / rl.module(k).tau + V.gradient(x).dot(xdot), 1e-12) << k;
  }
  // The shared rule: every module at tau.
  d.tau_rule = LqrDerivation::TauRule::shared;
  const LqrModuleBank shared = derive_lqr_modules(reward, forward, d);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(shared.module(k).tau, 1.0);
  EXPECT_EQ(module_tau(d, affine_model(forward, 2).A), 1.0);
}
