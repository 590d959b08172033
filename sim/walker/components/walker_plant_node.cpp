// Walker plant component: the two-link walker of Section 4 through its trials,
// in lock-step with a learner over DDS or in-process, and the run's recorder.
//
// Ports (namespace-relative topics, lock-step QoS):
//   publishes  state                  mosaic_msgs/State           every step k; sub_environment is the
//                                                                 stance leg ("left"/"right": ground truth
//                                                                 for analysis, no learner reads it)
//   subscribes action                 mosaic_msgs/Action          u(k)
//              rl/responsibility      mosaic_msgs/Responsibility  lambda_c(k)
//              reward/responsibility  mosaic_msgs/Responsibility  lambda_r(k)
//              forward/responsibility mosaic_msgs/Responsibility  lambda_f(k)
// Parameters: config, run_id, action_deadline (seconds, default 5),
// state_readers (learners reading state before the start: 4, or 1 for mosaic::WalkerAgent).
//
// It publishes State(k) and waits for Action(k) and the three responsibilities
// of step k; when Action(k) misses the deadline it applies zero torque, counts
// and logs the miss, and goes on. Initial states come from seed stream 2, as in
// the library runner. The walker's record needs the strides, which only the
// plant sees (the strike time and step length inside a control step), so this
// component also keeps each trial's book (the library runner's WalkerTrialBook)
// and writes trials.csv, trajectory.csv, modules.json and summary.json into
// --out at the end: the library runner's files.
#include <chrono>
#include <cstdio>
#include <map>
#include <optional>

