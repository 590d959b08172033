// The two-link walker of Section 4 (Figure 9): a compass-gait robot with one
// hip torque, in the standard model of Goswami et al. (1996) and Garcia et
// al. (1998), extended to legs with any mass distribution.
//
// State x = [theta_L, theta_R, theta_L_dot, theta_R_dot]: each leg's angle from
// the downward vertical at the hip [rad], clockwise positive, so with the robot
// walking in +x a leg in front of the hip has a negative angle (Eqs 35-36: the
// swinging leg is rewarded at -30 deg, the stance leg at +15 deg). Action
// u = [T]: hip torque [N m] on the right leg, with the reaction -T on the left
// leg, clipped to |T| <= torque_limit.
//
// Phases: single-leg support on the stance leg's point foot (no slip, no
// flight phase) until the swing foot strikes the ground (heel strike), then an
// instantaneous, perfectly inelastic impact (the swing foot sticks, the old
// stance foot leaves the ground without an impulse) and the legs swap roles.
//
// Choices the paper leaves open (each a parameter, README "Walker" section):
//   - mass distribution: each leg a uniform rod (centre of mass at mid-leg,
//     radius of gyration l / sqrt(12)), no hip mass: Figure 9 gives only the
//     legs' mass and length.
//   - ground slope: level ground by default (slope 0); the hip torque is the
//     only energy source, as the paper's "walks" on no stated slope implies.
//   - swing-foot scuffing: ignored. A straight-legged compass gait cannot
//     clear the ground at mid-swing; as in every compass-gait study, the swing
//     foot passes through the ground there, and heel strike is only detected
//     with the swing leg in front and at least min_step_angle between the legs.
#pragma once

#include <Eigen/Dense>
#include <numbers>
#include <random>

namespace mosaic::sim {

enum class Leg { left = 0, right = 1 };
inline Leg other(Leg l) { return l == Leg::left ? Leg::right : Leg::left; }
inline const char* name(Leg l) { return l == Leg::left ? "left" : "right"; }

struct WalkerParams {
  double leg_mass = 0.5;                     // m_L = m_R [kg] (Figure 9)
  double leg_length = 0.1016;                // l_L = l_R [m] (Figure 9)
  double com_from_hip = 0.1016 / 2.0;        // b: hip to a leg's centre of mass [m]
  double gyration_radius = 0.1016 / 3.4641016151377544;  // about a leg's centre of mass [m] (uniform rod: l/sqrt 12)
  double hip_mass = 0.0;                     // point mass at the hip [kg]
  double gravity = 9.81;                     // [m/s^2]
  double slope = 0.0;                        // ground slope, downhill in +x [rad]
  double hip_damping = 0.0;                  // viscous torque at the hip [N m s / rad]
  double torque_limit = 0.05;                // |T| <= limit [N m]
  double dt = 0.01;                          // control step [s]
  int substeps = 10;                         // RK4 steps per control step (heel strike is located inside one)
  double min_step_angle = 10.0 * std::numbers::pi / 180.0;  // scuffing rule: legs at least this far apart [rad]
};

struct WalkerState {
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  Leg stance = Leg::left;
};

/// What happened during one control step.
struct WalkerStepEvent {
  bool heel_strike = false;
  Leg landed = Leg::left;       // the leg that struck the ground (the new stance leg)
  double strike_time = 0.0;     // time of the strike within the step [s]
  double step_length = 0.0;     // distance between the feet at the strike [m]
};

class Walker {
 public:
  explicit Walker(WalkerParams p = {}) : p_(p) {}
  const WalkerParams& params() const { return p_; }

  double clip(double T) const;

  /// xdot of single support on `stance` with hip torque T (already clipped).
  Eigen::Vector4d derivative(const Eigen::Vector4d& x, Leg stance, double T) const;

  /// Impact map: velocities just after the swing leg of `old_stance`'s phase
  /// strikes the ground at configuration x; angles are unchanged. Computed from
  /// the impulse balance of the free (floating-hip) robot with the striking
  /// foot brought to rest and no impulse on the trailing foot.
  Eigen::Vector4d impact(const Eigen::Vector4d& x, Leg old_stance) const;

