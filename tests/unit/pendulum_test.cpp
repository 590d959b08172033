// The pendulum plant (Eq 32, Figure 2) and its reward (Eqs 30-31).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "mosaic/core/state_space.hpp"
#include "pendulum.hpp"

using namespace mosaic;
using namespace mosaic::sim;
constexpr double pi = std::numbers::pi;

TEST(Pendulum, Rk4MatchesTheClosedFormSmallAngleSolution) {
  // Near the bottom (theta = pi + phi) Eq 32 without noise linearises to
  // phi'' = -(g/l) phi - mu/(m l^2) phi': a damped oscillator.
  PendulumParams p;
  p.noise_std = 0.0;
  const Pendulum plant(p);
  const double phi0 = 1e-3, g = p.gravity, c = p.friction;
  Pendulum::State x(pi + phi0, 0.0);
  const int steps = 40;  // 2 s
  for (int k = 0; k < steps; ++k) x = plant.step_with_noise(x, 0.0, 0.0, 0.0);
  const double t = steps * p.dt, zeta = c / 2.0, wd = std::sqrt(g - zeta * zeta);
  const double phi = phi0 * std::exp(-zeta * t) * (std::cos(wd * t) + zeta / wd * std::sin(wd * t));
  // RK4 at dt = 0.05 s is accurate to ~1e-5 relative; the sin(phi) ~ phi error is ~phi0^3.
  EXPECT_NEAR(wrap_angle(x[0] - pi), phi, 1e-7);
}

TEST(Pendulum, WindChangesOnlyTheGravityTerm) {
  const Pendulum plant;
  for (double th : {-2.0, -0.3, 0.0, 0.7, 3.0})
    for (double om : {-5.0, 0.0, 2.0})
      for (double T : {-10.0, 0.0, 4.0}) {
        const Pendulum::State x(th, om);
        const double diff = plant.angular_acceleration(x, T, 5.0, 0.0) - plant.angular_acceleration(x, T, 0.0, 0.0);
        EXPECT_NEAR(diff, 5.0 / (1.0 * 1.0) * std::sin(th), 1e-12);
      }
}

TEST(Pendulum, Eq32Terms) {
  const Pendulum plant;
  const Pendulum::State x(0.4, -1.5);
  // (g/l) sin - mu/(ml^2) theta_dot + T/(ml^2) + n
  EXPECT_NEAR(plant.angular_acceleration(x, 3.0, 0.0, 0.25), 9.81 * std::sin(0.4) + 0.1 * 1.5 + 3.0 + 0.25, 1e-12);
}

TEST(Pendulum, TorqueIsClippedToTheLimit) {
  PendulumParams p;
  p.noise_std = 0.0;
  const Pendulum plant(p);
  const Pendulum::State x(pi, 0.0);
  EXPECT_EQ(plant.step_with_noise(x, 50.0, 0.0, 0.0), plant.step_with_noise(x, 10.0, 0.0, 0.0));
  EXPECT_EQ(plant.clip(-11.0), -10.0);
}

TEST(Pendulum, UprightIsZeroAndThetaIsWrapped) {
  PendulumParams p;
  p.noise_std = 0.0;
  const Pendulum plant(p);
  // At theta = 0 gravity has no torque; from theta = pi - eps moving forward it wraps to -pi.
  EXPECT_NEAR(plant.angular_acceleration(Pendulum::State(0.0, 0.0), 0.0, 0.0, 0.0), 0.0, 1e-15);
  const auto x = plant.step_with_noise(Pendulum::State(pi - 0.01, 2.0), 0.0, 0.0, 0.0);
  EXPECT_LT(x[0], 0.0);
  EXPECT_GE(x[0], -pi);
}

TEST(Pendulum, NoiseIsHeldOverTheStep) {
  // A constant noise n acts like a constant extra torque n m l^2 over the step.
  PendulumParams p;
  const Pendulum plant(p);
  const Pendulum::State x(1.0, 0.5);
  const auto a = plant.step_with_noise(x, 1.0, 0.0, 0.3);
  const auto b = plant.step_with_noise(x, 1.3, 0.0, 0.0);
  EXPECT_NEAR((a - b).norm(), 0.0, 1e-14);
}

TEST(PendulumReward, Eqs30And31) {
  const PendulumTaskParams task;
  const Eigen::Vector2d x(0.2, 1.0);
  // R_l: theta_0 = -45 deg (purple, blue); R_r: +45 deg (cyan, green).
  EXPECT_NEAR(pendulum_reward(task, SubEnvironment::purple, x, 2.0), std::cos(0.2 + pi / 4) - 0.5 * 0.001 * 4.0, 1e-15);
  EXPECT_NEAR(pendulum_reward(task, SubEnvironment::green, x, -3.0), std::cos(0.2 - pi / 4) - 0.5 * 0.001 * 9.0, 1e-15);
  EXPECT_EQ(pendulum_reward(task, SubEnvironment::purple, x, 0), pendulum_reward(task, SubEnvironment::blue, x, 0));
  EXPECT_TRUE(windy(SubEnvironment::blue) && windy(SubEnvironment::green));
  EXPECT_FALSE(windy(SubEnvironment::purple) || windy(SubEnvironment::cyan));
}
