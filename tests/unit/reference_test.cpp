// The optimal reference's dynamic programme (sim/pendulum/reference.hpp)
// against cases small enough to compute exactly.
#include "reference.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <functional>
#include <numbers>
#include <random>

namespace {

using namespace mosaic::sim;
namespace ref = mosaic::sim::reference;
using ref::Problem;
constexpr double kPi = std::numbers::pi;

TEST(ReferenceQuadrature, GaussHermiteIntegratesNormalMomentsExactly) {
  for (int n = 1; n <= 7; ++n) {
    const ref::Quadrature q = ref::gauss_hermite(n);
    ASSERT_EQ(q.nodes.size(), static_cast<size_t>(n));
    // E[z^k] = (k - 1)!! for even k, 0 for odd k; exact up to k = 2 n - 1.
    double double_factorial = 1.0;
    for (int k = 0; k <= 2 * n - 1; ++k) {
      double sum = 0.0, scale = 0.0;  // scale: E|z|^k by the rule, the size of the rounding
      for (int i = 0; i < n; ++i) {
        sum += q.weights[i] * std::pow(q.nodes[i], k);
        scale += q.weights[i] * std::pow(std::abs(q.nodes[i]), k);
      }
      const double expected = k % 2 ? 0.0 : double_factorial;
      EXPECT_NEAR(sum, expected, 1e-12 * scale + 1e-14) << "n=" << n << " k=" << k;
      if (k % 2 == 1) double_factorial *= k;  // (k)!! for the next even k + 1
    }
  }
  EXPECT_THROW(ref::gauss_hermite(0), std::invalid_argument);
}

// A midpoint sum of the bilinear interpolant over the start box, M x M points.
double dense_start_mean(const ref::Grid& g, const std::vector<double>& table, double a, double b, int M) {
  double sum = 0.0;
  for (int u = 0; u < M; ++u)
    for (int v = 0; v < M; ++v)
      sum += g.interpolate(table, Eigen::Vector2d(-a + (u + 0.5) * 2 * a / M, -b + (v + 0.5) * 2 * b / M));
  return sum / (static_cast<double>(M) * M);
}

std::vector<double> random_table(const ref::Grid& g, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> t(g.table_size());
  for (int s = 0; s < g.states(); ++s) t[s] = u(rng);
  for (int j = 0; j < g.n; ++j) t[g.index(g.n, j)] = t[g.index(0, j)];
  return t;
}

TEST(ReferenceGrid, StartWeightsAreTheExactMeanOfTheInterpolant) {
  const ref::Grid g{11, 3 * kPi};
  const std::vector<double> table = random_table(g, 7);
  for (const auto& [a, b] : {std::pair{kPi, 2 * kPi}, std::pair{1.0, 0.7}}) {
    const std::vector<double> w = g.start_weights(a, b);
    double total = 0.0, mean = 0.0;
    for (int s = 0; s < g.states(); ++s) total += w[s], mean += w[s] * table[s];
    EXPECT_NEAR(total, 1.0, 1e-12);
    // The midpoint rule is exact on each linear piece; only the M-cells that
    // hold a kink err, by at most (slope jump) h_M^2 / 8 each: < 1e-5 here.
    EXPECT_NEAR(mean, dense_start_mean(g, table, a, b, 2000), 1e-5) << "a=" << a << " b=" << b;
  }
  // theta ~ U[-pi, pi) over a periodic axis: every theta node weighs 1 / n.
  const std::vector<double> w = g.start_weights(kPi, 2 * kPi);
  for (int i = 1; i < g.n; ++i) EXPECT_NEAR(w[g.index(i, 5)], w[g.index(0, 5)], 1e-15);
}

TEST(ReferenceGrid, InterpolationIsPeriodicInTheta) {
  const ref::Grid g{9, 3 * kPi};
  const std::vector<double> table = random_table(g, 3);
  const Eigen::Vector2d x(kPi - 1e-3, 1.234);
  EXPECT_NEAR(g.interpolate(table, x), g.interpolate(table, Eigen::Vector2d(x[0] - 2 * kPi, x[1])), 1e-12);
  // At a node the interpolant is the node's value.
  EXPECT_NEAR(g.interpolate(table, Eigen::Vector2d(g.theta(4), g.speed(2))), table[g.index(4, 2)], 1e-12);
  // Halfway between theta nodes n - 1 and 0 (across the seam).
  const double mid = 0.5 * (table[g.index(g.n - 1, 3)] + table[g.index(0, 3)]);
  EXPECT_NEAR(g.interpolate(table, Eigen::Vector2d(g.theta(g.n - 1) + 0.5 * g.h_theta(), g.speed(3))), mid, 1e-12);
}

// The grid problem written out directly: the expectimax over all action
// sequences of the finite model the DP solves (the quadrature's noise
// values, then the bilinear weights as the probabilities of the corner
// nodes, the over-rotation rule with its penalty), by plain recursion from
// every node, with its own cell arithmetic.
struct GridModel {
  Problem p;
  int n, A, Q;
  ref::Quadrature quad;

