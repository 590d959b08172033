// mosaic_pendulum: the pendulum experiment of Section 3 on the library
// (`launch_scripts/mosaic run pendulum` calls it). See --help.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "mosaic/task/cli_args.hpp"
#include "pendulum_checkpoint.hpp"
#include "pendulum_results.hpp"

using namespace mosaic;

namespace {

constexpr const char* kUsage = R"(usage: mosaic run pendulum [options]

Runs the pendulum swing-up of Section 3 (MOSAIC-MR or a baseline) over the
80-block schedule and writes trials.csv, blocks.csv, modules.json and
summary.json into the output folder.

options:
  --config FILE        experiment YAML (default: built-in paper values;
                       the mosaic command passes launch_scripts/pendulum.yaml)
  --algorithm NAME     mosaic-mr (default), flat, mmrl, or all (one run each)
  --tau T              value-function time constant tau [s] (default 1)
  --seeds N            number of seeds, 1.. (default 10)
  --jobs J             worker threads (default: one per core)
  --out DIR            output folder (default results/pendulum); with several
                       runs each goes to DIR/<algorithm>-tau<T>
  --quick              short schedule and pretraining for smoke tests
  --study              the paper's full comparison: mosaic-mr, flat and mmrl
                       at tau 1, and mosaic-mr at tau 0.5 (Section 3.4)
  --checkpoint-every N write each seed's checkpoint every N blocks (and after
                       its last) into OUT/checkpoints (default 5; 0: none)
  --resume DIR         continue the run in DIR (its --out) from each seed's last
                       checkpoint, with the options it was started with; the
                       outputs are those of an uninterrupted run
  -h, --help           this text
exit status: 0 success, 1 a run failed (e.g. a non-finite state), 2 bad input
)";

constexpr const char* kProgram = "mosaic run pendulum";
[[noreturn]] void usage_error(const std::string& msg) { cli::usage_error(kProgram, msg); }
int parse_int(const std::string& opt, const std::string& v, int min) { return cli::parse_int(kProgram, opt, v, min); }
double parse_positive(const std::string& opt, const std::string& v) { return cli::parse_positive(kProgram, opt, v); }
void check_output_dir(const std::filesystem::path& dir) { cli::check_output_dir(kProgram, dir); }

std::string fmt(double v, int prec = 2) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

struct RunSpec {
  Algorithm algorithm;
  double tau;
  std::filesystem::path out;
};

struct RunOutcome {
  RunSpec spec;
  RunSummary summary;
};

struct CheckpointOptions {
  std::string config_path;
  int every = 5;  // blocks: 1.008x the CPU time of no checkpoints, every block 1.024x (README)
  bool resume = false;
};

