// Recorder component: writes the library runner's files (trials.csv,
// blocks.csv, modules.json, summary.json) from the topics alone.
//
// Ports:
//   subscribes trial_summary  mosaic_msgs/TrialSummary (profile lockstep_log, transient-local
//              as the plant's writer: a rejoined recorder gets the trials it missed); with
//              --pipelines J, p0/trial_summary .. p<J-1>/trial_summary
// Parameters: config, run_id; the output folder is the container's --out.
// modules.json is rebuilt from the seeds (pretraining is deterministic per
// seed); everything else comes from the TrialSummary messages. A summary
// that does not fit the run (another run's, a seed, block or trial outside
// it or already recorded, wrong sizes, values not finite) is dropped and
// counted, so no input can make it write a wrong file or hold more than the
// run's trials. On a terminal it shows the library runner's progress line
// (blocks done, blocks/s, time left; every 0.5 s, erased at the end);
// otherwise it prints the progress every 10 s (trials, rate, time left).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <tuple>
#include <unistd.h>

#include "pendulum_checkpoint.hpp"
#include "pendulum_results.hpp"
#include "framework/checkpoints.hpp"
#include "framework/journal.hpp"
#include "framework/component.hpp"
#include "framework/lockstep.hpp"
#include "pendulum_agents.hpp"
#include "pendulum_run.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class RecorderNode final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    Parameters p(ctx);
    run_ = load_pendulum_run(p);
    p.finish();
    misses_.assign(run_.params.pipelines, 0);
    out_ = run_.params.out_dir.empty() ? "results/pendulum" : run_.params.out_dir;
    expected_ = static_cast<long long>(run_.config.seeds) * run_.schedule.blocks() * run_.schedule.trials_per_block;
    blocks_total_ = run_.config.seeds * run_.schedule.blocks();
    modules_ = reported_rl_modules(run_);
    for (int j = 0; j < run_.params.pipelines; ++j) {
      subs_.push_back(node.create_subscription<msg::TrialSummary>(pipeline_topic(topics::trial_summary, j, run_.params.pipelines),
                                                                  trial_summary_qos(), [this, j](const msg::TrialSummary& t) { on_trial(t, j); }));
      require_writers(subs_.back());
    }
    ckpt_ = ComponentCheckpoints(ctx.name, "pendulum", run_.params);
    // Values, not this: the writer's jobs may outlive the component.
    ckpt_.set_lanes([first = run_.config.first_seed, seeds = run_.config.seeds, pipelines = run_.params.pipelines](int seed) {
      return pipeline_of_seed(first, seeds, pipelines, seed);
    });
    if (ckpt_.rejoining()) rejoin();
    else if (ckpt_.enabled() || !ckpt_.resume_cuts().empty()) resume();
  }
  bool can_rejoin() const override { return true; }
  bool aggregates_pipelines() const override { return true; }
  void start() override { t0_ = last_progress_ = std::chrono::steady_clock::now(); }
  void tick(std::chrono::steady_clock::time_point now) override {
    if (done_) return;
    if (tty_) {
      // The line mosaic_pendulum prints (sim/pendulum/mosaic_pendulum_main.cpp).
      if (now - last_progress_ < std::chrono::milliseconds(500)) return;
      last_progress_ = now;
      const double elapsed = std::chrono::duration<double>(now - t0_).count(), rate = blocks_done_ / std::max(elapsed, 1e-9);
      std::fprintf(stderr, "\r[%s tau=%g] blocks %d/%d  %.1f blocks/s  %.0f s left   ", name(run_.config.agent.algorithm),
                   run_.config.agent.rl.tau, blocks_done_, blocks_total_, rate, rate > 0 ? (blocks_total_ - blocks_done_) / rate : 0.0);
      line_shown_ = true;
      return;
    }
    if (now - last_progress_ < std::chrono::seconds(10)) return;
    last_progress_ = now;
    const double elapsed = std::chrono::duration<double>(now - t0_).count(), rate = received_ / std::max(elapsed, 1e-9);
    std::fprintf(stderr, "recorder: %lld/%lld trials (%.0f%%), %.0f trials/s, %.0f s left\n", received_, expected_,
                 100.0 * static_cast<double>(received_) / static_cast<double>(expected_), rate,
                 rate > 0 ? static_cast<double>(expected_ - received_) / rate : 0.0);
  }
  bool done() const override { return done_; }
  int exit_code() const override { return error_.empty() ? 0 : 1; }
  std::string status() const override {
    if (!error_.empty()) return error_;
    return std::to_string(received_) + " trials" + (drops_.count() ? ", " + drops_.status() : "");
  }

 private:
  /// t from pipeline j's plant.
  void on_trial(const msg::TrialSummary& t, int j) {
    if (done_) return;
    if (const std::string why = misfit(t); !why.empty()) {
      // A rejoined recorder gets the plants' last trials again from their
      // writers' history: those in its log are expected, not drops.
      if (ckpt_.rejoining() && why == kRecordedAlready) return;
      return drops_.drop("trial_summary", t.step, why);
    }
    auto& seed = seeds_[static_cast<int>(t.seed)];
    seed.seed = static_cast<int>(t.seed);
    TrialRecord rec;
    rec.seed = static_cast<int>(t.seed);
    rec.block = static_cast<int>(t.block);
    rec.trial = static_cast<int>(t.trial);
    rec.sub_environment = run_.schedule.at(rec.block);
    rec.cumulative_reward = t.cumulative_reward;
    rec.over_rotated = t.over_rotated;
    rec.steps = static_cast<int>(t.steps);
    rec.mean_lambda_c = t.mean_lambda_c;
    rec.mean_td2 = t.mean_td2;
    seed.control_steps += rec.steps;
    count_trial(rec.seed, rec.block);
    misses_[j] = t.deadline_misses;  // each pipeline's plant counts its own, over all its seeds
    if (log_.is_open()) {
      log_.append(format_row(trial_row(rec)));
      if (rec.trial == run_.schedule.trials_per_block && ckpt_.due(rec.block, rec.block == run_.schedule.blocks())) {
        // The rows so far (fsynced first, by the writer), then the cut's file that records how many.
        Checkpoint c;
        put_log_cut(c, "trials", log_);
        for (size_t p = 0; p < misses_.size(); ++p) c.put_integer("deadline_misses." + std::to_string(p), misses_[p]);
        ckpt_.write(std::move(c), {rec.seed, rec.block},
                    [fd = log_.dup_fd(), path = log_.path()] { AppendLog::fsync_and_close(fd, path); });
      }
    }
    seed.trials.push_back(std::move(rec));
    if (++received_ == expected_) finish();
  }
  /// "" when t is a trial of this run not recorded yet, else why not.
  std::string misfit(const msg::TrialSummary& t) {
    if (t.run_id != run_.run_id) return "another run's";
    const long long first = run_.config.first_seed, seed = t.seed;
    if (seed < first || seed >= first + run_.config.seeds) return "seed " + std::to_string(t.seed) + " is not one of this run's";
    if (t.block < 1 || t.block > static_cast<uint32_t>(run_.schedule.blocks()) || t.trial < 1 ||
        t.trial > static_cast<uint32_t>(run_.schedule.trials_per_block))
      return "block " + std::to_string(t.block) + ", trial " + std::to_string(t.trial) + " is outside the schedule";
    std::string why = size_or_why(t.mean_lambda_c, modules_, "mean_lambda_c");
    if (why.empty()) why = size_or_why(t.mean_td2, modules_, "mean_td2");
    if (why.empty()) why = finite_or_why(t.mean_lambda_c, "mean_lambda_c");
    if (why.empty()) why = finite_or_why(t.mean_td2, "mean_td2");
    if (why.empty() && !std::isfinite(t.cumulative_reward)) why = "cumulative_reward is not finite";
    if (why.empty() && !recorded_.insert({t.seed, t.block, t.trial}).second) why = kRecordedAlready;
    return why;
  }
  /// One more trial of (seed, block) is in; a block is done when all its trials are.
  void count_trial(int seed, int block) {
    if (++block_trials_[{seed, block}] == run_.schedule.trials_per_block) ++blocks_done_;
  }
  void finish() {
    if (line_shown_) std::fprintf(stderr, "\r%*s\r", 70, "");  // as the library runner leaves it
    line_shown_ = false;
    try {
      pretrain_all(run_);  // every seed at once (a no-op when this process's learners have them)
      std::vector<SeedResult> results;
      for (auto& [s, r] : seeds_) {
        r.modules = pretrained_modules(run_, s);
        results.push_back(std::move(r));
      }
      PendulumExperimentConfig c = run_.config;
      RunSummary summary = summarize(c, run_.schedule, results);
      summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
      long long misses = 0;
      for (unsigned m : misses_) misses += m;
      summary.deadline_misses = misses;
      write_pendulum_outputs(out_, c, run_.schedule, results, summary);
      std::fprintf(stderr, "recorder: wrote %s (%lld trials, %lld deadline misses)\n", out_.c_str(), received_, misses);
    } catch (const std::exception& e) {
      error_ = std::string("recorder: ") + e.what();
      std::fprintf(stderr, "%s\n", error_.c_str());
    }
    done_ = true;
  }

  /// A row of the log: a trial recorded before (once: a row past a cut comes again).
  void take_logged(TrialRecord rec) {
    if (!recorded_.insert({static_cast<uint32_t>(rec.seed), static_cast<uint32_t>(rec.block), static_cast<uint32_t>(rec.trial)}).second) return;
    auto& seed = seeds_[rec.seed];
    seed.seed = rec.seed;
    seed.control_steps += rec.steps;
    count_trial(rec.seed, rec.block);
    seed.trials.push_back(std::move(rec));
    ++received_;
  }
  /// restart: rejoin (framework/journal.hpp): the recorder's journal is its
  /// log. Every whole row of it is taken (the plant sends no trial twice),
  /// and the trials the plants sent while this process was away come from
  /// their writers' history (trial_summary is transient-local, the last 1000
  /// trials; in lock-step no more than the few since the learners stopped).
  void rejoin() {
    const std::string log_path = ckpt_.log_path("trials");
    const ResumeCut cut = ckpt_.latest_cut();
    std::optional<Checkpoint> c;
    if (cut.valid()) c = ckpt_.read(cut);
    const int K = static_cast<int>(reported_rl_modules(run_));
    const std::vector<std::vector<double>> rows = rejoin_log(log_, c ? &*c : nullptr, "trials", log_path, trial_row_width(K));
    if (c)
      for (size_t p = 0; p < misses_.size(); ++p) misses_[p] = static_cast<unsigned>(c->integer("deadline_misses." + std::to_string(p)));
    for (size_t i = 0; i < rows.size(); ++i) take_logged(trial_from_row(rows[i], K, log_path, i));
    log_rejoin(ckpt_.component(), cut, static_cast<long long>(rows.size()));
  }

  /// Starting afresh: a new log. Resuming: the rows of every pipeline up to
  /// its cut (from the recorder's latest file among the cuts; rows past a
  /// cut are left out: that pipeline's plant sends them again).
  void resume() {
    const std::string log_path = ckpt_.log_path("trials");
    const std::vector<ResumeCut>& cuts = ckpt_.resume_cuts();
    std::optional<Checkpoint> latest;
    if (!cuts.empty()) {
      if (static_cast<int>(cuts.size()) != run_.params.pipelines)
        throw CheckpointError("resume_cuts has " + std::to_string(cuts.size()) + " cuts for " +
                              std::to_string(run_.params.pipelines) + " pipelines");
      latest = ckpt_.read_latest("trials");
      if (latest) {
        const Checkpoint& c = *latest;
        const int K = static_cast<int>(reported_rl_modules(run_));
        // The log is kept as it is and appended to: a row past a cut comes
        // again (the same numbers) and is taken once.
        const std::vector<std::vector<double>> rows = logged_rows(c, "trials", log_path, trial_row_width(K));
        for (size_t p = 0; p < misses_.size(); ++p) misses_[p] = static_cast<unsigned>(c.integer("deadline_misses." + std::to_string(p)));
        for (size_t i = 0; i < rows.size(); ++i) {
          TrialRecord rec = trial_from_row(rows[i], K, log_path, i);
          const int j = pipeline_of_seed(run_.config.first_seed, run_.config.seeds, run_.params.pipelines, rec.seed);
          const ResumeCut cut = cuts[static_cast<size_t>(j)];
          if (!cut.valid() || rec.seed > cut.seed || (rec.seed == cut.seed && rec.block > cut.block)) continue;
          take_logged(std::move(rec));
        }
      }
    } else {
      ckpt_.clear();
    }
    if (!ckpt_.enabled()) return;
    if (latest) reopen_log(log_, *latest, "trials", log_path);
    else log_.open(log_path);
  }

  static constexpr const char* kRecordedAlready = "this trial is recorded already";
  PendulumRun run_;
  ComponentCheckpoints ckpt_;
  AppendLog log_;
  std::string out_, error_;
  long long expected_ = 0, received_ = 0;
  std::vector<unsigned> misses_;  // the latest count of each pipeline's plant
  bool done_ = false;
  std::map<int, SeedResult> seeds_;
  std::chrono::steady_clock::time_point t0_, last_progress_;
  const bool tty_ = ::isatty(2) != 0;
  bool line_shown_ = false;
  int blocks_done_ = 0, blocks_total_ = 0;
  std::map<std::pair<int, int>, int> block_trials_;  // (seed, block) -> trials in: bounded by the run's blocks
  size_t modules_ = 0;
  std::set<std::tuple<uint32_t, uint32_t, uint32_t>> recorded_;  // (seed, block, trial)
  DropCounter drops_{"recorder"};
  std::vector<std::shared_ptr<bridge::Subscription<msg::TrialSummary>>> subs_;  // one per pipeline
};

}  // namespace mosaic

using mosaic::RecorderNode;
MOSAIC_REGISTER_COMPONENT(RecorderNode, "mosaic::Recorder")