  /// Height of the swing foot above the ground [m] (negative: below).
  double swing_foot_height(const Eigen::Vector4d& x, Leg stance) const;
  /// Hip height above the stance foot, normal to the ground [m].
  double hip_height(const Eigen::Vector4d& x, Leg stance) const;
  /// True when the swing foot is on the ground, in front, with the legs at least min_step_angle apart.
  bool heel_strike_condition(const Eigen::Vector4d& x, Leg stance) const;

  /// One control step of dt with torque T (clipped): RK4 substeps, a heel
  /// strike located by bisection inside the substep where it happens, the
  /// impact applied there and the rest of the step integrated on the new
  /// stance leg. At most one strike per step.
  WalkerStepEvent step(WalkerState& s, double T) const;

  /// Total mechanical energy (kinetic + potential about the stance foot) [J].
  double energy(const Eigen::Vector4d& x, Leg stance) const;
  /// Angular momentum of the whole robot about a ground point `p` (x, y) in the
  /// stance foot's frame, with the stance foot at the origin, counter-clockwise
  /// positive [kg m^2 / s]. Used by the impact test.
  double angular_momentum(const Eigen::Vector4d& x, Leg stance, const Eigen::Vector2d& p) const;
  /// Position of `leg`'s foot in the stance foot's frame [m].
  Eigen::Vector2d foot(const Eigen::Vector4d& x, Leg stance, Leg leg) const;

 private:
  WalkerParams p_;
};

/// Task of Section 4: rewards (Eqs 35-36), falls, initial states.
struct WalkerTaskParams {
  double stance_goal = 15.0 * std::numbers::pi / 180.0;   // stance leg's goal angle [rad]
  double swing_goal = -30.0 * std::numbers::pi / 180.0;   // swinging leg's goal angle [rad]
  double action_cost = 0.1;                                // c of S(u) = 1/2 c T^2
  double trial_seconds = 10.0;                             // trial length [s]
  /// Fall: hip lower than this fraction of the leg length above the stance foot
  /// (about 60 deg of stance-leg lean), or any leg beyond fall_leg_angle.
  double fall_hip_height = 0.5;
  double fall_leg_angle = 80.0 * std::numbers::pi / 180.0;
  /// Initial states: just after a left heel strike, stance (left) leg angle
  /// ~ -U[a0, a1], swing leg mirrored, stance and swing angular velocities
  /// uniform in the given ranges [rad/s].
  double initial_angle_min = 8.0 * std::numbers::pi / 180.0;
  double initial_angle_max = 16.0 * std::numbers::pi / 180.0;
  double initial_stance_rate_min = 2.5, initial_stance_rate_max = 3.5;
  double initial_swing_rate_min = -1.0, initial_swing_rate_max = 1.0;
  /// Which of those draws become trial starts (walker_starts.hpp): `feasible`
  /// (default) keeps, in the order drawn, only those from which some torque
  /// sequence of the first-step search makes a first step (rejection sampling
  /// on the same random stream); `shipped` keeps every draw, as before.
  enum class StartDistribution { feasible, shipped };
  StartDistribution start_distribution = StartDistribution::feasible;
  /// The search's torque sequences: zero torque, and bang-bang at +-torque_limit
  /// with at most this many sign switches, each at a control-step boundary.
  int feasibility_switches = 1;
};

/// Eqs 35-36: R_L while the left leg swings (stance right), R_R while the
/// right leg swings; S(u) = 1/2 c T^2. `swinging` is the leg in the air.
double walker_reward(const WalkerTaskParams& task, Leg swinging, const Eigen::Vector4d& x, double T);

bool walker_fallen(const Walker& w, const WalkerTaskParams& task, const WalkerState& s);

/// A random initial state of the kind described in WalkerTaskParams.
/// The trailing (right) foot starts on the ground: theta_R = 2 slope - theta_L.
WalkerState random_walker_state(const WalkerTaskParams& task, double slope, std::mt19937_64& rng);

}  // namespace mosaic::sim