  double W() const { return p.task.over_rotation_speed; }
  double torque(int a) const { return -p.plant.torque_limit + a * 2 * p.plant.torque_limit / (A - 1); }
  Eigen::Vector2d node(int i, int j) const {
    return {-kPi + i * 2 * kPi / n, -W() + j * 2 * W() / (n - 1)};
  }
  double value(int i, int j, int h) const {
    if (h == 0) return 0.0;
    const Pendulum plant(p.plant);
    const double wind = windy(p.sub_environment) ? p.plant.wind : 0.0;
    const Eigen::Vector2d x = node(i, j);
    double best = -1e300;
    for (int a = 0; a < A; ++a) {
      double q = pendulum_reward(p.task, p.sub_environment, x, torque(a)) * p.plant.dt;
      for (int k = 0; k < Q; ++k) {
        const Eigen::Vector2d y = plant.step_with_noise(x, torque(a), wind, p.plant.noise_std * quad.nodes[k]);
        if (std::abs(y[1]) > W()) {
          q -= quad.weights[k] * p.task.over_rotation_penalty;
          continue;
        }
        const double u = (y[0] + kPi) / (2 * kPi / n), v = (y[1] + W()) / (2 * W() / (n - 1));
        const int i0 = static_cast<int>(std::floor(u)), j0 = std::min(static_cast<int>(std::floor(v)), n - 2);
        const double fu = u - i0, fv = v - j0;
        const int ia = ((i0 % n) + n) % n, ib = (ia + 1) % n;
        q += quad.weights[k] * ((1 - fu) * (1 - fv) * value(ia, j0, h - 1) + (1 - fu) * fv * value(ia, j0 + 1, h - 1) +
                                fu * (1 - fv) * value(ib, j0, h - 1) + fu * fv * value(ib, j0 + 1, h - 1));
      }
      best = std::max(best, q);
    }
    return best;
  }
};

TEST(ReferenceSolve, EqualsTheExpectimaxOverAllActionSequencesOfATinyGrid) {
  // Wind and R_l (blue), noise large enough to spread the next states over
  // several cells and to over-rotate from the fast nodes.
  Problem p;
  p.sub_environment = SubEnvironment::blue;
  p.plant.noise_std = 3.0;
  ref::Settings s;
  s.grid = 7;
  s.actions = 3;
  s.quadrature_nodes = 3;
  s.horizon = 3;
  s.jobs = 2;
  const ref::Solution sol = ref::solve(p, s);
  const GridModel m{p, s.grid, s.actions, s.quadrature_nodes, ref::gauss_hermite(s.quadrature_nodes)};
  bool some_penalty = false;
  for (int i = 0; i < s.grid; ++i)
    for (int j = 0; j < s.grid; ++j) {
      const double expected = m.value(i, j, s.horizon);
      // float corner weights in the DP: about 1e-7 relative per step
      EXPECT_NEAR(sol.value[sol.grid.index(i, j)], expected, 1e-5) << "node " << i << ", " << j;
      some_penalty = some_penalty || expected < -0.5;
    }
  EXPECT_TRUE(some_penalty) << "the case must exercise the over-rotation penalty";
  // The optimum is the start box mean of this table's interpolant.
  EXPECT_NEAR(sol.optimum, dense_start_mean(sol.grid, sol.value, kPi, 2 * kPi, 2000), 1e-4);
}

// The continuous problem with a finite action set, by the same recursion
// on the plant's states themselves (no grid): what the DP converges to.
double continuous_value(const Problem& p, const ref::Quadrature& quad, int A, const Eigen::Vector2d& x, int h) {
  if (h == 0) return 0.0;
  const Pendulum plant(p.plant);
  const double wind = windy(p.sub_environment) ? p.plant.wind : 0.0;
  double best = -1e300;
  for (int a = 0; a < A; ++a) {
    const double T = -p.plant.torque_limit + a * 2 * p.plant.torque_limit / (A - 1);
    double q = pendulum_reward(p.task, p.sub_environment, x, T) * p.plant.dt;
    for (size_t k = 0; k < quad.nodes.size(); ++k) {
      const Eigen::Vector2d y = plant.step_with_noise(x, T, wind, p.plant.noise_std * quad.nodes[k]);
      q += quad.weights[k] * (std::abs(y[1]) > p.task.over_rotation_speed ? -p.task.over_rotation_penalty
                                                                           : continuous_value(p, quad, A, y, h - 1));
    }
    best = std::max(best, q);
  }
  return best;
}

TEST(ReferenceSolve, ConvergesToTheContinuousExpectimaxAsTheGridIsRefined) {
  Problem p;  // the paper's plant and task, cyan (no wind, R_r)
  p.sub_environment = SubEnvironment::cyan;
  p.plant.noise_std = 1.0;
  ref::Settings s;
  s.actions = 3;
  s.quadrature_nodes = 3;
  s.horizon = 3;
  s.jobs = 2;
  const ref::Quadrature quad = ref::gauss_hermite(3);
  double previous_error = 0.0;
  for (int n : {41, 81, 161}) {
    s.grid = n;
    const ref::Solution sol = ref::solve(p, s);
    double error = 0.0;
    // Hanging (theta node 0 is -pi on every grid) at speeds -W/2, -W/4, 0,
    // W/4, W/2 (nodes on every grid n = 40 k + 1), where no trial over-rotates.
    for (int j = n / 4; j <= 3 * n / 4; j += n / 8) {
      const Eigen::Vector2d x(sol.grid.theta(0), sol.grid.speed(j));
      error = std::max(error, std::abs(sol.value[sol.grid.index(0, j)] - continuous_value(p, quad, 3, x, 3)));
    }
    std::printf("grid %d: max |DP - expectimax| %.3g\n", n, error);
    if (n > 41) {
      EXPECT_LT(error, 0.5 * previous_error) << "n=" << n;  // bilinear: O(h^2)
    }
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-4);
}

TEST(ReferenceSimulate, ScoresATrialAsTheExperimentDoes) {
  // One step from a state that over-rotates whatever the torque (wind pushes
  // harder than 10 N m can hold at theta = pi / 2): the trial's cumulative
  // reward is r dt of the cheapest torque, minus the penalty.
  Problem p;
  p.sub_environment = SubEnvironment::blue;
  p.plant.noise_std = 0.0;
  ref::Settings s;
  s.grid = 21;
  s.actions = 3;
  s.horizon = 1;
  s.keep_values = true;
  const ref::Solution sol = ref::solve(p, s);
  const Eigen::Vector2d x0(kPi / 2, p.task.over_rotation_speed - 0.01);
  const ref::PolicyCheck c =
      ref::simulate_greedy(p, sol, 3, [&](std::mt19937_64&) { return x0; }, 0);
  EXPECT_EQ(c.over_rotations, 3);
  EXPECT_NEAR(c.mean_return, std::cos(kPi / 2 + kPi / 4) * p.plant.dt - p.task.over_rotation_penalty, 1e-12);
  // Upright, still, R_l: no over-rotation, r dt at T = 0.
  const ref::PolicyCheck d =
      ref::simulate_greedy(p, sol, 1, [&](std::mt19937_64&) { return Eigen::Vector2d(0.0, 0.0); }, 0);
  EXPECT_EQ(d.over_rotations, 0);
  EXPECT_NEAR(d.mean_return, std::cos(kPi / 4) * p.plant.dt, 1e-12);
}

TEST(ReferenceSolve, RejectsBadSettings) {
  Problem p;
  ref::Settings s;
  s.grid = 2;
  EXPECT_THROW(ref::solve(p, s), std::invalid_argument);
  s = {};
  s.actions = 1;
  EXPECT_THROW(ref::solve(p, s), std::invalid_argument);
  s = {};
  p.task.initial_theta_dot_range = 4 * kPi;  // beyond the over-rotation speed
  EXPECT_THROW(ref::solve(p, s), std::invalid_argument);
}

// The command line: a tiny run writes reference.json with the optimum of
// each sub-environment asked for; bad input is one line, status 2, no file.
struct CliRun {
  int status;
  std::string err;
};

CliRun run_reference(const std::string& args, const std::filesystem::path& dir) {
  const std::string cmd = std::string(MOSAIC_REFERENCE_BIN) + " " + args + " >" + (dir / "stdout").string() + " 2>" +
                          (dir / "stderr").string() + " </dev/null";
  const int raw = std::system(cmd.c_str());
  std::ifstream in(dir / "stderr");
  std::stringstream err;
  err << in.rdbuf();
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, err.str()};
}

TEST(ReferenceCli, WritesTheOptimumAndRejectsBadInput) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("mosaic-reference-cli-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string config = std::string("--config ") + MOSAIC_SOURCE_DIR + "/launch_scripts/pendulum.yaml";
  const CliRun ok = run_reference(config + " --out " + (dir / "ok").string() +
                                      " --grid 11 --max-grid 21 --min-grids 2 --actions 5 --quadrature 2"
                                      " --policy-trials 4 --sub-environment blue --tolerance 100",
                                  dir);
  EXPECT_EQ(ok.status, 0) << ok.err;
  std::ifstream in(dir / "ok" / "reference.json");
  std::stringstream json;
  json << in.rdbuf();
  EXPECT_NE(json.str().find("\"blue\": {\n      \"optimum\": "), std::string::npos) << json.str();
  EXPECT_EQ(json.str().find("\"purple\""), std::string::npos);
  EXPECT_NE(json.str().find("\"levels\": [{\"grid\": 11,"), std::string::npos);

  const CliRun bad = run_reference(config + " --out " + (dir / "bad").string() + " --actions 1", dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_NE(bad.err.find("--actions expects an integer >= 2"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad" / "reference.json"));
  fs::remove_all(dir);
}

}  // namespace
