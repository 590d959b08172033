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
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "framework/component.hpp"
#include "framework/lockstep.hpp"
#include "mosaic/task/experiment_io.hpp"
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
    WalkerSeedResult& r = seed(t.seed);
    WalkerTrialRecord rec;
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
    r.trials.push_back(std::move(rec));
    r.control_steps += t.control_steps;
    samples_expected_[r.seed] += t.trajectory_samples;
    misses_[j] = t.deadline_misses;  // each pipeline's plant counts its own, over all its seeds
    ++received_;
    finish_if_complete();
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
    r.trajectory.push_back(std::move(w));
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
        r.starts = walker_trial_starts(run_.config.plant, run_.config.task, run_.config.trials, s).counts;  // as the plant drew them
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

  WalkerRun run_;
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
