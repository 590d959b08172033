// The two-link walker of Section 4 (sim/walker.hpp): impact map, single-support
// dynamics, heel-strike location, rewards (Eqs 35-36).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "walker.hpp"

using namespace mosaic::sim;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

WalkerParams with_hip(double hip_mass, double slope_deg) {
  WalkerParams p;
  p.hip_mass = hip_mass;
  p.slope = slope_deg * kDeg;
  return p;
}

// A configuration with the swing foot on the ground in front: s + w = 2 slope.
Eigen::Vector4d at_strike(const WalkerParams& p, Leg stance, double s, double sd, double wd) {
  const double w = 2.0 * p.slope - s;
  Eigen::Vector4d x;
  if (stance == Leg::left) x << s, w, sd, wd;
  else x << w, s, wd, sd;
  return x;
}
}  // namespace

TEST(Walker, ImpactConservesAngularMomentumAboutTheContactPoint) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(8 * kDeg, 25 * kDeg), rate(-4.0, 4.0);
  for (const WalkerParams& p : {with_hip(0.0, 0.0), with_hip(1.0, 0.0), with_hip(0.3, 3.0)}) {
    const Walker w(p);
    for (Leg stance : {Leg::left, Leg::right}) {
      for (int trial = 0; trial < 20; ++trial) {
        const Eigen::Vector4d x = at_strike(p, stance, angle(rng), rate(rng), rate(rng));
        ASSERT_NEAR(w.swing_foot_height(x, stance), 0.0, 1e-12);
        const Eigen::Vector2d contact = w.foot(x, stance, other(stance));
        const double before = w.angular_momentum(x, stance, contact);
        const Eigen::Vector4d after = w.impact(x, stance);
        EXPECT_EQ(after[0], x[0]);
        EXPECT_EQ(after[1], x[1]);
        // After the impact the contact point is the new stance foot, the origin of its frame.
        const double H = w.angular_momentum(after, other(stance), Eigen::Vector2d::Zero());
        EXPECT_NEAR(H, before, 1e-12 * std::max(1.0, std::abs(before)));
        // A perfectly inelastic impact loses kinetic energy (Carnot). Potential
        // energy is measured from the stance foot, which moves down a slope.
        auto kinetic = [&](const Eigen::Vector4d& y, Leg st) {
          Eigen::Vector4d still = y;
          still.tail<2>().setZero();
          return w.energy(y, st) - w.energy(still, st);
        };
        EXPECT_LT(kinetic(after, other(stance)), kinetic(x, stance) + 1e-12);
      }
    }
  }
}

TEST(Walker, EnergyIsConservedDuringASwingWithoutTorque) {
  WalkerParams p = with_hip(0.5, 0.0);
  p.dt = 0.002;
  const Walker w(p);
  WalkerState s;
  s.stance = Leg::left;
  s.x << -0.05, 0.3, 0.5, -2.0;
  const double E0 = w.energy(s.x, s.stance);
  for (int k = 0; k < 100; ++k) {
    const WalkerStepEvent ev = w.step(s, 0.0);
    ASSERT_FALSE(ev.heel_strike) << "the test swing must stay in one phase (k = " << k << ")";
    EXPECT_NEAR(w.energy(s.x, s.stance), E0, 1e-9 * std::abs(E0)) << "k = " << k;
  }
}

TEST(Walker, HipTorquePowerIsTheRateOfEnergy) {
  // dE/dt = T (theta_R_dot - theta_L_dot): T acts on the right leg, -T on the left.
  const Walker w(with_hip(0.2, 0.0));
  Eigen::Vector4d x;
  x << -0.2, 0.15, 1.3, -0.7;
  const double T = 0.04, h = 1e-6;
  for (Leg stance : {Leg::left, Leg::right}) {
    const Eigen::Vector4d xd = w.derivative(x, stance, T);
    const double dE = (w.energy(x + h * xd, stance) - w.energy(x - h * xd, stance)) / (2 * h);
    EXPECT_NEAR(dE, T * (x[3] - x[2]), 1e-6) << name(stance);
  }
}

TEST(Walker, HeelStrikeIsLocatedOnTheGroundAndSwapsTheLegs) {
  WalkerParams p = with_hip(1.0, 3.0);
  const Walker w(p);
  WalkerState s;
  s.stance = Leg::left;
  s.x << -12 * kDeg, 2 * p.slope + 12 * kDeg, 3.0, 0.0;  // a passive step down a slope
  for (int k = 0; k < 40; ++k) {
    const Eigen::Vector4d start = s.x;
    const Leg stance = s.stance;
    const WalkerStepEvent ev = w.step(s, 0.0);
    if (!ev.heel_strike) continue;
    EXPECT_EQ(ev.landed, other(stance));
    EXPECT_EQ(s.stance, other(stance));
    ASSERT_GT(ev.strike_time, 0.0);
    EXPECT_LE(ev.strike_time, p.dt + 1e-15);
    // Integrate the step's start independently, 1000 fine RK4 steps to the
    // reported strike time: the swing foot is on the ground there.
    Eigen::Vector4d x = start;
    const double h = ev.strike_time / 1000;
    for (int i = 0; i < 1000; ++i) {
      auto f = [&](const Eigen::Vector4d& y) { return w.derivative(y, stance, 0.0); };
      const Eigen::Vector4d k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    EXPECT_NEAR(w.swing_foot_height(x, stance), 0.0, 1e-9);
    EXPECT_NEAR(ev.step_length, w.foot(x, stance, other(stance)).norm(), 1e-8);
    return;
  }
  FAIL() << "no heel strike in 0.4 s of a passive step";
}

TEST(Walker, RewardsAreEquations35And36) {
  const WalkerTaskParams task;
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  // R_L (left swings): theta_L -> -30 deg, theta_R -> +15 deg (Eq 36).
  x << -30 * kDeg, 15 * kDeg, 1.0, -2.0;
  EXPECT_NEAR(walker_reward(task, Leg::left, x, 0.0), 0.0, 1e-15);
  EXPECT_NEAR(walker_reward(task, Leg::left, x, 2.0), -0.5 * 0.1 * 4.0, 1e-15);
  // R_R (right swings): theta_L -> +15 deg, theta_R -> -30 deg (Eq 35).
  const double e1 = -30 * kDeg - 15 * kDeg, e2 = 15 * kDeg + 30 * kDeg;
  EXPECT_NEAR(walker_reward(task, Leg::right, x, 0.0), -e1 * e1 - e2 * e2, 1e-15);
  x << 15 * kDeg, -30 * kDeg, 0, 0;
  EXPECT_NEAR(walker_reward(task, Leg::right, x, 0.0), 0.0, 1e-15);
}

TEST(Walker, FallsAndInitialStates) {
  const Walker w;
  const WalkerTaskParams task;
  WalkerState s;
  s.x << 70 * kDeg, -10 * kDeg, 0, 0;  // hip at cos 70 = 0.34 of a leg
  EXPECT_TRUE(walker_fallen(w, task, s));
  s.x << 10 * kDeg, -10 * kDeg, 0, 0;
  EXPECT_FALSE(walker_fallen(w, task, s));
  std::mt19937_64 rng(1);
  for (int i = 0; i < 50; ++i) {
    const WalkerState r = random_walker_state(task, 0.0, rng);
    EXPECT_EQ(r.stance, Leg::left);
    EXPECT_NEAR(w.swing_foot_height(r.x, r.stance), 0.0, 1e-12);  // trailing foot on the ground
    EXPECT_LT(r.x[0], 0.0);                                        // stance foot in front
    EXPECT_GE(r.x[2], task.initial_stance_rate_min);
  }
}
