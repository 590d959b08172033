#include "mosaic/core/ngnet.hpp"

#include <cmath>
#include <stdexcept>

#include "mosaic/core/state_space.hpp"

namespace mosaic {

namespace {
Eigen::VectorXd centres_of(const NGNetAxis& ax, double& spacing) {
  if (ax.centres < 2 || !(ax.high > ax.low)) throw std::invalid_argument("an NGNet axis needs >= 2 centres and high > low");
  Eigen::VectorXd c(ax.centres);
  if (ax.periodic) {
    spacing = (ax.high - ax.low) / ax.centres;
    for (int i = 0; i < ax.centres; ++i) c[i] = ax.low + i * spacing;
  } else {
    spacing = (ax.high - ax.low) / (ax.centres - 1);
    for (int i = 0; i < ax.centres; ++i) c[i] = ax.low + i * spacing;
  }
  return c;
}
}  // namespace

NGNet2D::NGNet2D(const NGNetGrid& g) {
  c0_ = centres_of(g.axis0, s0_);
  c1_ = centres_of(g.axis1, s1_);
  periodic0_ = g.axis0.periodic;
  periodic1_ = g.axis1.periodic;
}

void NGNet2D::axis(const Eigen::VectorXd& centres, double s, bool periodic, double x, Eigen::VectorXd& f,
                   Eigen::VectorXd& df) const {
  const Eigen::Index n = centres.size();
  f.resize(n);
  df.resize(n);
  double sum = 0.0, dsum = 0.0;
  const double inv_s2 = 1.0 / (s * s);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double d = periodic ? wrap_angle(x - centres[i]) : x - centres[i];
    const double g = std::exp(-d * d * inv_s2);
    const double dg = -2.0 * d * inv_s2 * g;
    f[i] = g;
    df[i] = dg;
    sum += g;
    dsum += dg;
  }
  if (!(sum > 1e-300)) {  // far outside a non-periodic grid: nearest centre takes all
    Eigen::Index best = x < centres[0] ? 0 : n - 1;
    f.setZero();
    df.setZero();
    f[best] = 1.0;
    return;
  }
  // (g / G)' = (g' G - g G') / G^2
  df = (df * sum - f * dsum) / (sum * sum);
  f /= sum;
}

void NGNet2D::evaluate(const Eigen::Ref<const Eigen::Vector2d>& x, NGNetBasis& out) const {
  axis(c0_, s0_, periodic0_, x[0], out.a, out.da);
  axis(c1_, s1_, periodic1_, x[1], out.c, out.dc);
}

Eigen::Vector2d NGNet2D::gradient(const Eigen::MatrixXd& W, const NGNetBasis& b) {
  const Eigen::VectorXd Wc = W * b.c;
  return {b.da.dot(Wc), b.a.dot(W * b.dc)};
}

}  // namespace mosaic