#include "mosaic/task/experiment_io.hpp"
#include "mosaic/task/seed_stream.hpp"
#include "framework/component.hpp"
#include "framework/lockstep.hpp"
#include "walker_run.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class WalkerPlant final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    Parameters p(ctx);
    deadline_ = p.number("action_deadline", deadline_, [](double v) { return v > 0 ? "" : "must be > 0 [s]"; });
    // state_readers: how many learners read the state before the run may
    // start (4: reward, forward, rl and arbiter; 1: the whole WalkerAgent).
    state_readers_ = p.integer("state_readers", state_readers_, [](int v) { return v >= 1 ? "" : "must be >= 1"; });
    run_ = load_walker_run(p);
    p.finish();
    out_dir_ = run_.out_dir;
    no_responsibility_ = Eigen::VectorXd::Zero(c().arbiter.rl_modules);
    if (out_dir_.empty()) throw std::runtime_error(ctx.source + ": walker plant: the run needs --out (it writes the results)");
    state_pub_ = node.create_publisher<msg::State>(topics::state, lockstep_qos());
    action_sub_ = node.create_subscription<msg::Action>(topics::action, lockstep_qos(), [this](const msg::Action& a) {
      actions_[a.step] = a;
      advance();
    });
    const char* layers[3] = {topics::rl_responsibility, topics::reward_responsibility, topics::forward_responsibility};
    for (int l = 0; l < 3; ++l)
      resp_sub_[l] = node.create_subscription<msg::Responsibility>(layers[l], lockstep_qos(), [this, l](const msg::Responsibility& r) {
        resp_[l][r.step] = r;
        advance();
      });
    require_readers(state_pub_, state_readers_);
    require_writers(action_sub_);
    for (auto& s : resp_sub_) require_writers(s);
  }
  void start() override {
    t0_ = std::chrono::steady_clock::now();
    seed_index_ = 0;
    begin_seed();
  }
  void tick(std::chrono::steady_clock::time_point now) override {
    if (done_ || !waiting_) return;
    if (now > wait_started_ + std::chrono::duration<double>(deadline_)) {
      if (!trial_run_->done() && !actions_.count(step_)) {
        ++misses_;
        std::fprintf(stderr, "walker plant: Action(%llu) missed its %.3g s deadline; applying zero torque (%d misses)\n",
                     static_cast<unsigned long long>(step_), deadline_, misses_);
        msg::Action zero;
        zero.step = step_;
        zero.u = {0.0};
        actions_[step_] = zero;
      }
      forced_ = true;  // go on without the step's responsibilities if they are missing too
      advance();
    }
  }
  bool done() const override { return done_; }
  int exit_code() const override { return error_.empty() ? 0 : 1; }
  std::string status() const override { return error_.empty() ? "deadline misses: " + std::to_string(misses_) : error_; }

 private:
  const WalkerExperimentConfig& c() const { return run_.config; }
  void begin_seed() {
    seed_ = c().first_seed + seed_index_;
    start_rng_ = seed_stream(seed_, 2);
    results_.emplace_back();
    results_.back().seed = seed_;
    trial_ = 0;
    begin_trial();
  }
  void begin_trial() {
    trial_run_.emplace(c().plant, c().task, sim::random_walker_state(c().task, c().plant.slope, start_rng_));
    book_.emplace(seed_, trial_, static_cast<int>(no_responsibility_.size()), trial_ == 0);
    msg::State s = base_state();
    s.trial_start = true;
    publish(std::move(s));
  }
  msg::State base_state() {
    msg::State s;
    s.run_id = run_.run_id;
    s.step = next_step_;
    s.sim_time = static_cast<double>(next_step_) * c().plant.dt;
    s.seed = static_cast<uint32_t>(seed_);
    s.block = 1;
    s.trial = static_cast<uint32_t>(trial_ + 1);
    s.trial_step = static_cast<uint32_t>(std::lround(trial_run_->time() / c().plant.dt));
    s.sub_environment = sim::name(trial_run_->state().stance);
    const Eigen::Vector4d& x = trial_run_->state().x;
    s.x = {x[0], x[1], x[2], x[3]};
    s.trial_end = trial_run_->done();
    s.run_end = s.trial_end && seed_index_ + 1 == c().seeds && trial_ + 1 == c().trials;
    return s;
  }
  void publish(msg::State&& s) {
    step_ = s.step;
    ++next_step_;
    waiting_ = true;
    wait_started_ = std::chrono::steady_clock::now();
    state_pub_->publish(std::move(s));
  }
  static int top(const msg::Responsibility& r) {
    return static_cast<int>(std::max_element(r.responsibility.begin(), r.responsibility.end()) - r.responsibility.begin());
  }
  void advance() {
    while (!done_ && waiting_) {
      const msg::Responsibility* now[3];  // lambda_c, lambda_r, lambda_f of step k (null: missing)
      for (int l = 0; l < 3; ++l) {
        const auto it = resp_[l].find(step_);
        now[l] = it == resp_[l].end() ? nullptr : &it->second;
        if (!now[l] && !forced_) return;
      }
      const bool last = trial_run_->done();
      auto ait = actions_.find(step_);
      if (!last && ait == actions_.end() && !forced_) return;
      waiting_ = false;
      forced_ = false;
      if (last) {
        forget_through(step_);
        finish_trial();
        continue;
      }
      const double u = ait == actions_.end() ? 0.0 : ait->second.u.at(0);
      // A step whose responsibilities missed the deadline counts as lambda_c = 0.
      const int top_reward = now[1] ? top(*now[1]) : -1, top_forward = now[2] ? top(*now[2]) : -1;
      if (now[0]) book_->before(*trial_run_, as_vector(now[0]->responsibility), top_reward, top_forward);
      else book_->before(*trial_run_, no_responsibility_, top_reward, top_forward);
      forget_through(step_);
      const Eigen::Vector4d x_prev = trial_run_->state().x;
      const double r = trial_run_->apply(u);
      const double u_applied = trial_run_->applied_torque();
      book_->after(*trial_run_, r);
      ++results_.back().control_steps;
      msg::State s = base_state();
      s.x_prev = {x_prev[0], x_prev[1], x_prev[2], x_prev[3]};
      s.u_prev = {u_applied};
      s.r_prev = r;
      const Eigen::Vector4d xd = (trial_run_->state().x - x_prev) / c().plant.dt;
      s.xdot_prev = {xd[0], xd[1], xd[2], xd[3]};
      s.terminal = trial_run_->fallen();  // the walker's trial end by a fall
      if (s.terminal) s.terminal_reason = "fall";
      publish(std::move(s));
    }
  }
  /// Drops the pending messages of steps up to `step` (used, or late for a missed deadline).
  void forget_through(uint64_t step) {
    for (auto& q : resp_) q.erase(q.begin(), q.upper_bound(step));
    actions_.erase(actions_.begin(), actions_.upper_bound(step));
  }
  void finish_trial() {
    WalkerSeedResult& res = results_.back();
    res.trials.push_back(book_->finish(*trial_run_));
    if (trial_ == 0) res.trajectory = std::move(book_->trajectory());
    if (++trial_ < c().trials) {
      begin_trial();
      return;
    }
    if (++seed_index_ < c().seeds) {
      begin_seed();
      return;
    }
    write_results();
    done_ = true;
  }
  void write_results() {
    try {
      pretrain_all(run_);  // every seed at once (a no-op when this process's agent has them)
      for (auto& r : results_) r.modules = walker_modules(run_, r.seed);
      WalkerSummary s = summarize_walker(results_);
      s.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
      s.peak_rss_mb = peak_rss_mb();
      s.deadline_misses = misses_;
      write_walker_outputs(out_dir_, c(), results_, s);
      std::fprintf(stderr, "walker plant: wrote %s (%d trials, %d deadline misses)\n", out_dir_.c_str(), s.trials, misses_);
    } catch (const std::exception& e) {
      error_ = std::string("writing the results failed: ") + e.what();
      std::fprintf(stderr, "walker plant: %s\n", error_.c_str());
    }
  }

  WalkerRun run_;
  std::string out_dir_;
  std::shared_ptr<bridge::Publisher<msg::State>> state_pub_;
  std::shared_ptr<bridge::Subscription<msg::Action>> action_sub_;
  std::shared_ptr<bridge::Subscription<msg::Responsibility>> resp_sub_[3];
  std::map<uint64_t, msg::Action> actions_;
  std::map<uint64_t, msg::Responsibility> resp_[3];
  std::mt19937_64 start_rng_;
  std::optional<WalkerTrial> trial_run_;
  std::optional<WalkerTrialBook> book_;
  std::vector<WalkerSeedResult> results_;
  Eigen::VectorXd no_responsibility_;  // lambda_c of a step whose responsibility never came (zeros)
  int seed_index_ = 0, seed_ = 0, trial_ = 0, misses_ = 0;
  uint64_t step_ = 0, next_step_ = 0;
  bool waiting_ = false, forced_ = false, done_ = false;
  double deadline_ = 5.0;
  int state_readers_ = 4;
  std::chrono::steady_clock::time_point wait_started_, t0_;
  std::string error_;
};

}  // namespace mosaic

using mosaic::WalkerPlant;
MOSAIC_REGISTER_COMPONENT(WalkerPlant, "mosaic::WalkerPlant")
