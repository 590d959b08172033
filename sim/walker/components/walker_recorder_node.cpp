// Walker recorder component: writes the walker library runner's files
// (trials.csv, trajectory.csv, modules.json, summary.json) from the topics
// alone, each atomically, once every trial and sample of the run has come.
//
// Ports:
//   subscribes walker_trial   mosaic_msgs/WalkerTrial  (lock-step log QoS)
//              walker_sample  mosaic_msgs/WalkerSample (lock-step QoS: reliable keep-all)
//              with --pipelines J, p0/<topic> .. p<J-1>/<topic>: made once for the run
// Parameters: config, run_id; the output folder is the container's --out
// (default results/walker, as the library runner's).
// modules.json comes from walker_modules(run, seed) (the modules file, or
// pretraining: deterministic per seed); the trial rows, the first trials'
// samples and the plants' deadline misses from the messages.
// With checkpoints (framework/checkpoints.hpp) every trial row and sample
// goes to an append-only log (recorder.trials, recorder.samples), and after
// each due trial, once that seed's samples are all in (the two topics are not
// ordered against each other), the recorder's file of the cut records both
// logs' lengths; resuming, it takes the rows up to each pipeline's cut.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <set>

#include "framework/checkpoints.hpp"
#include "framework/component.hpp"
#include "framework/lockstep.hpp"
#include "mosaic/task/experiment_io.hpp"
#include "walker_checkpoint.hpp"
#include "walker_run.hpp"
#include "walker_starts.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class WalkerRecorder final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    Parameters p(ctx);
    run_ = load_walker_run(p);
    p.finish();
    out_ = run_.out_dir.empty() ? "results/walker" : run_.out_dir;
    expected_ = static_cast<long long>(run_.config.seeds) * run_.config.trials;
    misses_.assign(run_.pipelines, 0);
    for (int j = 0; j < run_.pipelines; ++j) {
      trial_subs_.push_back(node.create_subscription<msg::WalkerTrial>(
          pipeline_topic(topics::walker_trial, j, run_.pipelines), trial_summary_qos(),
          [this, j](const msg::WalkerTrial& t) { on_trial(t, j); }));
      sample_subs_.push_back(node.create_subscription<msg::WalkerSample>(
          pipeline_topic(topics::walker_sample, j, run_.pipelines), lockstep_qos(),
          [this](const msg::WalkerSample& s) { on_sample(s); }));
      require_writers(trial_subs_.back());
      require_writers(sample_subs_.back());
    }
    ckpt_ = ComponentCheckpoints(ctx.name, "walker", run_.params);
    // Values, not this: the writer's jobs may outlive the component.
    ckpt_.set_lanes([first = run_.config.first_seed, seeds = run_.config.seeds, pipelines = run_.pipelines](int seed) {
      return pipeline_of_seed(first, seeds, pipelines, seed);
    });
    if (ckpt_.enabled() || !ckpt_.resume_cuts().empty()) resume();
  }
  bool aggregates_pipelines() const override { return true; }
  void start() override { t0_ = std::chrono::steady_clock::now(); }
  bool done() const override { return done_; }
  int exit_code() const override { return error_.empty() ? 0 : 1; }
  std::string status() const override {
    if (!error_.empty()) return error_;
    return std::to_string(received_) + " trials" + (drops_.count() ? ", " + drops_.status() : "");
  }

 private:
  WalkerSeedResult& seed(uint32_t s) {
    WalkerSeedResult& r = seeds_[static_cast<int>(s)];
    r.seed = static_cast<int>(s);
    return r;
  }
  /// t from pipeline j's plant.
  /// "" when `seed` is one of this run's, else why not.
  std::string seed_misfit(const std::string& run_id, uint32_t seed) const {
    if (run_id != run_.run_id) return "another run's";
    const long long first = run_.config.first_seed, s = seed;
    return s < first || s >= first + run_.config.seeds ? "seed " + std::to_string(seed) + " is not one of this run's" : "";
  }
  void on_trial(const msg::WalkerTrial& t, int j) {
    if (done_) return;
    // Input: this run's seed and trial, once, finite (else dropped and counted).
    std::string why = seed_misfit(t.run_id, t.seed);
    if (why.empty() && (t.trial >= static_cast<uint32_t>(run_.config.trials)))
      why = "trial " + std::to_string(t.trial) + " is outside the run";
    if (why.empty() && !(std::isfinite(t.cumulative_reward) && std::isfinite(t.seconds))) why = "a value is not finite";
    if (why.empty()) why = finite_or_why(t.sum_lambda_c, "sum_lambda_c");
    if (why.empty() && !recorded_.insert({t.seed, t.trial}).second) why = "this trial is recorded already";
    if (!why.empty()) return drops_.drop("walker_trial", t.step, why);
    WalkerTrialRow row;
    WalkerTrialRecord& rec = row.record;
    rec.seed = static_cast<int>(t.seed);
    rec.trial = static_cast<int>(t.trial);
    rec.steps = static_cast<int>(t.steps);
    rec.seconds = t.seconds;
    rec.fell = t.fell;
    rec.stride_mean = t.stride_mean;
    rec.stride_cv = t.stride_cv;
    rec.strides_after_first_second = static_cast<int>(t.strides_after_first_second);
    rec.cumulative_reward = t.cumulative_reward;
    rec.sum_lambda_c = t.sum_lambda_c;
    rec.sum_lambda_c_left_swing = t.sum_lambda_c_left_swing;
    rec.sum_lambda_c_right_swing = t.sum_lambda_c_right_swing;
    rec.top_switches = static_cast<int>(t.top_switches);
    rec.top_switches_near_contact = static_cast<int>(t.top_switches_near_contact);
    row.control_steps = t.control_steps;
    row.samples = t.trajectory_samples;
    misses_[j] = t.deadline_misses;  // each pipeline's plant counts its own, over all its seeds
    if (trials_log_.is_open()) {
      trials_log_.append(format_row(walker_trial_row(row)));
      if (ckpt_.due(rec.trial + 1, rec.trial + 1 == run_.config.trials)) pending_.push_back({{rec.seed, rec.trial + 1}, misses_});
    }
    take(std::move(row));
    write_due_checkpoints();
    finish_if_complete();
  }
  /// A trial row of this run, new: into its seed's results.
  void take(WalkerTrialRow&& row) {
    WalkerSeedResult& r = seed(static_cast<uint32_t>(row.record.seed));
    r.trials.push_back(std::move(row.record));
    r.control_steps += row.control_steps;
    samples_expected_[r.seed] += static_cast<size_t>(row.samples);
    ++received_;
  }
  bool samples_complete(int s) const {
    const auto it = samples_expected_.find(s);
    const auto got = seeds_.find(s);
    return (it == samples_expected_.end() ? 0 : it->second) == (got == seeds_.end() ? 0 : got->second.trajectory.size());
  }
  /// The cuts whose rows are all in (a cut's seed has all its samples), in
  /// the order they came: the logs fsynced, then the cut's file that records them.
  void write_due_checkpoints() {
    while (!pending_.empty() && samples_complete(pending_.front().cut.seed)) {
      Checkpoint c;
      put_log_cut(c, "trials", trials_log_);
      put_log_cut(c, "samples", samples_log_);
      const std::vector<unsigned>& misses = pending_.front().misses;
      for (size_t p = 0; p < misses.size(); ++p) c.put_integer("deadline_misses." + std::to_string(p), misses[p]);
      ckpt_.write(std::move(c), pending_.front().cut,
                  [logs = std::vector<std::pair<int, std::string>>{{trials_log_.dup_fd(), trials_log_.path()},
                                                                   {samples_log_.dup_fd(), samples_log_.path()}}] {
                    AppendLog::fsync_and_close(logs);
                  });
      pending_.pop_front();
    }
  }
  void on_sample(const msg::WalkerSample& m) {
    if (done_) return;
    std::string why = seed_misfit(m.run_id, m.seed);
    if (why.empty()) why = size_or_why(m.lambda_c, static_cast<size_t>(run_.config.arbiter.rl_modules), "lambda_c");
    if (why.empty()) why = finite_or_why(m.x, "x");
    if (why.empty()) why = finite_or_why(m.lambda_c, "lambda_c");
    if (!why.empty()) return drops_.drop("walker_sample", m.sample_index, why);
    WalkerSeedResult& r = seed(m.seed);
    if (m.sample_index != r.trajectory.size()) {
      fail("walker_sample of seed " + std::to_string(m.seed) + ": sample " + std::to_string(m.sample_index) +
           " came after " + std::to_string(r.trajectory.size()) + " samples");
      return;
    }
    if (m.x.size() != 4) {
      fail("walker_sample of seed " + std::to_string(m.seed) + ": x has " + std::to_string(m.x.size()) + " values, not 4");
      return;
    }
    WalkerSample w;
    w.time = m.trial_time;
    w.x = Eigen::Vector4d(m.x[0], m.x[1], m.x[2], m.x[3]);
    w.stance = m.stance == sim::name(sim::Leg::left) ? sim::Leg::left : sim::Leg::right;
    w.u = m.u;
    w.heel_strike = m.heel_strike;
    w.lambda_c = Eigen::Map<const Eigen::VectorXd>(m.lambda_c.data(), static_cast<Eigen::Index>(m.lambda_c.size()));
    w.top_reward = m.top_reward;
    w.top_forward = m.top_forward;
    if (samples_log_.is_open()) samples_log_.append(format_row(walker_sample_row({r.seed, static_cast<long long>(m.sample_index), w})));
    r.trajectory.push_back(std::move(w));
    write_due_checkpoints();
    finish_if_complete();
  }
  /// Every trial and every announced sample has come (the two topics are not
  /// ordered against each other).
  void finish_if_complete() {
    if (received_ < expected_) return;
    for (const auto& [s, r] : seeds_) {
      const auto it = samples_expected_.find(s);
      if (r.trajectory.size() != (it == samples_expected_.end() ? 0 : it->second)) return;
    }
    finish();
  }
  void fail(const std::string& why) {
    error_ = "walker recorder: " + why;
    std::fprintf(stderr, "%s\n", error_.c_str());
    done_ = true;
  }
  void finish() {
    try {
      pretrain_all(run_);  // every seed at once (a no-op when this process's learners have them)
      std::vector<WalkerSeedResult> results;
      for (auto& [s, r] : seeds_) {
        r.modules = walker_modules(run_, s);
        r.starts = walker_run_starts(run_, s).counts;  // as the plant drew them (the same draws; in its process, the same object)
        results.push_back(std::move(r));
      }
      WalkerSummary summary = summarize_walker(results);
      summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
      summary.peak_rss_mb = peak_rss_mb();
      long long misses = 0;
      for (unsigned m : misses_) misses += m;
      summary.deadline_misses = static_cast<int>(misses);
      write_walker_outputs(out_, run_.config, results, summary);
      std::fprintf(stderr, "walker recorder: wrote %s (%lld trials, %lld deadline misses)\n", out_.c_str(), received_, misses);
    } catch (const std::exception& e) {
      error_ = std::string("walker recorder: writing the results failed: ") + e.what();
      std::fprintf(stderr, "%s\n", error_.c_str());
    }
    done_ = true;
  }

  /// Starting afresh: new logs. Resuming: the rows and samples of every
  /// pipeline up to its cut (from the recorder's latest file among the cuts;
  /// those past a cut are left out: that pipeline's plant sends them again).
  void resume() {
    const std::vector<ResumeCut>& cuts = ckpt_.resume_cuts();
    std::optional<Checkpoint> latest;
    if (!cuts.empty()) {
      if (static_cast<int>(cuts.size()) != run_.pipelines)
        throw CheckpointError("resume_cuts has " + std::to_string(cuts.size()) + " cuts for " + std::to_string(run_.pipelines) +
                              " pipelines");
      latest = ckpt_.read_latest("trials");
    } else {
      ckpt_.clear();
    }
    if (latest) {
      const Checkpoint& c = *latest;
      const int K = run_.config.arbiter.rl_modules;
      const std::string trials_path = ckpt_.log_path("trials"), samples_path = ckpt_.log_path("samples");
      const auto rows = logged_rows(c, "trials", trials_path, walker_trial_row_width(K));
      const auto samples = logged_rows(c, "samples", samples_path, walker_sample_row_width(K));
      // A row is the cut's when its pipeline's cut has it: an earlier seed of
      // the pipeline, or a trial (sample) of the cut's seed before the cut.
      // The logs are appended to after a resume, so a row may be there twice
      // (the same numbers): it is taken once.
      const auto cut_of = [&](int s) { return cuts[static_cast<size_t>(pipeline_of_seed(run_.config.first_seed, run_.config.seeds, run_.pipelines, s))]; };
      std::set<std::pair<int, long long>> taken;
      for (size_t i = 0; i < samples.size(); ++i) {
        WalkerSampleRow w = walker_sample_from_row(samples[i], K, samples_path, i);
        const ResumeCut cut = cut_of(w.seed);
        if (!cut.valid() || w.seed > cut.seed || !taken.insert({w.seed, w.index}).second) continue;
        WalkerSeedResult& r = seed(static_cast<uint32_t>(w.seed));
        if (w.index != static_cast<long long>(r.trajectory.size()))
          c.fail(samples_path + ": row " + std::to_string(i + 1) + ": sample " + std::to_string(w.index) + " of seed " +
                 std::to_string(w.seed) + " comes after " + std::to_string(r.trajectory.size()));
        r.trajectory.push_back(std::move(w.sample));
      }
      taken.clear();
      for (size_t i = 0; i < rows.size(); ++i) {
        WalkerTrialRow t = walker_trial_from_row(rows[i], K, trials_path, i);
        const ResumeCut cut = cut_of(t.record.seed);
        if (!cut.valid() || t.record.seed > cut.seed || (t.record.seed == cut.seed && t.record.trial >= cut.block)) continue;
        if (t.record.trial >= run_.config.trials || !taken.insert({t.record.seed, t.record.trial}).second) continue;
        recorded_.insert({static_cast<uint32_t>(t.record.seed), static_cast<uint32_t>(t.record.trial)});
        take(std::move(t));
      }
      for (size_t p = 0; p < misses_.size(); ++p) misses_[p] = static_cast<unsigned>(c.integer("deadline_misses." + std::to_string(p)));
      for (const auto& [s, r] : seeds_)
        if (!samples_complete(s)) c.fail("seed " + std::to_string(s) + " has " + std::to_string(r.trajectory.size()) +
                                         " samples in " + samples_path + ", its first trial " + std::to_string(samples_expected_[s]));
    }
    if (!ckpt_.enabled()) return;
    if (latest) {
      reopen_log(trials_log_, *latest, "trials", ckpt_.log_path("trials"));
      reopen_log(samples_log_, *latest, "samples", ckpt_.log_path("samples"));
    } else {
      trials_log_.open(ckpt_.log_path("trials"));
      samples_log_.open(ckpt_.log_path("samples"));
    }
  }

  WalkerRun run_;
  ComponentCheckpoints ckpt_;
  AppendLog trials_log_, samples_log_;
  struct PendingCut {
    ResumeCut cut;
    std::vector<unsigned> misses;  // the plants' counts when the cut's trial came
  };
  std::deque<PendingCut> pending_;
  std::string out_, error_;
  long long expected_ = 0, received_ = 0;
  std::vector<unsigned> misses_;  // the latest count of each pipeline's plant
  bool done_ = false;
  std::map<int, WalkerSeedResult> seeds_;    // by seed: trials.csv and trajectory.csv in seed order
  std::map<int, size_t> samples_expected_;   // by seed: the samples its trials announced
  std::chrono::steady_clock::time_point t0_;
  std::vector<std::shared_ptr<bridge::Subscription<msg::WalkerTrial>>> trial_subs_;    // one per pipeline
  std::vector<std::shared_ptr<bridge::Subscription<msg::WalkerSample>>> sample_subs_;  // one per pipeline
  std::set<std::pair<uint32_t, uint32_t>> recorded_;  // (seed, trial)
  DropCounter drops_{"walker recorder"};
};

}  // namespace mosaic

using mosaic::WalkerRecorder;
MOSAIC_REGISTER_COMPONENT(WalkerRecorder, "mosaic::WalkerRecorder")
