// An optimal reference for the pendulum swing-up of Section 3 (issue 13,
// item 4): the optimal expected cumulative reward of one trial, computed by
// finite-horizon dynamic programming on a grid over (theta, theta_dot).
//
// The quantity is exactly a trial's cumulative reward as trials.csv reports
// it (run_pendulum_seed): over the trial's `steps` control steps,
//   sum_k r(x_k, T_k) dt, r of Eqs 30-31 with the clipped torque T_k,
// minus over_rotation_penalty when |theta_dot| > over_rotation_speed after a
// step, which ends the trial. Hence, with V_0 = 0 and n steps left,
//   V_n(x) = max_a [ r(x, T_a) dt + E_noise( |theta_dot'| > W ? -penalty : V_{n-1}(x') ) ],
//   x' = Pendulum::step_with_noise(x, T_a, w, noise),
// the noise N(0, noise_std^2) on theta_ddot held over the step (Eq 32) and
// integrated by Gauss-Hermite quadrature; V_{n-1} between grid nodes is the
// bilinear interpolant (theta periodic). The optimum is the mean of V_steps
// over the paper's start distribution (theta ~ U[-a, a], theta_dot ~ U[-b, b],
// random_initial_state), integrated exactly over the grid cells.
//
// The grid: n nodes per axis, theta_i = -pi + i 2 pi / n (periodic),
// theta_dot_j = -W + j 2 W / (n - 1), W = over_rotation_speed: states beyond
// W end the trial, so no value is needed there. Actions: `actions` torques
// evenly spaced over [-torque_limit, torque_limit] [N m].
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "pendulum.hpp"

namespace mosaic::sim::reference {

/// Gauss-Hermite rule for the standard normal density (probabilists'
/// Hermite polynomials, Golub-Welsch): E[f(z)] ~ sum_q weights[q] f(nodes[q]),
/// exact for polynomials of degree <= 2 n - 1.
struct Quadrature {
  std::vector<double> nodes, weights;
};
Quadrature gauss_hermite(int n);

/// One sub-environment's trial: plant (Eq 32), task (Eqs 30-31, trial length,
/// over-rotation rule, start distribution).
struct Problem {
  PendulumParams plant;
  PendulumTaskParams task;
  SubEnvironment sub_environment = SubEnvironment::purple;
  /// Control steps of a trial: lround(trial_seconds / dt), as run_pendulum_seed.
  int steps() const;
};

struct Settings {
  int grid = 101;             // nodes per axis (>= 3)
  int actions = 41;           // torque levels (>= 2), endpoints at +-torque_limit
  int quadrature_nodes = 5;   // Gauss-Hermite nodes over the noise (1 when noise_std = 0)
  int jobs = 1;               // worker threads (std::thread), each on a range of states
  /// Keep V_n for every n (float), needed by simulate_greedy; costs
  /// (steps + 1) (grid + 1) grid 4 bytes.
  bool keep_values = false;
  /// Horizon override for tests (0: Problem::steps()).
  int horizon = 0;
};

/// The state grid and its bilinear interpolation. Value tables have
/// (n + 1) rows of n theta_dot nodes: row n repeats row 0, so that the
/// periodic theta neighbour of the last row is one row further.
struct Grid {
  int n = 0;
  double speed_limit = 0.0;  // W [rad/s]

  double h_theta() const;
  double h_speed() const;
  double theta(int i) const;
  double speed(int j) const;
  int states() const { return n * n; }
  int table_size() const { return (n + 1) * n; }
  /// Index of node (i, j) in a value table.
  int index(int i, int j) const { return i * n + j; }

  /// The cell holding x (|x[1]| <= W) and the bilinear weights of its corners
  /// c, c + 1 (next theta_dot), c + n (next theta), c + n + 1.
  struct Cell {
    int corner = 0;
    double w[4] = {0, 0, 0, 0};
  };
  Cell locate(const Eigen::Vector2d& x) const;
  /// Bilinear interpolant of a value table at x (|x[1]| <= W).
  template <class T>
  double interpolate(const std::vector<T>& table, const Eigen::Vector2d& x) const {
    const Cell c = locate(x);
    return c.w[0] * table[c.corner] + c.w[1] * table[c.corner + 1] + c.w[2] * table[c.corner + n] +
           c.w[3] * table[c.corner + n + 1];
  }
  /// Weights over the table's nodes (rows 0..n-1) of the exact mean of the
  /// bilinear interpolant over theta ~ U[-a, a], theta_dot ~ U[-b, b]
  /// (a <= pi, b <= W): per axis, the integrals of the hat functions over
  /// the interval divided by its length (for a = pi every theta node has 1 / n).
  std::vector<double> start_weights(double theta_range, double theta_dot_range) const;
};

struct Solution {
  Grid grid;
  int steps = 0;
  std::vector<double> torques;  // the action set [N m]
  Quadrature quadrature;        // over z = noise / noise_std
  std::vector<double> value;    // V_steps, a value table
  /// V_0..V_steps as float tables when Settings::keep_values.
  std::vector<std::vector<float>> values;
  /// Mean of V_steps over the start distribution (the optimum).
  double optimum = 0.0;
  /// Stored interpolation cells, summed over actions and states (memory and
  /// work of one Bellman step).
  long long transition_cells = 0;

  /// Q_n(x, a): r dt plus the expected value of the next state with n - 1
  /// steps left, from the plant's step and the quadrature (needs `values`).
  double q_value(const Problem& problem, const Eigen::Vector2d& x, int a, int steps_left) const;
  /// argmax_a Q_n(x, a).
  int greedy_action(const Problem& problem, const Eigen::Vector2d& x, int steps_left) const;
};

/// Runs the dynamic programme. Throws std::invalid_argument on bad settings
/// (grid < 3, actions < 2, quadrature < 1, jobs < 1, horizon < 0, b > W).
Solution solve(const Problem& problem, const Settings& settings);

/// Monte-Carlo check of a solution on the plant itself: `trials` trials from
/// draw_start, each run as run_pendulum_seed runs one (Pendulum::step with
/// random noise, the reward sum times dt, the over-rotation rule and penalty)
/// under the greedy policy of `solution` (needs keep_values). The DP value at
/// each start is kept too, so the two can be compared start by start.
struct PolicyCheck {
  int trials = 0;
  double mean_return = 0.0, std_return = 0.0;  // the greedy policy's cumulative reward
  double mean_value = 0.0;                     // the DP's V_steps at the same starts
  double mean_difference = 0.0, std_difference = 0.0;  // return - value, per start
  int over_rotations = 0;
};
/// Trial t draws its start and its noise from its own stream
/// (std::seed_seq{seed, t}), so the result does not depend on `jobs`.
PolicyCheck simulate_greedy(const Problem& problem, const Solution& solution, int trials,
                            const std::function<Eigen::Vector2d(std::mt19937_64&)>& draw_start,
                            std::uint64_t seed, int jobs = 1);

}  // namespace mosaic::sim::reference
