// Recorder component: writes the library runner's files (trials.csv,
// blocks.csv, modules.json, summary.json) from the topics alone.
//
// Ports:
//   subscribes trial_summary  mosaic_msgs/TrialSummary (lock-step QoS); with
//              --pipelines J, p0/trial_summary .. p<J-1>/trial_summary
// Parameters: config, run_id; the output folder is the container's --out.
// modules.json is rebuilt from the seeds (pretraining is deterministic per
// seed); everything else comes from the TrialSummary messages.
#include <chrono>
#include <cstdio>
#include <map>

#include "experiment/pendulum_results.hpp"
#include "framework/component.hpp"
#include "framework/pendulum_run.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class RecorderNode final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    run_ = load_pendulum_run(ctx);
    pipelines_ = ctx.pipelines;
    out_ = ctx.out_dir.empty() ? "results/pendulum" : ctx.out_dir;
    expected_ = static_cast<long long>(run_.config.seeds) * run_.schedule.blocks() * run_.schedule.trials_per_block;
    for (int j = 0; j < ctx.pipelines; ++j) {
      subs_.push_back(node.create_subscription<msg::TrialSummary>(pipeline_topic(topics::trial_summary, j, ctx.pipelines),
                                                                  lockstep_qos(), [this](const msg::TrialSummary& t) { on_trial(t); }));
      require_writers(subs_.back());
    }
  }
  bool aggregates_pipelines() const override { return true; }
  void start() override { t0_ = std::chrono::steady_clock::now(); }
  bool done() const override { return done_; }
  int exit_code() const override { return error_.empty() ? 0 : 1; }
  std::string status() const override { return error_.empty() ? std::to_string(received_) + " trials" : error_; }

 private:
  void on_trial(const msg::TrialSummary& t) {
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
    seed.trials.push_back(std::move(rec));
    misses_by_seed_[rec.seed] = t.deadline_misses;  // each pipeline's plant counts its own
    if (++received_ == expected_) finish();
  }
  void finish() {
    try {
      std::vector<SeedResult> results;
      for (auto& [s, r] : seeds_) {
        r.modules = pretrained_modules(run_, s);
        results.push_back(std::move(r));
      }
      PendulumExperimentConfig c = run_.config;
      RunSummary summary = summarize(c, run_.schedule, results);
      summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
      // A plant's count is cumulative over its seeds: a pipeline's total is its last seed's.
      std::map<int, unsigned> by_pipeline;
      for (const auto& [seed, m] : misses_by_seed_) by_pipeline[pipeline_of(seed)] = m;
      for (const auto& [j, m] : by_pipeline) misses_ += m;
      summary.deadline_misses = static_cast<long long>(misses_);
      write_pendulum_outputs(out_, c, run_.schedule, results, summary);
      std::fprintf(stderr, "recorder: wrote %s (%lld trials, %u deadline misses)\n", out_.c_str(), received_, misses_);
    } catch (const std::exception& e) {
      error_ = std::string("recorder: ") + e.what();
      std::fprintf(stderr, "%s\n", error_.c_str());
    }
    done_ = true;
  }

  PendulumRun run_;
  std::string out_, error_;
  long long expected_ = 0, received_ = 0;
  unsigned misses_ = 0;
  std::map<int, unsigned> misses_by_seed_;
  int pipelines_ = 1;
  int pipeline_of(int seed) const {
    for (int j = 0; j < pipelines_; ++j) {
      const auto [first, count] = pipeline_seeds(run_.config.first_seed, run_.config.seeds, j, pipelines_);
      if (seed >= first && seed < first + count) return j;
    }
    return 0;
  }
  bool done_ = false;
  std::map<int, SeedResult> seeds_;
  std::chrono::steady_clock::time_point t0_;
  std::vector<std::shared_ptr<bridge::Subscription<msg::TrialSummary>>> subs_;  // one per pipeline
};

}  // namespace mosaic

using mosaic::RecorderNode;
MOSAIC_REGISTER_COMPONENT(RecorderNode, "mosaic::Recorder")
