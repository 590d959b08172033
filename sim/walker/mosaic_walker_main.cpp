// mosaic_walker: the two-link walker of Section 4 on the library
// (`launch_scripts/mosaic run walker` calls it). See --help.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <numbers>
#include <optional>
#include <thread>
#include <vector>

#include <filesystem>

#include "mosaic/task/checkpoint.hpp"
#include "mosaic/task/cli_args.hpp"
#include "mosaic/task/experiment_io.hpp"
#include "walker_checkpoint.hpp"
#include "walker_experiment.hpp"

using namespace mosaic;

namespace {

constexpr const char* kProgram = "mosaic run walker";
constexpr const char* kUsage = R"(usage: mosaic run walker [options]

Runs the walker of Section 4: per seed, pretraining of 2 reward and 20 forward
modules on random-action data, 40 RL modules derived by LQR, then walking
trials from random initial states under MOSAIC-MR. Writes trials.csv,
trajectory.csv (each seed's first trial), modules.json and summary.json.

options:
  --config FILE   experiment YAML (the mosaic command passes launch_scripts/walker.yaml)
  --seeds N       number of seeds, 1.. (default 10)
  --trials N      walking trials per seed (default 10)
  --tau T         value-function time constant tau [s] (default 1)
  --jobs J        worker threads (default: one per core)
  --out DIR       output folder (default results/walker)
  --quick         short pretraining for smoke tests
  --oracle        control experiment, not MOSAIC-MR: LQR from the plant's own
                  equations (linearised as --oracle-at says), switched by the
                  true stance leg (trials.csv and summary.json only)
  --oracle-at W   where --oracle linearises: goal (default), upright (both
                  legs vertical, zero rates), every-step (the current state,
                  the LQR solved anew at every control step), or stand (not a
                  walker: an LQR holding the static-balance posture on the
                  stance leg, trials started there)
  --start-distribution D
                  trial starts: feasible (default in walker.yaml: only draws
                  from which the first-step search finds a first step) or
                  shipped (every draw)
  --tau-rule R    shared (one tau) or unstable-rate (tau_k = kappa / (2
                  lambda_k), lambda_k the fastest unstable rate of module k's
                  forward A; --oracle: of its linearisation)
  --kappa K       kappa of --tau-rule unstable-rate (default 1)
  --checkpoint-every N
                  write each seed's checkpoint every N trials (and after its
                  last) into OUT/checkpoints (default 5; 0: none; not with --oracle,
                  which learns nothing)
  --resume DIR    continue the run in DIR (its --out) from each seed's last
                  checkpoint, with the options it was started with; the
                  files written are those of a run never stopped
  -h, --help      this text
exit status: 0 success, 1 a run failed, 2 bad input
)";

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  std::string config_path;
  std::optional<std::string> out_arg, resume;
  int checkpoint_every = 5;  // trials (README "Checkpoints and resume": its cost)
  std::optional<int> seeds, trials;
  std::optional<double> tau, kappa;
  std::optional<sim::WalkerTaskParams::StartDistribution> start_distribution;
  std::optional<LqrDerivation::TauRule> tau_rule;
  int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool quick = false, oracle = false;
  OracleLinearization oracle_at = OracleLinearization::goal;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) cli::usage_error(kProgram, a + " needs a value");
      return args[++i];
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--config") config_path = value();
    else if (a == "--seeds") seeds = cli::parse_int(kProgram, a, value(), 1);
    else if (a == "--trials") trials = cli::parse_int(kProgram, a, value(), 1);
    else if (a == "--tau") tau = cli::parse_positive(kProgram, a, value());
    else if (a == "--jobs") jobs = cli::parse_int(kProgram, a, value(), 1);
    else if (a == "--out") out_arg = value();
    else if (a == "--checkpoint-every") checkpoint_every = cli::parse_int(kProgram, a, value(), 0);
    else if (a == "--resume") resume = value();
    else if (a == "--quick") quick = true;
    else if (a == "--oracle") oracle = true;
    else if (a == "--oracle-at") {
      const std::string w = value();
      if (w == "goal") oracle_at = OracleLinearization::goal;
      else if (w == "upright") oracle_at = OracleLinearization::upright;
      else if (w == "every-step") oracle_at = OracleLinearization::every_step;
      else if (w == "stand") oracle_at = OracleLinearization::stand;
      else cli::usage_error(kProgram, "--oracle-at must be goal, upright, every-step or stand, not '" + w + "'");
    } else if (a == "--start-distribution") {
      const std::string d = value();
      if (d == "feasible") start_distribution = sim::WalkerTaskParams::StartDistribution::feasible;
      else if (d == "shipped") start_distribution = sim::WalkerTaskParams::StartDistribution::shipped;
      else cli::usage_error(kProgram, "--start-distribution must be feasible or shipped, not '" + d + "'");
    } else if (a == "--tau-rule") {
      const std::string r = value();
      if (r == "shared") tau_rule = LqrDerivation::TauRule::shared;
      else if (r == "unstable-rate") tau_rule = LqrDerivation::TauRule::unstable_rate;
      else cli::usage_error(kProgram, "--tau-rule must be shared or unstable-rate, not '" + r + "'");
    } else if (a == "--kappa") kappa = cli::parse_positive(kProgram, a, value());
    else cli::usage_error(kProgram, "unknown option '" + a + "'");
  }
  WalkerExperimentConfig c;
  if (!config_path.empty()) {
    try {
      c = load_walker_config(config_path);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 2;
    }
  }
  if (seeds) c.seeds = *seeds;
  if (trials) c.trials = *trials;
  if (tau) c.lqr.tau = *tau;
  if (tau_rule) c.lqr.tau_rule = *tau_rule;
  if (kappa) c.lqr.kappa = *kappa;
  if (start_distribution) c.task.start_distribution = *start_distribution;
  c.propagate();
  const std::string out = cli::output_folder(kProgram, out_arg, resume, "results/walker");
  if (oracle && resume) cli::usage_error(kProgram, "--oracle learns nothing and writes no checkpoints; run it again instead of --resume");
  cli::check_output_dir(kProgram, out);
  const WalkerPretraining& pre = quick ? c.quick_pretraining : c.pretraining;
  SeedCheckpointing ck;
  ck.dir = (std::filesystem::path(out) / "checkpoints").string();
  ck.every = oracle ? 0 : checkpoint_every;
  ck.resume = resume.has_value();
  try {
    ck.key = walker_checkpoint_key(config_path, c, quick);
    if (ck.every > 0) std::filesystem::create_directories(ck.dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s: %s\n", kProgram, ck.dir.c_str(), e.what());
    return 2;
  }
  try {
    check_seed_checkpoints(ck, "walker", c.first_seed, c.seeds);
  } catch (const CheckpointError& e) {
    std::fprintf(stderr, "%s: %s; nothing was written\n", kProgram, e.what());
    return 1;
  }
  const SeedCheckpointing* checkpoints = ck.every > 0 || ck.resume ? &ck : nullptr;

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<WalkerSeedResult> results(c.seeds);
  std::atomic<int> next{0};
  std::mutex error_mutex;
  std::optional<std::string> error;
  std::vector<std::thread> pool;
  for (int w = 0; w < std::max(1, std::min(jobs, c.seeds)); ++w)
    pool.emplace_back([&] {
      for (int i; (i = next.fetch_add(1)) < c.seeds;) {
        try {
          results[i] = oracle ? run_walker_oracle_seed(c, c.first_seed + i, oracle_at)
                              : run_walker_seed(c, pre, c.first_seed + i, checkpoints);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (!error) error = "seed " + std::to_string(c.first_seed + i) + ": " + e.what();
        }
      }
    });
  for (auto& t : pool) t.join();
  if (error) {
    discard_failed_run(ck);
    std::fprintf(stderr, "%s: %s; nothing was written\n", kProgram, error->c_str());
    return 1;
  }
  WalkerSummary s = summarize_walker(results);
  if (oracle) {
    static const char* names[] = {"oracle-lqr-goal", "oracle-lqr-upright", "oracle-lqr-every-step", "oracle-lqr-stand"};
    s.controller = names[static_cast<int>(oracle_at)];
  }
  s.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.peak_rss_mb = peak_rss_mb();
  try {
    write_walker_outputs(out, c, results, s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", kProgram, e.what());
    return 1;
  }
  std::printf("walker: %d seeds x %d trials: mean %.1f steps (min %d), %d falls, stride CV %.3f (max %.3f), "
              "RL modules carrying 95%%: %d (left swing %d, right swing %d), %.0f%% of top-module switches within "
              "0.05 s of a heel strike, %.1f s\n",
              s.seeds, c.trials, s.mean_steps, s.min_steps, s.falls, s.stride_cv, s.stride_cv_max, s.rl_modules_used_95,
              s.rl_modules_used_95_left, s.rl_modules_used_95_right, 100.0 * s.top_switch_near_contact, s.wall_seconds);
  auto pct = [](int a, int b) { return b > 0 ? 100.0 * a / b : 0.0; };
  if (oracle_at != OracleLinearization::stand || !oracle)
    std::printf("starts (%s): a first step is feasible from %.0f%% of the trial starts (%.0f%% under zero torque); "
                "of the %d shipped draws examined, %.1f%% feasible (%.1f%% bang-bang with <= %d switch%s, %.1f%% zero torque)\n",
                c.task.start_distribution == sim::WalkerTaskParams::StartDistribution::feasible ? "feasible" : "shipped",
                pct(s.starts.starts_feasible, s.starts.starts), pct(s.starts.starts_zero_torque, s.starts.starts),
                s.starts.draws, pct(s.starts.draws_feasible, s.starts.draws), pct(s.starts.draws_bang_bang, s.starts.draws),
                c.task.feasibility_switches, c.task.feasibility_switches == 1 ? "" : "es",
                pct(s.starts.draws_zero_torque, s.starts.draws));
  if (oracle && oracle_at == OracleLinearization::stand) {
    const WalkerStandPosture p = walker_stand_posture(c.plant, c.task, kStandTorqueShare);
    std::printf("stand: balance posture theta_L %.2f deg, theta_R %.2f deg, holding torque %.4f N m; its posture "
                "error (Eqs 35-36) %.4f rad^2\n",
                p.x[0] * 180.0 / std::numbers::pi, p.x[1] * 180.0 / std::numbers::pi, p.torque, p.posture_error);
  }
  std::printf("reward rate (cumulative reward / seconds): %.4f 1/s over all trials, %.4f over the %d without a fall\n-> %s\n",
              s.reward_rate, s.reward_rate_no_fall, s.trials_no_fall, out.c_str());
  return 0;
}
