// Pendulum with wind (Section 3, Eq 32, Figure 2) and its reward (Eqs 30-31).
//
// State x = [theta, theta_dot]: theta [rad], 0 upright, wrapped to [-pi, pi);
// theta_dot [rad/s]. Action u = [T], hip torque [N m], clipped to |T| <= limit.
//   theta_ddot = (g/l + w/(m l)) sin(theta) - mu/(m l^2) theta_dot + T/(m l^2) + n,
//   n ~ N(0, noise_std^2) drawn once per control step and held over it,
// integrated by RK4 with dt. Wind w = 0 N (F_nowind) or 5 N (F_wind).
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <numbers>
#include <random>
#include <string>

namespace mosaic::sim {

struct PendulumParams {
  double mass = 1.0;           // m [kg]
  double length = 1.0;         // l [m]
  double friction = 0.1;       // mu [N m s / rad]
  double gravity = 9.81;       // g [m/s^2]
  double torque_limit = 10.0;  // |T| <= limit [N m]
  double noise_std = 0.1;      // std of the system noise on theta_ddot [rad/s^2]
  double dt = 0.05;            // control and integration step [s]
  double wind = 5.0;           // w of F_wind [N]; F_nowind has 0
};

/// The four sub-environments of Figure 2b: (reward function, dynamics).
enum class SubEnvironment { purple = 0, cyan = 1, blue = 2, green = 3 };
constexpr int kSubEnvironments = 4;
const char* name(SubEnvironment s);
/// True for R_l (theta_0 = -45 deg): purple and blue.
inline bool leans_left(SubEnvironment s) { return s == SubEnvironment::purple || s == SubEnvironment::blue; }
inline bool windy(SubEnvironment s) { return s == SubEnvironment::blue || s == SubEnvironment::green; }

struct PendulumTaskParams {
  double goal_angle = 45.0 * std::numbers::pi / 180.0;  // |theta_0| of R_l, R_r (Eq 30) [rad]
  double action_cost = 0.001;                            // c of S(u) = 1/2 c T^2 (Eq 31)
  double trial_seconds = 10.0;                           // trial length [s]
  double over_rotation_speed = 3.0 * std::numbers::pi;   // |theta_dot| above this ends a trial [rad/s]
  /// Over-rotation cost (Doya 2000): reward -1 for 1 s, i.e. this much is
  /// added to the trial's cumulative reward; the paper does not say.
  double over_rotation_penalty = 1.0;
  double over_rotation_penalty_seconds = 1.0;
  double initial_theta_range = std::numbers::pi;           // theta(0) ~ U[-a, a] [rad]
  double initial_theta_dot_range = 2.0 * std::numbers::pi;  // theta_dot(0) ~ U[-b, b] [rad/s]
};

class Pendulum {
 public:
  using State = Eigen::Vector2d;

  explicit Pendulum(PendulumParams p = {}) : p_(p) {}
  const PendulumParams& params() const { return p_; }

  /// Angular acceleration of Eq 32 [rad/s^2] for torque T [N m] (already
  /// clipped), wind w [N] and noise n [rad/s^2].
  double angular_acceleration(const State& x, double T, double w, double n) const;

  /// One control step: clip T, draw the noise, integrate RK4 over dt, wrap theta.
  State step(const State& x, double T, bool wind, std::mt19937_64& rng) const;
  /// Same, with the noise given (tests and replay).
  State step_with_noise(const State& x, double T, double w, double n) const;

  double clip(double T) const { return std::clamp(T, -p_.torque_limit, p_.torque_limit); }
  /// d xdot / d u from the motion equation: [0, 1/(m l^2)] (flat RL, Section 3.3).
  Eigen::Vector2d input_jacobian() const { return {0.0, 1.0 / (p_.mass * p_.length * p_.length)}; }

 private:
  PendulumParams p_;
};

/// r = cos(theta - theta_0) - 1/2 c T^2 (Eqs 30-31) for sub-environment s.
double pendulum_reward(const PendulumTaskParams& task, SubEnvironment s, const Eigen::Vector2d& x, double T);

}  // namespace mosaic::sim