RunSummary run(const PendulumExperimentConfig& base, const RunSpec& spec, bool quick, int jobs, const CheckpointOptions& co) {
  PendulumExperimentConfig c = base;
  c.agent.algorithm = spec.algorithm;
  c.agent.rl.tau = spec.tau;
  c.propagate();
  SeedCheckpointing ck;
  ck.dir = (spec.out / "checkpoints").string();
  ck.every = co.every;
  ck.resume = co.resume;
  try {
    ck.key = pendulum_checkpoint_key(co.config_path, spec.algorithm, spec.tau, quick);
    if (ck.every > 0) std::filesystem::create_directories(ck.dir);
  } catch (const std::exception& e) {
    std::cerr << "mosaic run pendulum: " << ck.dir << ": " << e.what() << '\n';
    std::exit(2);
  }
  try {
    check_seed_checkpoints(ck, "pendulum", c.first_seed, c.seeds);
  } catch (const CheckpointError& e) {
    std::cerr << "mosaic run pendulum: " << e.what() << "; nothing was written\n";
    std::exit(1);
  }
  const Schedule& schedule = quick ? c.quick_schedule : c.schedule;
  const PretrainingParams& pre = quick ? c.quick_pretraining : c.pretraining;
  std::vector<SeedResult> results(c.seeds);
  std::atomic<int> next{0}, blocks_done{0};
  std::mutex error_mutex;
  std::optional<std::string> error;
  const auto t0 = std::chrono::steady_clock::now();
  const int workers = std::max(1, std::min(jobs, c.seeds));
  std::vector<std::thread> pool;
  for (int w = 0; w < workers; ++w)
    pool.emplace_back([&] {
      for (int i; (i = next.fetch_add(1)) < c.seeds;) {
        try {
          results[i] = run_pendulum_seed(c, schedule, pre, c.first_seed + i, &blocks_done,
                                         ck.every > 0 || ck.resume ? &ck : nullptr);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (!error) error = e.what();
        }
      }
    });
  const bool tty = ::isatty(2);
  const int total_blocks = c.seeds * schedule.blocks();
  std::atomic<bool> done{false};
  std::thread progress([&] {
    if (!tty) return;
    while (!done.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const int b = blocks_done.load();
      const double rate = b / std::max(el, 1e-9);
      std::fprintf(stderr, "\r[%s tau=%g] blocks %d/%d  %.1f blocks/s  %.0f s left   ", name(spec.algorithm), spec.tau, b,
                   total_blocks, rate, rate > 0 ? (total_blocks - b) / rate : 0.0);
    }
    std::fprintf(stderr, "\r%*s\r", 70, "");
  });
  for (auto& t : pool) t.join();
  done = true;
  progress.join();
  if (error) {
    discard_failed_run(ck);
    std::cerr << "mosaic run pendulum: " << *error << "; nothing was written\n";
    std::exit(1);
  }
  RunSummary s = summarize(c, schedule, results);
  s.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_pendulum_outputs(spec.out.string(), c, schedule, results, s);
  return s;
}

