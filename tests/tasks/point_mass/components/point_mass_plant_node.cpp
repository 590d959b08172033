// Plant component of the point mass: the plant side of the lock-step
// protocol (README "Adding your own plant"), which python_plant.py speaks too.
//
// Ports (namespace-relative topics, lock-step QoS):
//   publishes  state              mosaic_msgs/State           every step k
//   subscribes action             mosaic_msgs/Action          u(k)
//              rl/responsibility  mosaic_msgs/Responsibility  lambda_c(k) (for the trial's means)
// Parameters: config, run_id, action_deadline (seconds, default 5),
// deadline_misses_to_fail (default 12), state_readers (learners that read
// state before the run may start, default 4).
//
// It publishes State(k) and waits for Action(k) and the RL responsibility of
// step k; a trial's last state wants no action, only its responsibility (the
// final TD error). When they miss the deadline it counts and logs the miss and
// publishes State(k) again (lockstep.hpp StepDeadline, Replayable); after
// deadline_misses_to_fail misses in a row it ends the run naming what it
// lacks. Messages that do not fit the run are dropped and counted. At the end it writes --out/trials.csv
// (the library runner's file) and summary.json (trials, control steps,
// deadline misses), each beside its name and renamed into place.
#include <chrono>
#include <cstdio>
#include <map>

#include "framework/component.hpp"
#include "framework/lockstep.hpp"
#include "mosaic/msg/all.hpp"
#include "mosaic/task/experiment_io.hpp"
#include "point_mass.hpp"
#include "point_mass_run.hpp"

