#include "walker.hpp"

#include <algorithm>
#include <cmath>

#include "mosaic/task/integrators.hpp"

namespace mosaic::sim {

namespace {

// Stance/swing view of x: s, w angles; sd, wd rates.
struct Phase {
  double s, w, sd, wd;
};
Phase phase_of(const Eigen::Vector4d& x, Leg stance) {
  if (stance == Leg::left) return {x[0], x[1], x[2], x[3]};
  return {x[1], x[0], x[3], x[2]};
}
int index(Leg l) { return l == Leg::left ? 0 : 1; }

// Unit vector from the hip to a foot of a leg at angle theta, and its derivative.
Eigen::Vector2d down(double th) { return {-std::sin(th), -std::cos(th)}; }
Eigen::Vector2d down_dot(double th) { return {-std::cos(th), std::sin(th)}; }

}  // namespace

double Walker::clip(double T) const { return std::clamp(T, -p_.torque_limit, p_.torque_limit); }

Eigen::Vector4d Walker::derivative(const Eigen::Vector4d& x, Leg stance, double T) const {
  const double m = p_.leg_mass, l = p_.leg_length, b = p_.com_from_hip, a = l - b, g = p_.gravity;
  const double I = m * p_.gyration_radius * p_.gyration_radius, mH = p_.hip_mass;
  const Phase q = phase_of(x, stance);
  // Generalised forces: T on the right leg, -T on the left; hip damping on the
  // relative rate theta_R_dot - theta_L_dot.
  const double hip = T - p_.hip_damping * (x[3] - x[2]);
  const double Q_right = hip, Q_left = -hip;
  const double Qs = stance == Leg::left ? Q_left : Q_right;
  const double Qw = stance == Leg::left ? Q_right : Q_left;
  // Lagrange's equations of single support (Goswami et al. 1996, with the
  // legs' own inertia I about their centres of mass).
  const double c = std::cos(q.s - q.w), sn = std::sin(q.s - q.w);
  const double M11 = m * a * a + I + (mH + m) * l * l, M22 = m * b * b + I, M12 = -m * l * b * c;
  const double h1 = -m * l * b * sn * q.wd * q.wd - g * (m * a + (mH + m) * l) * std::sin(q.s);
  const double h2 = m * l * b * sn * q.sd * q.sd + g * m * b * std::sin(q.w);
  const double r1 = Qs - h1, r2 = Qw - h2;
  const double det = M11 * M22 - M12 * M12;
  const double sdd = (M22 * r1 - M12 * r2) / det;
  const double wdd = (M11 * r2 - M12 * r1) / det;
  Eigen::Vector4d xd;
  xd[0] = x[2];
  xd[1] = x[3];
  xd[2 + index(stance)] = sdd;
  xd[2 + index(other(stance))] = wdd;
  return xd;
}

Eigen::Vector4d Walker::impact(const Eigen::Vector4d& x, Leg old_stance) const {
  const double m = p_.leg_mass, l = p_.leg_length, b = p_.com_from_hip;
  const double I = m * p_.gyration_radius * p_.gyration_radius;
  const int st = index(old_stance), sw = 1 - st;
  const double th[2] = {x[0], x[1]};
  // Extended coordinates q_e = [x_H, y_H, theta_L, theta_R]; before the impact
  // the hip moves with the stance leg pinned at its foot.
  Eigen::Vector4d qd;
  qd.head<2>() = -l * down_dot(th[st]) * x[2 + st];
  qd[2] = x[2];
  qd[3] = x[3];
  Eigen::Matrix4d Me = Eigen::Matrix4d::Zero();
  Me.topLeftCorner<2, 2>() += p_.hip_mass * Eigen::Matrix2d::Identity();
  for (int i = 0; i < 2; ++i) {
    Eigen::Matrix<double, 2, 4> J = Eigen::Matrix<double, 2, 4>::Zero();
    J.leftCols<2>().setIdentity();
    J.col(2 + i) = b * down_dot(th[i]);
    Me += m * J.transpose() * J;
    Me(2 + i, 2 + i) += I;
  }
  // Striking foot: velocity J_f q_e. Impulse balance Me (qd+ - qd-) = J_f^T F, J_f qd+ = 0.
  Eigen::Matrix<double, 2, 4> Jf = Eigen::Matrix<double, 2, 4>::Zero();
  Jf.leftCols<2>().setIdentity();
  Jf.col(2 + sw) = l * down_dot(th[sw]);
  Eigen::Matrix<double, 6, 6> K = Eigen::Matrix<double, 6, 6>::Zero();
  K.topLeftCorner<4, 4>() = Me;
  K.topRightCorner<4, 2>() = -Jf.transpose();
  K.bottomLeftCorner<2, 4>() = Jf;
  Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
  rhs.head<4>() = Me * qd;
  const Eigen::Matrix<double, 6, 1> sol = K.partialPivLu().solve(rhs);
  Eigen::Vector4d out = x;
  out[2] = sol[2];
  out[3] = sol[3];
  return out;
}

Eigen::Vector2d Walker::foot(const Eigen::Vector4d& x, Leg stance, Leg leg) const {
  if (leg == stance) return Eigen::Vector2d::Zero();
  const Phase q = phase_of(x, stance);
  const double l = p_.leg_length;
  return Eigen::Vector2d(l * std::sin(q.s), l * std::cos(q.s)) + l * down(q.w);
}

double Walker::swing_foot_height(const Eigen::Vector4d& x, Leg stance) const {
  const Eigen::Vector2d f = foot(x, stance, other(stance));
  // Ground through the stance foot, falling in +x with the slope.
  return f.y() * std::cos(p_.slope) + f.x() * std::sin(p_.slope);
}

double Walker::hip_height(const Eigen::Vector4d& x, Leg stance) const {
  return p_.leg_length * std::cos(phase_of(x, stance).s - p_.slope);
}

bool Walker::heel_strike_condition(const Eigen::Vector4d& x, Leg stance) const {
  const Phase q = phase_of(x, stance);
  const Eigen::Vector2d f = foot(x, stance, other(stance));
  const double ahead = f.x() * std::cos(p_.slope) - f.y() * std::sin(p_.slope);
  return swing_foot_height(x, stance) <= 0.0 && ahead > 0.0 && q.s - q.w >= p_.min_step_angle;
}

WalkerStepEvent Walker::step(WalkerState& s, double T) const {
  T = clip(T);
  WalkerStepEvent ev;
  const double h = p_.dt / p_.substeps;
  double t = 0.0;
  auto rk = [&](const Eigen::Vector4d& x, Leg stance, double dt) {
    return rk4_step(x, dt, [&](const Eigen::Vector4d& y) { return derivative(y, stance, T); });
  };
  for (int i = 0; i < p_.substeps; ++i) {
    const Eigen::Vector4d next = rk(s.x, s.stance, h);
    // A strike is the swing foot coming down through the ground from above:
    // with the stance leg already past vertical, a late swing leg passes the
    // stance leg below the ground (scuffing, ignored) and is not a strike.
    if (!ev.heel_strike && swing_foot_height(s.x, s.stance) > 0.0 && heel_strike_condition(next, s.stance)) {
      // Locate the strike: the time in (0, h] where the swing foot reaches the ground.
      double lo = 0.0, hi = h;
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (swing_foot_height(rk(s.x, s.stance, mid), s.stance) <= 0.0)
          hi = mid;
        else
          lo = mid;
      }
      const Eigen::Vector4d pre = rk(s.x, s.stance, hi);
      ev.heel_strike = true;
      ev.landed = other(s.stance);
      ev.strike_time = t + hi;
      ev.step_length = foot(pre, s.stance, ev.landed).norm();
      s.x = impact(pre, s.stance);
      s.stance = ev.landed;
      if (h - hi > 0.0) s.x = rk(s.x, s.stance, h - hi);
    } else {
      s.x = next;
    }
    t += h;
  }
  return ev;
}