void print_tables(const std::vector<RunOutcome>& runs) {
  const char* envs[] = {"purple", "cyan", "blue", "green"};
  std::printf("\nCumulative reward at the comparison blocks (mean +- std over seeds) beside the paper\n");
  std::printf("%-10s %-5s %-7s %6s %16s %14s %16s %7s %9s\n", "algorithm", "tau", "sub-env", "block", "ours", "best block",
              "paper", "module", "top lambda_c");
  for (const auto& r : runs) {
    const auto& paper = paper_table(r.summary.algorithm, r.summary.tau);
    for (const char* e : envs) {
      const auto& es = r.summary.sub_environments.at(e);
      std::string p = "-";
      if (paper.count(e)) p = fmt(paper.at(e).mean) + " +- " + fmt(paper.at(e).std);
      std::printf("%-10s %-5g %-7s %6d %16s %8s (%3d) %16s %7s %9s\n", r.summary.algorithm.c_str(), r.summary.tau, e,
                  es.compare_block, (fmt(es.mean) + " +- " + fmt(es.std)).c_str(), fmt(es.best_block_mean).c_str(),
                  es.best_block, p.c_str(), es.rl_module.c_str(), fmt(es.rl_module_lambda).c_str());
    }
  }
  std::printf("\nModule use and interference (Section 3.2)\n");
  std::printf("%-10s %-5s %11s %15s %22s %22s %10s\n", "algorithm", "tau", "modules", "distinct/seeds", "blue end1 -> start3",
              "green end1 -> start3", "wall [s]");
  for (const auto& r : runs) {
    const auto& s = r.summary;
    std::printf("%-10s %-5g %11d %9d/%-5d %10s -> %-9s %10s -> %-9s %10s\n", s.algorithm.c_str(), s.tau, s.rl_modules_used,
                s.seeds_with_distinct_modules, s.seeds, fmt(s.interference.at("blue").first).c_str(),
                fmt(s.interference.at("blue").second).c_str(), fmt(s.interference.at("green").first).c_str(),
                fmt(s.interference.at("green").second).c_str(), fmt(s.wall_seconds, 1).c_str());
  }
  std::printf("\nLearning speed e2 of cumulative reward = e1 (1 - exp(-e2 block)) + e3 over part 1 (Section 3.4)\n");
  std::printf("%-10s %-5s %-7s %10s %10s %10s %8s %10s\n", "algorithm", "tau", "sub-env", "e1", "e2", "e3", "rmse", "paper e2");
  for (const auto& r : runs) {
    if (r.summary.algorithm != "mosaic-mr") continue;
    const auto& paper = paper_learning_speed(r.summary.tau);
    for (const char* e : envs) {
      const auto& f = r.summary.sub_environments.at(e).part1_fit;
      std::printf("%-10s %-5g %-7s %10s %10s %10s %8s %10s\n", r.summary.algorithm.c_str(), r.summary.tau, e,
                  fmt(f.e1, 3).c_str(), fmt(f.e2, 4).c_str(), fmt(f.e3, 3).c_str(), fmt(f.rmse, 3).c_str(),
                  paper.count(e) ? fmt(paper.at(e), 4).c_str() : "-");
    }
  }
  for (const auto& r : runs) std::printf("\n%s tau=%g -> %s", r.summary.algorithm.c_str(), r.summary.tau, r.spec.out.c_str());
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  std::string config_path, out = "results/pendulum";
  std::optional<std::string> algorithm_arg;
  std::optional<double> tau;
  std::optional<int> seeds;
  int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool quick = false, study = false;
  CheckpointOptions checkpoints;
  std::optional<std::string> resume, out_arg;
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
    else if (a == "--algorithm") algorithm_arg = value();
    else if (a == "--tau") tau = parse_positive(a, value());
    else if (a == "--seeds") seeds = parse_int(a, value(), 1);
    else if (a == "--jobs") jobs = parse_int(a, value(), 1);
    else if (a == "--out") out_arg = value();
    else if (a == "--checkpoint-every") checkpoints.every = parse_int(a, value(), 0);
    else if (a == "--resume") resume = value();
    else if (a == "--quick") quick = true;
    else if (a == "--study") study = true;
    else usage_error("unknown option '" + a + "'");
  }
  out = cli::output_folder(kProgram, out_arg, resume, out);
  checkpoints.resume = resume.has_value();
  checkpoints.config_path = config_path;
  PendulumExperimentConfig config;
  if (!config_path.empty()) {
    try {
      config = load_pendulum_config(config_path);
    } catch (const ConfigError& e) {
      std::cerr << e.what() << '\n';
      return 2;
    }
  }
  if (seeds) config.seeds = *seeds;
  const std::string algorithm_name = algorithm_arg.value_or(name(config.agent.algorithm));
  std::vector<Algorithm> algorithms;
  if (algorithm_name == "all") {
    algorithms = {Algorithm::mosaic_mr, Algorithm::flat, Algorithm::mmrl};
  } else {
    Algorithm a;
    if (!parse_algorithm(algorithm_name, a)) usage_error("--algorithm expects mosaic-mr, flat, mmrl or all, got '" + algorithm_name + "'");
    config.agent.algorithm = a;
    algorithms = {a};
  }
  const double base_tau = tau.value_or(config.agent.rl.tau);
  std::vector<RunSpec> specs;
  if (study) {
    if (tau) usage_error("--study runs tau 1 and 0.5 itself; drop --tau");
    for (Algorithm a : {Algorithm::mosaic_mr, Algorithm::flat, Algorithm::mmrl}) specs.push_back({a, 1.0, {}});
    specs.push_back({Algorithm::mosaic_mr, 0.5, {}});
  } else {
    for (Algorithm a : algorithms) specs.push_back({a, base_tau, {}});
  }
  for (auto& s : specs) {
    char tau_s[32];
    std::snprintf(tau_s, sizeof tau_s, "%g", s.tau);
    s.out = specs.size() == 1 ? std::filesystem::path(out) : std::filesystem::path(out) / (std::string(name(s.algorithm)) + "-tau" + tau_s);
    check_output_dir(s.out);
  }
  std::vector<RunOutcome> outcomes;
  for (const auto& s : specs) outcomes.push_back({s, run(config, s, quick, jobs, checkpoints)});
  print_tables(outcomes);
  return 0;
}
