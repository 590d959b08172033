#include "reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>

#include "mosaic/core/state_space.hpp"

namespace mosaic::sim::reference {

Quadrature gauss_hermite(int n) {
  if (n < 1) throw std::invalid_argument("gauss_hermite: need at least one node, got " + std::to_string(n));
  // Golub-Welsch: the nodes are the eigenvalues of the Jacobi matrix of the
  // recurrence He_{k+1} = z He_k - k He_{k-1}; the weights are the squared
  // first components of its unit eigenvectors (the density has mass 1).
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
  for (int k = 1; k < n; ++k) J(k - 1, k) = J(k, k - 1) = std::sqrt(static_cast<double>(k));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J);
  Quadrature q;
  for (int k = 0; k < n; ++k) {
    q.nodes.push_back(eig.eigenvalues()[k]);
    q.weights.push_back(eig.eigenvectors()(0, k) * eig.eigenvectors()(0, k));
  }
  return q;
}

int Problem::steps() const { return static_cast<int>(std::lround(task.trial_seconds / plant.dt)); }

double Grid::h_theta() const { return 2.0 * std::numbers::pi / n; }
double Grid::h_speed() const { return 2.0 * speed_limit / (n - 1); }
double Grid::theta(int i) const { return -std::numbers::pi + i * h_theta(); }
double Grid::speed(int j) const { return -speed_limit + j * h_speed(); }

Grid::Cell Grid::locate(const Eigen::Vector2d& x) const {
  const double u = (wrap_angle(x[0]) + std::numbers::pi) / h_theta();
  const double iu = std::floor(u);
  const double ft = std::clamp(u - iu, 0.0, 1.0);
  int i0 = static_cast<int>(iu) % n;
  if (i0 < 0) i0 += n;
  const double v = (x[1] + speed_limit) / h_speed();
  const int j0 = std::clamp(static_cast<int>(std::floor(v)), 0, n - 2);
  const double fs = std::clamp(v - j0, 0.0, 1.0);
  Cell c;
  c.corner = index(i0, j0);
  c.w[0] = (1 - ft) * (1 - fs);
  c.w[1] = (1 - ft) * fs;
  c.w[2] = ft * (1 - fs);
  c.w[3] = ft * fs;
  return c;
}

