// Normalized Gaussian network (NGNet, Doya 2000) on a 2-D grid: the value
// function of each RL module (Section 3.2).
//
//   V(x) = sum_{m,n} W_mn phi_mn(x),  phi_mn = b_mn / sum b,
//   b_mn(x) = exp(-((x0 - c0_m)/s0)^2 - ((x1 - c1_n)/s1)^2)
//
// with s the grid spacing. The Gaussians are separable, so the normalised
// basis is the outer product a c^T of two normalised 1-D bases:
// phi_mn = a_m c_n. That costs 2 x n exps instead of n^2 and is exact.
// Coordinate 0 may be periodic (the pendulum's theta): its centres cover
// [-pi, pi) and differences are wrapped.
#pragma once

#include <Eigen/Dense>

namespace mosaic {

struct NGNetAxis {
  int centres = 15;
  double low = -3.14159265358979323846;  // first centre (non-periodic) or period start
  double high = 3.14159265358979323846;  // last centre (non-periodic) or period end
  bool periodic = false;
};

struct NGNetGrid {
  NGNetAxis axis0{15, -3.14159265358979323846, 3.14159265358979323846, true};
  NGNetAxis axis1{15, -3.0 * 3.14159265358979323846, 3.0 * 3.14159265358979323846, false};
};

/// The normalised basis at one state, with its gradient.
struct NGNetBasis {
  Eigen::VectorXd a, da;  // phi factor along axis 0 and d/dx0
  Eigen::VectorXd c, dc;  // phi factor along axis 1 and d/dx1
};

class NGNet2D {
 public:
  NGNet2D() = default;
  explicit NGNet2D(const NGNetGrid& grid);

  int rows() const { return static_cast<int>(c0_.size()); }
  int cols() const { return static_cast<int>(c1_.size()); }
  int parameters() const { return rows() * cols(); }

  void evaluate(const Eigen::Ref<const Eigen::Vector2d>& x, NGNetBasis& out) const;

  /// V(x) = a^T W c.
  static double value(const Eigen::MatrixXd& W, const NGNetBasis& b) { return b.a.dot(W * b.c); }
  /// dV/dx = [a'^T W c, a^T W c'].
  static Eigen::Vector2d gradient(const Eigen::MatrixXd& W, const NGNetBasis& b);

 private:
  void axis(const Eigen::VectorXd& centres, double spacing, bool periodic, double x, Eigen::VectorXd& f,
            Eigen::VectorXd& df) const;
  Eigen::VectorXd c0_, c1_;
  double s0_ = 1.0, s1_ = 1.0;
  bool periodic0_ = false, periodic1_ = false;
};

}  // namespace mosaic
