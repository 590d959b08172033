// Fixed-step integrators for plant dynamics.
#pragma once

namespace mosaic::sim {

/// One classical fourth-order Runge-Kutta step of x' = f(x) over dt.
/// f is called four times; inputs (torque, noise) are held over the step.
template <class State, class F>
State rk4_step(const State& x, double dt, F&& f) {
  const State k1 = f(x);
  const State k2 = f(State(x + 0.5 * dt * k1));
  const State k3 = f(State(x + 0.5 * dt * k2));
  const State k4 = f(State(x + dt * k3));
  return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace mosaic::sim
