// mosaic_reference: the optimal reference of the pendulum swing-up (issue 13,
// item 4; `launch_scripts/mosaic reference pendulum` calls it). See --help and
// sim/pendulum/reference.hpp for what is computed.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "mosaic/task/cli_args.hpp"
#include "mosaic/task/experiment_io.hpp"
#include "pendulum_experiment.hpp"
#include "reference.hpp"

using namespace mosaic;
namespace ref = mosaic::sim::reference;

namespace {

constexpr const char* kUsage = R"(usage: mosaic reference pendulum [options]

The optimal expected cumulative reward of one pendulum trial (Section 3) from
the paper's random start distribution, in each sub-environment, by dynamic
programming on a grid over (theta, theta_dot): the plant's own RK4 step, its
noise integrated by Gauss-Hermite quadrature, the over-rotation rule and
penalty, the trial's step count. The grid is refined (n -> 2n - 1 nodes per
axis) until the optimum moves by less than the tolerance; the action set is
then refined once (2 A - 1 torque levels) and the quadrature once (2 Q + 1
nodes) at the final grid, and the final grid's greedy policy is run on the
plant for a Monte-Carlo check. Writes DIR/reference.json.

options:
  --config FILE         experiment YAML (default: built-in paper values;
                        the mosaic command passes launch_scripts/pendulum.yaml)
  --out DIR             output folder (default results/reference)
  --grid N              nodes per axis of the first grid, >= 3 (default 101)
  --max-grid N          stop refining above this many nodes (default 801)
  --tolerance V         convergence: |change| < V between grids (default 0.02)
  --min-grids K         refine at least K - 1 times even when converged
                        earlier (default 3: 101, 201, 401)
  --actions A           torque levels over [-limit, limit], >= 2 (default 41)
  --quadrature Q        Gauss-Hermite nodes over the noise, >= 1 (default 5)
  --policy-trials M     Monte-Carlo trials of the greedy policy, 0 skips (default 1000)
  --sub-environment S   purple, cyan, blue, green or all (default all)
  --jobs J              worker threads (default: one per core)
  -h, --help            this text
exit status: 0 converged, 1 a check missed the tolerance (the file is still
written, with "converged": false), 2 bad input
)";

constexpr const char* kProgram = "mosaic reference pendulum";
[[noreturn]] void usage_error(const std::string& msg) { cli::usage_error(kProgram, msg); }
int parse_int(const std::string& opt, const std::string& v, int min) { return cli::parse_int(kProgram, opt, v, min); }
double parse_positive(const std::string& opt, const std::string& v) { return cli::parse_positive(kProgram, opt, v); }

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Level {
  int grid = 0, actions = 0, quadrature = 0;
  double optimum = 0.0, seconds = 0.0;
  long long transition_cells = 0;
};

struct EnvResult {
  sim::SubEnvironment env;
  std::vector<Level> levels;  // grid refinement, in order
  std::optional<Level> action_refinement, quadrature_refinement;
  std::optional<ref::PolicyCheck> policy;
  double policy_seconds = 0.0;
  bool grid_converged = false, actions_converged = false, quadrature_converged = false;
  double optimum() const { return levels.back().optimum; }
  bool converged() const { return grid_converged && actions_converged && quadrature_converged; }
};