namespace {

/// Integrals over [lo, hi] of the two hat functions of the cell [x0, x0 + h]
/// (1 - t and t, t = (x - x0) / h), for x0 <= lo <= hi <= x0 + h.
std::pair<double, double> hat_integrals(double x0, double h, double lo, double hi) {
  const double ta = (lo - x0) / h, tb = (hi - x0) / h;
  const double upper = 0.5 * h * (tb * tb - ta * ta);
  return {(hi - lo) - upper, upper};
}

/// Per-node weights of the mean of a piecewise-linear interpolant over
/// U[-range, range], nodes x0 + k h, k = 0..cells (periodic: node `cells`
/// is node 0).
std::vector<double> axis_weights(double x0, double h, int nodes, int cells, bool periodic, double range) {
  std::vector<double> w(nodes, 0.0);
  for (int k = 0; k < cells; ++k) {
    const double a = x0 + k * h, b = a + h;
    const double lo = std::max(a, -range), hi = std::min(b, range);
    if (hi <= lo) continue;
    const auto [left, right] = hat_integrals(a, h, lo, hi);
    w[k] += left / (2 * range);
    w[periodic ? (k + 1) % nodes : k + 1] += right / (2 * range);
  }
  return w;
}

/// The Bellman operator's fixed data for a range of states: per (state,
/// action) the immediate part r dt - penalty P(over-rotation), and the
/// probability-weighted corner weights of the cells the quadrature's next
/// states fall into (each cell once).
struct Chunk {
  int first = 0, last = 0;  // states [first, last), s = i n + j
  std::vector<double> immediate;
  std::vector<std::uint32_t> offset;  // cells of (s, a): offset[k] .. offset[k + 1]
  std::vector<std::int32_t> corner;
  std::vector<float> weight;  // 4 per cell
};

void build_chunk(const Problem& p, const Grid& g, const std::vector<double>& torques, const Quadrature& quad, Chunk& ch) {
  const Pendulum plant(p.plant);
  const double w = windy(p.sub_environment) ? p.plant.wind : 0.0;
  const double dt = p.plant.dt, penalty = p.task.over_rotation_penalty;
  const int A = static_cast<int>(torques.size()), Q = static_cast<int>(quad.nodes.size());
  const size_t pairs = static_cast<size_t>(ch.last - ch.first) * A;
  ch.immediate.resize(pairs);
  ch.offset.assign(1, 0);
  ch.offset.reserve(pairs + 1);
  ch.corner.reserve(pairs * 5 / 4);
  ch.weight.reserve(pairs * 5);
  std::vector<int> local_corner(Q);
  std::vector<double> local_weight(4 * Q);
  for (int s = ch.first; s < ch.last; ++s) {
    const Eigen::Vector2d x(g.theta(s / g.n), g.speed(s % g.n));
    for (int a = 0; a < A; ++a) {
      const double T = plant.clip(torques[a]);
      double p_over = 0.0;
      int cells = 0;
      for (int q = 0; q < Q; ++q) {
        const Eigen::Vector2d next = plant.step_with_noise(x, T, w, p.plant.noise_std * quad.nodes[q]);
        if (std::abs(next[1]) > g.speed_limit) {
          p_over += quad.weights[q];
          continue;
        }
        const Grid::Cell c = g.locate(next);
        int k = 0;
        while (k < cells && local_corner[k] != c.corner) ++k;
        if (k == cells) {
          local_corner[cells++] = c.corner;
          std::fill_n(&local_weight[4 * k], 4, 0.0);
        }
        for (int m = 0; m < 4; ++m) local_weight[4 * k + m] += quad.weights[q] * c.w[m];
      }
      ch.immediate[static_cast<size_t>(s - ch.first) * A + a] = pendulum_reward(p.task, p.sub_environment, x, T) * dt - penalty * p_over;
      for (int k = 0; k < cells; ++k) {
        ch.corner.push_back(local_corner[k]);
        for (int m = 0; m < 4; ++m) ch.weight.push_back(static_cast<float>(local_weight[4 * k + m]));
      }
      ch.offset.push_back(static_cast<std::uint32_t>(ch.corner.size()));
    }
  }
}

/// One Bellman step over a chunk: next[s] = max_a Q(s, a) from the value
/// table V (n theta_dot nodes per row, row n = row 0).
void bellman_chunk(const Chunk& ch, int A, int n, const std::vector<double>& V, std::vector<double>& next) {
  for (int s = ch.first; s < ch.last; ++s) {
    double best = -std::numeric_limits<double>::infinity();
    const size_t base = static_cast<size_t>(s - ch.first) * A;
    for (int a = 0; a < A; ++a) {
      const size_t k = base + a;
      double q = ch.immediate[k];
      for (std::uint32_t c = ch.offset[k]; c < ch.offset[k + 1]; ++c) {
        const double* v = &V[ch.corner[c]];
        const float* wc = &ch.weight[4 * static_cast<size_t>(c)];
        q += wc[0] * v[0] + wc[1] * v[1] + wc[2] * v[n] + wc[3] * v[n + 1];
      }
      best = std::max(best, q);
    }
    next[s] = best;
  }
}

/// Runs f(t) for t = 0..jobs-1, on jobs - 1 threads and this one.
template <class F>
void parallel(int jobs, F&& f) {
  std::vector<std::thread> pool;
  for (int t = 1; t < jobs; ++t) pool.emplace_back([&f, t] { f(t); });
  f(0);
  for (auto& th : pool) th.join();
}

}  // namespace