double Walker::energy(const Eigen::Vector4d& x, Leg stance) const {
  const double m = p_.leg_mass, l = p_.leg_length, b = p_.com_from_hip, a = l - b, g = p_.gravity;
  const double I = m * p_.gyration_radius * p_.gyration_radius, mH = p_.hip_mass;
  const Phase q = phase_of(x, stance);
  const double M11 = m * a * a + I + (mH + m) * l * l, M22 = m * b * b + I, M12 = -m * l * b * std::cos(q.s - q.w);
  const double kinetic = 0.5 * M11 * q.sd * q.sd + 0.5 * M22 * q.wd * q.wd + M12 * q.sd * q.wd;
  const double potential = g * ((m * a + (mH + m) * l) * std::cos(q.s) - m * b * std::cos(q.w));
  return kinetic + potential;
}

double Walker::angular_momentum(const Eigen::Vector4d& x, Leg stance, const Eigen::Vector2d& p) const {
  // Computed body by body from positions and velocities (independently of the
  // impact map's matrices): sum m (r - p) x v + I omega_z, omega_z = -theta_dot.
  const double m = p_.leg_mass, l = p_.leg_length, b = p_.com_from_hip;
  const double I = m * p_.gyration_radius * p_.gyration_radius;
  const Phase q = phase_of(x, stance);
  const Eigen::Vector2d hip(l * std::sin(q.s), l * std::cos(q.s));
  const Eigen::Vector2d hip_v = l * q.sd * Eigen::Vector2d(std::cos(q.s), -std::sin(q.s));
  auto cross = [&](const Eigen::Vector2d& r, const Eigen::Vector2d& v) {
    return (r.x() - p.x()) * v.y() - (r.y() - p.y()) * v.x();
  };
  double H = p_.hip_mass * cross(hip, hip_v);
  for (int i = 0; i < 2; ++i) {
    const double th = x[i], thd = x[2 + i];
    const Eigen::Vector2d r = hip + b * down(th);
    const Eigen::Vector2d v = hip_v + b * thd * down_dot(th);
    H += m * cross(r, v) - I * thd;
  }
  return H;
}

double walker_reward(const WalkerTaskParams& task, Leg swinging, const Eigen::Vector4d& x, double T) {
  const int sw = index(swinging), st = 1 - sw;
  const double e_sw = x[sw] - task.swing_goal, e_st = x[st] - task.stance_goal;
  return -e_sw * e_sw - e_st * e_st - 0.5 * task.action_cost * T * T;
}

bool walker_fallen(const Walker& w, const WalkerTaskParams& task, const WalkerState& s) {
  if (!s.x.allFinite()) return true;
  if (w.hip_height(s.x, s.stance) < task.fall_hip_height * w.params().leg_length) return true;
  return std::abs(s.x[0]) > task.fall_leg_angle || std::abs(s.x[1]) > task.fall_leg_angle;
}

WalkerState random_walker_state(const WalkerTaskParams& task, double slope, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> angle(task.initial_angle_min, task.initial_angle_max);
  std::uniform_real_distribution<double> stance_rate(task.initial_stance_rate_min, task.initial_stance_rate_max);
  std::uniform_real_distribution<double> swing_rate(task.initial_swing_rate_min, task.initial_swing_rate_max);
  WalkerState s;
  s.stance = Leg::left;
  const double a = angle(rng);
  const double stance_rate_0 = stance_rate(rng);
  s.x << -a, 2.0 * slope + a, stance_rate_0, swing_rate(rng);
  return s;
}

}  // namespace mosaic::sim
