#include "pendulum.hpp"

#include <algorithm>
#include <cmath>

#include "mosaic/task/integrators.hpp"
#include "mosaic/core/state_space.hpp"

namespace mosaic::sim {

const char* name(SubEnvironment s) {
  switch (s) {
    case SubEnvironment::purple: return "purple";
    case SubEnvironment::cyan: return "cyan";
    case SubEnvironment::blue: return "blue";
    case SubEnvironment::green: return "green";
  }
  return "?";
}

double Pendulum::angular_acceleration(const State& x, double T, double w, double n) const {
  const double m = p_.mass, l = p_.length;
  return (p_.gravity / l + w / (m * l)) * std::sin(x[0]) - p_.friction / (m * l * l) * x[1] + T / (m * l * l) + n;
}

Pendulum::State Pendulum::step_with_noise(const State& x, double T, double w, double n) const {
  const double Tc = clip(T);
  State next = rk4_step(x, p_.dt, [&](const State& s) { return State(s[1], angular_acceleration(s, Tc, w, n)); });
  next[0] = wrap_angle(next[0]);
  return next;
}

Pendulum::State Pendulum::step(const State& x, double T, bool wind, std::mt19937_64& rng) const {
  std::normal_distribution<double> noise(0.0, p_.noise_std);
  const double n = p_.noise_std > 0.0 ? noise(rng) : 0.0;
  return step_with_noise(x, T, wind ? p_.wind : 0.0, n);
}

double pendulum_reward(const PendulumTaskParams& task, SubEnvironment s, const Eigen::Vector2d& x, double T) {
  const double theta0 = leans_left(s) ? -task.goal_angle : task.goal_angle;
  return std::cos(x[0] - theta0) - 0.5 * task.action_cost * T * T;
}

}  // namespace mosaic::sim