std::vector<double> Grid::start_weights(double theta_range, double theta_dot_range) const {
  const std::vector<double> wt = axis_weights(-std::numbers::pi, h_theta(), n, n, true, std::min(theta_range, std::numbers::pi));
  const std::vector<double> ws = axis_weights(-speed_limit, h_speed(), n, n - 1, false, theta_dot_range);
  std::vector<double> w(static_cast<size_t>(states()));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) w[index(i, j)] = wt[i] * ws[j];
  return w;
}

Solution solve(const Problem& p, const Settings& set) {
  const int steps = set.horizon > 0 ? set.horizon : p.steps();
  if (set.grid < 3) throw std::invalid_argument("grid: need at least 3 nodes per axis, got " + std::to_string(set.grid));
  if (set.actions < 2) throw std::invalid_argument("actions: need at least 2 torque levels, got " + std::to_string(set.actions));
  if (set.quadrature_nodes < 1) throw std::invalid_argument("quadrature: need at least 1 node");
  if (set.jobs < 1) throw std::invalid_argument("jobs: need at least 1");
  if (set.horizon < 0 || steps < 1) throw std::invalid_argument("horizon: need at least one step");
  if (!(p.task.over_rotation_speed > 0)) throw std::invalid_argument("over_rotation_speed must be positive");
  if (!(p.task.initial_theta_dot_range > 0) || p.task.initial_theta_dot_range > p.task.over_rotation_speed)
    throw std::invalid_argument("initial_theta_dot_range must lie in (0, over_rotation_speed]");
  if (!(p.task.initial_theta_range > 0) || p.task.initial_theta_range > std::numbers::pi + 1e-12)
    throw std::invalid_argument("initial_theta_range must lie in (0, pi]");

  Solution sol;
  sol.grid = Grid{set.grid, p.task.over_rotation_speed};
  sol.steps = steps;
  const Grid& g = sol.grid;
  const double L = p.plant.torque_limit;
  for (int a = 0; a < set.actions; ++a) sol.torques.push_back(-L + a * (2.0 * L / (set.actions - 1)));
  sol.quadrature = p.plant.noise_std > 0 ? gauss_hermite(set.quadrature_nodes) : Quadrature{{0.0}, {1.0}};
  const int A = set.actions;

  // The transitions do not depend on the steps left: built once, in
  // contiguous state ranges, one per job.
  const int jobs = std::min(set.jobs, g.states());
  std::vector<Chunk> chunks(jobs);
  for (int t = 0; t < jobs; ++t) {
    chunks[t].first = static_cast<int>(static_cast<long long>(g.states()) * t / jobs);
    chunks[t].last = static_cast<int>(static_cast<long long>(g.states()) * (t + 1) / jobs);
  }
  parallel(jobs, [&](int t) { build_chunk(p, g, sol.torques, sol.quadrature, chunks[t]); });
  for (const Chunk& ch : chunks) sol.transition_cells += static_cast<long long>(ch.corner.size());

  std::vector<double> V(static_cast<size_t>(g.table_size()), 0.0), next(V.size(), 0.0);
  if (set.keep_values) {
    sol.values.reserve(steps + 1);
    sol.values.emplace_back(V.size(), 0.0f);
  }
  for (int k = 1; k <= steps; ++k) {
    parallel(jobs, [&](int t) { bellman_chunk(chunks[t], A, g.n, V, next); });
    std::copy_n(next.begin(), g.n, next.begin() + static_cast<std::ptrdiff_t>(g.n) * g.n);  // row n = row 0
    V.swap(next);
    if (set.keep_values) sol.values.emplace_back(V.begin(), V.end());
  }
  sol.value = V;

  // Mean over the start distribution, exact for the bilinear interpolant.
  const std::vector<double> w = g.start_weights(p.task.initial_theta_range, p.task.initial_theta_dot_range);
  double mean = 0.0;
  for (int s = 0; s < g.states(); ++s) mean += w[s] * V[s];
  sol.optimum = mean;
  return sol;
}

