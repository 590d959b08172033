// Geometry of a state space with some periodic coordinates (the pendulum's
// theta; the walker's leg angles are not periodic).
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <vector>

namespace mosaic {

/// Wraps an angle [rad] into [-pi, pi).
inline double wrap_angle(double a) {
  constexpr double pi = std::numbers::pi, two_pi = 2.0 * std::numbers::pi;
  // Fast path for the common case of at most one turn away.
  if (a >= -pi && a < pi) return a;
  if (a >= pi && a < 3.0 * pi) {
    const double r = a - two_pi;
    if (r >= -pi && r < pi) return r;
  }
  if (a < -pi && a >= -3.0 * pi) {
    const double r = a + two_pi;
    if (r >= -pi && r < pi) return r;
  }
  a = std::fmod(a + pi, two_pi);
  if (a < 0) a += two_pi;
  return a - std::numbers::pi;
}

struct StateSpace {
  /// periodic[d] true: coordinate d is an angle of period 2 pi [rad].
  std::vector<bool> periodic;

  int dim() const { return static_cast<int>(periodic.size()); }

  /// a ⊖ b: the difference, wrapped into [-pi, pi) on periodic coordinates.
  template <class A, class B, class Out>
  void difference(const A& a, const B& b, Out& out) const {
    for (int d = 0; d < dim(); ++d) {
      const double diff = a[d] - b[d];
      out[d] = periodic[d] ? wrap_angle(diff) : diff;
    }
  }
};

}  // namespace mosaic