namespace mosaic {

class PointMassPlant final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    Parameters p(ctx);
    deadline_ = declare_step_deadline(p);
    state_readers_ = p.integer("state_readers", state_readers_, [](int v) { return v >= 1 ? "" : "must be >= 1"; });
    run_ = load_point_mass_run(p);
    p.finish();
    out_dir_ = run_.out_dir;
    if (out_dir_.empty()) throw std::runtime_error(ctx.source + ": point-mass plant: the run needs --out (it writes trials.csv)");
    steps_per_trial_ = c().steps_per_trial();
    state_pub_ = node.create_publisher<msg::State>(topics::state, lockstep_qos());
    action_sub_ = node.create_subscription<msg::Action>(topics::action, lockstep_qos(), [this](const msg::Action& a) {
      const std::string why = action_misfit(a, run_.run_id, 1);
      if (why.empty() && !done_)
        if (const std::string c = answers_.check(a, actions_); !c.empty()) return fail(c);
      if (drops_.admit("action", a.step, step_, why)) actions_[a.step] = a;
      advance();
    });
    resp_sub_ = node.create_subscription<msg::Responsibility>(
        topics::rl_responsibility, lockstep_qos(), [this](const msg::Responsibility& r) {
          if (drops_.admit("rl/responsibility", r.step, step_, responsibility_misfit(r, run_.run_id, rec_.mean_lambda_c.size())))
            rl_[r.step] = r;
          advance();
        });
    require_readers(state_pub_, state_readers_);
    require_writers(action_sub_);
    require_writers(resp_sub_);
  }
  void start() override {
    seed_ = c().first_seed;
    n_ = 0;
    begin_trial();
  }
  void fail(const std::string& why) {
    error_ = why;
    std::fprintf(stderr, "point-mass plant: %s\n", error_.c_str());
    done_ = true;
  }
  void tick(std::chrono::steady_clock::time_point now) override {
    if (done_ || !waiting_) return;
    const auto missing = [&] {
      std::string m = waiting_action_ && !actions_.count(step_) ? "action" : "";
      if (!rl_.count(step_)) m += m.empty() ? "rl/responsibility" : " and rl/responsibility";
      return m;
    };
    if (const std::string failed = deadline_.on_tick(now, step_, missing, "point-mass plant", *state_pub_, *last_state_); !failed.empty())
      fail(failed);
  }
  bool done() const override { return done_; }
  int exit_code() const override { return error_.empty() ? 0 : 1; }
  std::string status() const override {
    if (!error_.empty()) return error_;
    return "deadline misses: " + std::to_string(deadline_.misses()) + (drops_.count() ? ", " + drops_.status() : "");
  }

 private:
  const point_mass::Config& c() const { return run_.config; }
  int block() const { return n_ / c().trials_per_block + 1; }
  int trial() const { return n_ % c().trials_per_block + 1; }

  void begin_trial() {
    env_ = point_mass::sub_environment_of_block(block());
    x_ = point_mass::initial_state(c(), seed_, n_);
    rec_ = point_mass::TrialRecord{seed_, block(), trial(), env_, 0, 0.0, std::vector<double>(c().rl.modules, 0.0)};
    msg::State s = base_state();
    s.trial_start = true;
    s.x = {x_[0], x_[1]};
    publish(std::move(s), true);
  }
  msg::State base_state() const {
    msg::State s;
    s.run_id = run_.run_id;
    s.step = next_step_;
    s.sim_time = static_cast<double>(next_step_) * c().dt;
    s.seed = static_cast<uint32_t>(seed_);
    s.block = static_cast<uint32_t>(block());
    s.trial = static_cast<uint32_t>(trial());
    s.trial_step = static_cast<uint32_t>(rec_.steps);
    s.sub_environment = point_mass::sub_environment_name(env_);
    return s;
  }
  void publish(msg::State&& s, bool wants_action) {
    step_ = s.step;
    ++next_step_;
    waiting_ = true;
    waiting_action_ = wants_action;
    deadline_.begin();  // from the next tick: no clock read per step
    last_state_ = state_pub_->publish_kept(std::move(s));  // published again if step k's inputs miss the deadline
  }
  bool is_last_trial() const { return seed_ + 1 == c().first_seed + c().seeds && n_ + 1 == c().trials(); }

  /// Acts when the inputs of the current step are there (or the deadline passed).
  void advance() {
    while (!done_) {
      auto rit = rl_.find(step_);
      if (waiting_action_) {
        auto ait = actions_.find(step_);
        if (ait == actions_.end() || rit == rl_.end()) return;
        waiting_ = false;
        answers_.used(ait->second);
        const double u = point_mass::clip_force(c(), ait->second.u.at(0));
        for (size_t k = 0; k < rec_.mean_lambda_c.size(); ++k) rec_.mean_lambda_c[k] += rit->second.responsibility[k];
        actions_.erase(actions_.begin(), actions_.upper_bound(step_));
        rl_.erase(rl_.begin(), rl_.upper_bound(step_));
        const double r = point_mass::reward(c(), env_, x_, u);
        rec_.cumulative_reward += r * c().dt;
        const Eigen::Vector2d next = point_mass::step(c(), x_, u, c().frictions[point_mass::friction_of(env_)]);
        ++rec_.steps;
        ++control_steps_;
        const bool end = rec_.steps == steps_per_trial_;
        msg::State s = base_state();
        s.x = {next[0], next[1]};
        s.x_prev = {x_[0], x_[1]};
        s.u_prev = {u};
        s.r_prev = r;
        s.xdot_prev = {(next[0] - x_[0]) / c().dt, (next[1] - x_[1]) / c().dt};
        s.trial_end = end;
        s.terminal = false;  // no terminal states
        s.run_end = end && is_last_trial();
        x_ = next;
        publish(std::move(s), !end);
        if (!end) return;
        continue;  // wait for the RL responsibility of the final transition
      }
      // The trial's last state: no action, but its TD error is learned from.
      if (rit == rl_.end()) return;
      waiting_ = false;
      rl_.erase(rl_.begin(), rl_.upper_bound(step_));
      finish_trial();
    }
  }
  void finish_trial() {
    for (double& l : rec_.mean_lambda_c) l /= rec_.steps;
    trials_.push_back(std::move(rec_));
    if (is_last_trial()) {
      write_results();
      done_ = true;
      return;
    }
    if (++n_ == c().trials()) {
      n_ = 0;
      ++seed_;
    }
    begin_trial();
  }
  void write_results() {
    try {
      point_mass::write_trials(out_dir_, c(), trials_);
      AtomicFile s(std::filesystem::path(out_dir_) / "summary.json");
      s.out() << "{\"trials\": " << trials_.size() << ", \"control_steps\": " << control_steps_
              << ", \"deadline_misses\": " << deadline_.misses() << "}\n";
      s.commit();
      std::fprintf(stderr, "point-mass plant: wrote %s (%zu trials, %d deadline misses)\n", out_dir_.c_str(), trials_.size(), deadline_.misses());
    } catch (const std::exception& e) {
      error_ = std::string("writing the results failed: ") + e.what();
      std::fprintf(stderr, "point-mass plant: %s\n", error_.c_str());
    }
  }

  PointMassRun run_;
  std::string out_dir_;
  std::shared_ptr<bridge::Publisher<msg::State>> state_pub_;
  std::shared_ptr<bridge::Subscription<msg::Action>> action_sub_;
  std::shared_ptr<bridge::Subscription<msg::Responsibility>> resp_sub_;
  std::map<uint64_t, msg::Action> actions_;
  std::map<uint64_t, msg::Responsibility> rl_;
  Eigen::Vector2d x_;
  point_mass::TrialRecord rec_;
  std::vector<point_mass::TrialRecord> trials_;
  int seed_ = 0, n_ = 0, env_ = 0, steps_per_trial_ = 80, state_readers_ = 4;
  long long control_steps_ = 0;
  uint64_t step_ = 0, next_step_ = 0;
  bool waiting_ = false, waiting_action_ = false, done_ = false;
  StepDeadline deadline_;
  std::shared_ptr<const msg::State> last_state_;
  DropCounter drops_{"point-mass plant"};
  AnswerCheck answers_;
  std::string error_;
};

}  // namespace mosaic

using mosaic::PointMassPlant;
MOSAIC_REGISTER_COMPONENT(PointMassPlant, "mosaic::PointMassPlant")