double Solution::q_value(const Problem& p, const Eigen::Vector2d& x, int a, int steps_left) const {
  if (steps_left < 1 || steps_left > static_cast<int>(values.size()) - 1)
    throw std::out_of_range("q_value: steps_left outside 1.." + std::to_string(static_cast<int>(values.size()) - 1) +
                            " (solve with keep_values)");
  const Pendulum plant(p.plant);
  const double w = windy(p.sub_environment) ? p.plant.wind : 0.0;
  const double T = plant.clip(torques[a]);
  const std::vector<float>& V = values[steps_left - 1];
  double q = pendulum_reward(p.task, p.sub_environment, x, T) * p.plant.dt;
  for (size_t k = 0; k < quadrature.nodes.size(); ++k) {
    const Eigen::Vector2d next = plant.step_with_noise(x, T, w, p.plant.noise_std * quadrature.nodes[k]);
    q += quadrature.weights[k] *
         (std::abs(next[1]) > grid.speed_limit ? -p.task.over_rotation_penalty : grid.interpolate(V, next));
  }
  return q;
}

int Solution::greedy_action(const Problem& p, const Eigen::Vector2d& x, int steps_left) const {
  int best = 0;
  double best_q = -std::numeric_limits<double>::infinity();
  for (int a = 0; a < static_cast<int>(torques.size()); ++a) {
    const double q = q_value(p, x, a, steps_left);
    if (q > best_q) best_q = q, best = a;
  }
  return best;
}

PolicyCheck simulate_greedy(const Problem& p, const Solution& sol, int trials,
                            const std::function<Eigen::Vector2d(std::mt19937_64&)>& draw_start, std::uint64_t seed,
                            int jobs) {
  if (trials < 1) throw std::invalid_argument("simulate_greedy: need at least one trial");
  if (static_cast<int>(sol.values.size()) != sol.steps + 1)
    throw std::invalid_argument("simulate_greedy: the solution has no value tables (solve with keep_values)");
  const Pendulum plant(p.plant);
  const bool wind = windy(p.sub_environment);
  const double dt = p.plant.dt, W = p.task.over_rotation_speed;
  std::vector<double> ret(trials), val(trials);
  std::vector<char> over(trials, 0);
  jobs = std::max(1, std::min(jobs, trials));
  parallel(jobs, [&](int t) {
    for (int i = t; i < trials; i += jobs) {
      std::seed_seq seq{static_cast<unsigned>(seed), static_cast<unsigned>(seed >> 32), static_cast<unsigned>(i)};
      std::mt19937_64 rng(seq);
      Eigen::Vector2d x = draw_start(rng);
      val[i] = sol.grid.interpolate(sol.value, x);
      double cumulative = 0.0;
      // As run_pendulum_seed: reward of the state the action is taken in,
      // times dt; the step; over-rotation ends the trial with the penalty.
      for (int k = 0; k < sol.steps; ++k) {
        const double T = plant.clip(sol.torques[sol.greedy_action(p, x, sol.steps - k)]);
        cumulative += pendulum_reward(p.task, p.sub_environment, x, T) * dt;
        x = plant.step(x, T, wind, rng);
        if (std::abs(x[1]) > W) {
          cumulative -= p.task.over_rotation_penalty;
          over[i] = 1;
          break;
        }
      }
      ret[i] = cumulative;
    }
  });
  PolicyCheck c;
  c.trials = trials;
  auto mean_std = [](const std::vector<double>& v, double& m, double& s) {
    m = 0.0;
    for (double x : v) m += x;
    m /= v.size();
    s = 0.0;
    for (double x : v) s += (x - m) * (x - m);
    s = v.size() > 1 ? std::sqrt(s / (v.size() - 1)) : 0.0;
  };
  std::vector<double> diff(trials);
  for (int i = 0; i < trials; ++i) diff[i] = ret[i] - val[i];
  double unused;
  mean_std(ret, c.mean_return, c.std_return);
  mean_std(val, c.mean_value, unused);
  mean_std(diff, c.mean_difference, c.std_difference);
  for (char o : over) c.over_rotations += o;
  return c;
}

}  // namespace mosaic::sim::reference