std::string level_json(const Level& l, const Level* previous) {
  std::ostringstream o;
  o << "{\"grid\": " << l.grid << ", \"actions\": " << l.actions << ", \"quadrature_nodes\": " << l.quadrature
    << ", \"optimum\": " << json_number(l.optimum)
    << ", \"change\": " << (previous ? json_number(l.optimum - previous->optimum) : "null")
    << ", \"seconds\": " << json_number(l.seconds) << ", \"transition_cells\": " << l.transition_cells << "}";
  return o.str();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  std::string config_path, out = "results/reference", env_arg = "all";
  int grid = 101, max_grid = 801, actions = 41, quadrature = 5, policy_trials = 1000, min_grids = 3;
  int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  double tolerance = 0.02;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) usage_error(a + " needs a value");
      return args[++i];
    };
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--config") config_path = value();
    else if (a == "--out") out = value();
    else if (a == "--grid") grid = parse_int(a, value(), 3);
    else if (a == "--max-grid") max_grid = parse_int(a, value(), 3);
    else if (a == "--tolerance") tolerance = parse_positive(a, value());
    else if (a == "--min-grids") min_grids = parse_int(a, value(), 1);
    else if (a == "--actions") actions = parse_int(a, value(), 2);
    else if (a == "--quadrature") quadrature = parse_int(a, value(), 1);
    else if (a == "--policy-trials") policy_trials = parse_int(a, value(), 0);
    else if (a == "--sub-environment") env_arg = value();
    else if (a == "--jobs") jobs = parse_int(a, value(), 1);
    else usage_error("unknown option '" + a + "'");
  }
  if (max_grid < grid) usage_error("--max-grid " + std::to_string(max_grid) + " is below --grid " + std::to_string(grid));
  std::vector<sim::SubEnvironment> envs;
  for (int k = 0; k < sim::kSubEnvironments; ++k) {
    const auto s = static_cast<sim::SubEnvironment>(k);
    if (env_arg == "all" || env_arg == sim::name(s)) envs.push_back(s);
  }
  if (envs.empty()) usage_error("--sub-environment expects purple, cyan, blue, green or all, got '" + env_arg + "'");

  PendulumExperimentConfig config;
  if (!config_path.empty()) {
    try {
      config = load_pendulum_config(config_path);
    } catch (const ConfigError& e) {
      std::cerr << e.what() << '\n';
      return 2;
    }
  }
  {
    const auto& t = config.task;
    if (t.initial_theta_dot_range > t.over_rotation_speed || t.initial_theta_range > std::numbers::pi + 1e-12) {
      std::cerr << kProgram << ": " << config.source
                << ": the start distribution must lie inside |theta| <= pi, |theta_dot| <= over_rotation_speed\n";
      return 2;
    }
  }
  cli::check_output_dir(kProgram, out);

  const auto t_start = std::chrono::steady_clock::now();
  std::vector<EnvResult> results;
  for (sim::SubEnvironment env : envs) {
    const ref::Problem problem{config.plant, config.task, env};
    EnvResult r;
    r.env = env;
    auto run = [&](int n, int a, int q, bool keep, ref::Solution* keep_solution) {
      ref::Settings s;
      s.grid = n;
      s.actions = a;
      s.quadrature_nodes = q;
      s.jobs = jobs;
      s.keep_values = keep;
      const auto t0 = std::chrono::steady_clock::now();
      ref::Solution sol = ref::solve(problem, s);
      Level l{n, a, q, sol.optimum, seconds_since(t0), sol.transition_cells};
      std::fprintf(stderr, "%-7s grid %4d  actions %3d  quadrature %2d  optimum %.4f  (%.1f s)\n", sim::name(env), n, a, q,
                   l.optimum, l.seconds);
      if (keep_solution) *keep_solution = std::move(sol);
      return l;
    };
    const bool keep = policy_trials > 0;
    ref::Solution finest;
    for (int n = grid;; n = 2 * n - 1) {
      r.levels.push_back(run(n, actions, quadrature, keep, &finest));
      const size_t k = r.levels.size();
      r.grid_converged = k >= 2 && std::abs(r.levels[k - 1].optimum - r.levels[k - 2].optimum) < tolerance;
      if ((r.grid_converged && static_cast<int>(k) >= min_grids) || 2 * n - 1 > max_grid) break;
    }
    const int n_final = r.levels.back().grid;
    r.action_refinement = run(n_final, 2 * actions - 1, quadrature, false, nullptr);
    r.actions_converged = std::abs(r.action_refinement->optimum - r.optimum()) < tolerance;
    if (config.plant.noise_std > 0) {
      r.quadrature_refinement = run(n_final, actions, 2 * quadrature + 1, false, nullptr);
      r.quadrature_converged = std::abs(r.quadrature_refinement->optimum - r.optimum()) < tolerance;
    } else {
      r.quadrature_converged = true;  // no noise: one node is exact
    }
    if (keep) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto task = config.task;
      r.policy = ref::simulate_greedy(
          problem, finest, policy_trials, [&task](std::mt19937_64& rng) { return random_initial_state(task, rng); },
          static_cast<std::uint64_t>(env), jobs);
      r.policy_seconds = seconds_since(t0);
    }
    results.push_back(std::move(r));
  }
  const double wall = seconds_since(t_start);

  bool all_converged = true;
  for (const auto& r : results) all_converged = all_converged && r.converged();
  const ref::Quadrature gh = config.plant.noise_std > 0 ? ref::gauss_hermite(quadrature) : ref::Quadrature{{0.0}, {1.0}};
  const ref::Problem any{config.plant, config.task, sim::SubEnvironment::purple};
  try {
    AtomicFile f(std::filesystem::path(out) / "reference.json");
    auto& o = f.out();
    o << "{\n  \"task\": \"pendulum\",\n  \"config\": " << json_string(config.source) << ",\n"
      << "  \"quantity\": " << json_string("expected cumulative reward of one trial as trials.csv reports it: sum over the "
                                         "trial's steps of r(x, T) dt with the clipped torque T, minus "
                                         "over_rotation_penalty when |theta_dot| > over_rotation_speed ends the trial")
      << ",\n  \"steps\": " << any.steps() << ",\n  \"dt\": " << json_number(config.plant.dt)
      << ",\n  \"over_rotation_speed\": " << json_number(config.task.over_rotation_speed)
      << ",\n  \"over_rotation_penalty\": " << json_number(config.task.over_rotation_penalty) << ",\n"
      << "  \"grid\": {\"theta\": \"n periodic nodes -pi + i 2 pi / n\", \"theta_dot\": \"n nodes evenly over "
         "[-over_rotation_speed, over_rotation_speed]\", \"interpolation\": \"bilinear, theta periodic\", \"first\": "
      << grid << ", \"refinement\": \"n -> 2 n - 1\", \"min_grids\": " << min_grids << ", \"max\": " << max_grid
      << ", \"tolerance\": " << json_number(tolerance) << "},\n"
      << "  \"action_set\": {\"levels\": " << actions << ", \"min\": " << json_number(-config.plant.torque_limit)
      << ", \"max\": " << json_number(config.plant.torque_limit)
      << ", \"spacing\": " << json_number(2 * config.plant.torque_limit / (actions - 1))
      << ", \"refinement_check\": " << 2 * actions - 1 << "},\n"
      << "  \"quadrature\": {\"rule\": \"Gauss-Hermite (standard normal, Golub-Welsch) over the noise on theta_ddot, held "
         "over the step\", \"noise_std\": "
      << json_number(config.plant.noise_std) << ", \"nodes\": " << gh.nodes.size() << ", \"z\": "
      << json_vector(Eigen::Map<const Eigen::VectorXd>(gh.nodes.data(), gh.nodes.size())) << ", \"weights\": "
      << json_vector(Eigen::Map<const Eigen::VectorXd>(gh.weights.data(), gh.weights.size()))
      << ", \"refinement_check\": " << (config.plant.noise_std > 0 ? 2 * quadrature + 1 : 1) << "},\n"
      << "  \"start_distribution\": {\"theta_range\": " << json_number(config.task.initial_theta_range)
      << ", \"theta_dot_range\": " << json_number(config.task.initial_theta_dot_range)
      << ", \"expectation\": \"exact integral of the bilinear interpolant of V over the start box (no sampling)\"},\n"
      << "  \"monte_carlo\": {\"trials\": " << policy_trials
      << ", \"use\": \"the final grid's greedy policy run on the plant (Pendulum::step, random noise) as "
         "run_pendulum_seed runs a trial, from random_initial_state; a check, not the optimum\"},\n"
      << "  \"jobs\": " << jobs << ",\n  \"wall_seconds\": " << json_number(wall)
      << ",\n  \"converged\": " << (all_converged ? "true" : "false") << ",\n  \"sub_environments\": {\n";
    for (size_t e = 0; e < results.size(); ++e) {
      const auto& r = results[e];
      o << "    " << json_string(sim::name(r.env)) << ": {\n      \"optimum\": " << json_number(r.optimum())
        << ",\n      \"grid\": " << r.levels.back().grid << ",\n      \"converged\": " << (r.converged() ? "true" : "false")
        << ",\n      \"levels\": [";
      for (size_t k = 0; k < r.levels.size(); ++k)
        o << (k ? ",\n                 " : "") << level_json(r.levels[k], k ? &r.levels[k - 1] : nullptr);
      o << "],\n      \"action_refinement\": " << level_json(*r.action_refinement, &r.levels.back());
      o << ",\n      \"quadrature_refinement\": "
        << (r.quadrature_refinement ? level_json(*r.quadrature_refinement, &r.levels.back()) : "null");
      o << ",\n      \"policy_check\": ";
      if (r.policy) {
        const auto& p = *r.policy;
        const double se = p.std_return / std::sqrt(p.trials), se_d = p.std_difference / std::sqrt(p.trials);
        o << "{\"trials\": " << p.trials << ", \"mean_return\": " << json_number(p.mean_return)
          << ", \"std_return\": " << json_number(p.std_return) << ", \"se_return\": " << json_number(se)
          << ", \"mean_value_at_starts\": " << json_number(p.mean_value)
          << ", \"mean_return_minus_value\": " << json_number(p.mean_difference)
          << ", \"se_return_minus_value\": " << json_number(se_d) << ", \"over_rotations\": " << p.over_rotations
          << ", \"seconds\": " << json_number(r.policy_seconds) << "}";
      } else {
        o << "null";
      }
      o << "\n    }" << (e + 1 < results.size() ? "," : "") << "\n";
    }
    o << "  }\n}\n";
    f.commit();
  } catch (const std::exception& e) {
    std::cerr << kProgram << ": " << e.what() << '\n';
    return 1;
  }

  std::printf("Optimal expected cumulative reward of a %g s trial (%d steps), from the start distribution\n",
              config.task.trial_seconds, any.steps());
  const std::string more_actions = std::to_string(2 * actions - 1) + " torques",
                    more_nodes = std::to_string(config.plant.noise_std > 0 ? 2 * quadrature + 1 : 1) + " nodes";
  std::printf("%-7s %6s %10s %10s %12s %10s %22s\n", "sub-env", "grid", "optimum", "change", more_actions.c_str(),
              more_nodes.c_str(), "greedy policy (MC)");
  for (const auto& r : results) {
    const auto& last = r.levels.back();
    const double change = r.levels.size() > 1 ? last.optimum - r.levels[r.levels.size() - 2].optimum : NAN;
    char pol[64] = "-";
    if (r.policy)
      std::snprintf(pol, sizeof pol, "%.4f +- %.4f", r.policy->mean_return, r.policy->std_return / std::sqrt(r.policy->trials));
    std::printf("%-7s %6d %10.4f %+10.4f %+12.4f %+10.4f %22s\n", sim::name(r.env), last.grid, last.optimum, change,
                r.action_refinement->optimum - last.optimum,
                r.quadrature_refinement ? r.quadrature_refinement->optimum - last.optimum : 0.0, pol);
  }
  std::printf("wall %.1f s -> %s\n", wall, (std::filesystem::path(out) / "reference.json").c_str());
  if (!all_converged) {
    std::cerr << kProgram << ": a check moved the optimum by " << tolerance << " or more; see \"converged\" in "
              << (std::filesystem::path(out) / "reference.json").string() << '\n';
    return 1;
  }
  return 0;
}
