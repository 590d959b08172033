// Plant component: the pendulum of Section 3 driven through the block schedule.
//
// Ports (namespace-relative topics, lock-step QoS):
//   publishes  state          mosaic_msgs/State         every step k
//              trial_summary  mosaic_msgs/TrialSummary  at every trial's end
//   subscribes action             mosaic_msgs/Action          u(k)
//              rl/responsibility  mosaic_msgs/Responsibility  lambda_c(k), delta(k) (for the trial's means)
// Parameters: config (experiment YAML), run_id, action_deadline (seconds, default 5),
// deadline_misses_to_fail (default 12), state_readers (learners reading state
// before the start: 4, or 1 for mosaic::PendulumAgent).
//
// It publishes State(k) and waits for Action(k) and the RL responsibility of
// step k. When they miss the deadline it counts and logs the miss and
// publishes State(k) again (lockstep.hpp StepDeadline: the learners answer
// with what they published for k, so a step lost while a process was away is
// recovered and the run's numbers do not change); after deadline_misses_to_fail
// misses in a row it ends the run naming the inputs it lacks. It draws initial
// states and noise from seed stream 3, as the library runner does, so the
// numbers are the same.
//
// When the container fuses this pipeline's four learners in the same process
// (framework/fused_step.hpp), the plant drives the fused step: it publishes
// State(k) for readers elsewhere, hands it to FusedStep::take and reads u(k),
// lambda_c(k) and delta(k) from the step's frame in the same call (no
// message, queue or deadline between them: nothing can be lost). It runs a
// trial's steps in one go and posts the next trial to its strand with
// Node::post_yielding, so the container's ticks and the other components of
// the lane (the recorder's trial summaries) run in between.
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include "framework/checkpoints.hpp"
#include "framework/component.hpp"
#include "framework/fused_step.hpp"
#include "pendulum_run.hpp"
#include "pendulum_experiment.hpp"
#include "mosaic/msg/all.hpp"
#include "pendulum.hpp"

namespace mosaic {

class PendulumPlant final : public Component, public FusedPlant {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    Parameters p(ctx);
    deadline_ = declare_step_deadline(p);
    // state_readers: how many learners read the state before the run may
    // start (4: reward, forward, rl and arbiter; 1: a whole agent).
    state_readers_ = p.integer("state_readers", state_readers_, [](int v) { return v >= 1 ? "" : "must be >= 1"; });
    run_ = load_pendulum_run(p);
    p.finish();
    rl_modules_ = reported_rl_modules(run_);
    plant_.emplace(run_.config.plant);
    steps_per_trial_ = static_cast<int>(std::lround(run_.config.task.trial_seconds / run_.config.plant.dt));
    state_pub_ = node.create_publisher<msg::State>(topics::state, lockstep_qos());
    state_out_ = Replayable<msg::State>(state_pub_);
    // The step's chain starts here: its inputs come through the queue (two a step), the learners' in place.
    node.set_in_place_delivery(false);
    summary_pub_ = node.create_publisher<msg::TrialSummary>(topics::trial_summary, trial_summary_qos());
    node_ = &node;
    fused_ = ctx.fused;  // set only when this plant drives its learners' fused step
    if (fused_) {
      // The learners answer in the step's frame; the two readers are matched for the graph (and the arbiter) to see.
      action_sub_ = node.create_matching_subscription<msg::Action>(topics::action, lockstep_qos());
      resp_sub_ = node.create_matching_subscription<msg::Responsibility>(topics::rl_responsibility, lockstep_qos());
    } else {
      subscribe(node);
    }
    require_readers(state_pub_, state_readers_);
    require_readers(summary_pub_, 1 + run_.params.observers);  // the recorder and --observers
    require_writers(action_sub_);
    require_writers(resp_sub_);
    // Resuming: where the schedule stood after the cut, read and checked now
    // (a bad file stops the container before the run starts).
    ckpt_ = ComponentCheckpoints(ctx.name, "pendulum", run_.params);
    if (const ResumeCut cut = ckpt_.resume_cut(); cut.valid()) {
      resumed_ = ckpt_.read(cut);
      const long long index = resumed_->integer("next_seed_index"), block = resumed_->integer("next_block");
      if (index < 0 || index >= run_.config.seeds || block < 1 || block > run_.schedule.blocks())
        resumed_->fail("the next seed index " + std::to_string(index) + " / block " + std::to_string(block) +
                       " lies outside this run's " + std::to_string(run_.config.seeds) + " seeds x " +
                       std::to_string(run_.schedule.blocks()) + " blocks");
      resumed_->rng("rng");
    } else {
      ckpt_.clear();
    }
  }
  void start() override {
    if (resumed_) {
      // The cut's next block: the plant's random stream, step count and deadline misses as they were.
      const Checkpoint& c = *resumed_;
      seed_index_ = static_cast<int>(c.integer("next_seed_index"));
      seed_ = run_.config.first_seed + seed_index_;
      block_ = static_cast<int>(c.integer("next_block"));
      trial_ = 1;
      rng_ = block_ == 1 ? seed_stream(seed_, 3) : c.rng("rng");
      next_step_ = static_cast<uint64_t>(c.integer("next_step"));
      deadline_.set_misses(static_cast<int>(c.integer("deadline_misses")));
      resumed_.reset();
      begin_trial();
    } else {
      seed_index_ = 0;
      begin_seed();
    }
    if (fused_) run_fused_trial();
  }
  void tick(std::chrono::steady_clock::time_point now) override {
    if (fused_ || done_ || !waiting_) return;  // a fused step has its answers in the same call
    const auto missing = [&] {
      std::string m = waiting_action_ && !actions_.find(step_) ? "action" : "";
      if (!rl_.find(step_)) m += m.empty() ? "rl/responsibility" : " and rl/responsibility";
      return m;
    };
    if (const std::string failed = deadline_.on_tick(now, step_, missing, "plant", *state_pub_, *state_out_.last()); !failed.empty())
      fail(failed);
  }
  bool done() const override { return done_; }
  int exit_code() const override { return error_.empty() ? 0 : 1; }
  std::string status() const override {
    if (!error_.empty()) return error_;
    return "deadline misses: " + std::to_string(deadline_.misses()) + (drops_.count() ? ", " + drops_.status() : "");
  }

 private:
  /// The message path: Action(k) and the RL responsibility of step k, each
  /// from its topic, input from another process: checked, then held by
  /// sharing the published samples (StepInbox), not copied.
  void subscribe(bridge::Node& node) {
    using Owner = std::shared_ptr<const void>;
    action_sub_ = node.create_shared_subscription<msg::Action>(topics::action, lockstep_qos(), [this](const msg::Action& a, const Owner& owner) {
      // input: this run's, one finite torque, a step being waited for
      const std::string why = action_misfit(a, run_.run_id, 1);
      if (why.empty() && !done_)
        if (const std::string c = answers_.check(a, actions_.find(a.step)); !c.empty()) return fail(c);
      if (accept("action", a.step, why)) actions_.put(a.step, a, owner);
      advance();
    });
    resp_sub_ = node.create_shared_subscription<msg::Responsibility>(
        topics::rl_responsibility, lockstep_qos(), [this](const msg::Responsibility& r, const Owner& owner) {
          std::string why = responsibility_misfit(r, run_.run_id, rl_modules_);
          if (why.empty() && !(has_size(r.error, rl_modules_, true) && all_finite(r.error))) {
            why = size_or_why(r.error, rl_modules_, "error", true);
            if (why.empty()) why = finite_or_why(r.error, "error");
          }
          if (accept("rl/responsibility", r.step, why)) rl_.put(r.step, r, owner);
          advance();
        });
  }
  void fail(const std::string& why) {
    error_ = why;
    std::fprintf(stderr, "plant: %s\n", error_.c_str());
    done_ = true;
  }
  /// Held when it fits and its step is the one waited for or within the window after it.
  bool accept(const char* topic, uint64_t step, const std::string& why) { return drops_.admit(topic, step, step_, why); }

  void begin_seed() {
    seed_ = run_.config.first_seed + seed_index_;
    rng_ = seed_stream(seed_, 3);
    block_ = 1;
    trial_ = 1;
    begin_trial();
  }
  void begin_trial() {
    x_ = random_initial_state(run_.config.task, rng_);
    env_ = run_.schedule.at(block_);
    env_name_ = sim::name(env_);
    cumulative_ = 0.0;
    trial_steps_ = 0;
    over_rotated_ = false;
    lambda_sum_.clear();
    td2_sum_.clear();
    actions_count_ = transitions_ = 0;
    msg::State& s = base_state();
    s.trial_start = true;
    assign(s.x, x_);
    publish(true);
  }
  /// The next State, in a pooled sample (Replayable::next: no allocation per step).
  msg::State& base_state() {
    msg::State& s = state_out_.next();
    assign_if_changed(s.run_id, run_.run_id);  // kept by the pooled sample (empty_for_next)
    s.step = next_step_;
    s.sim_time = static_cast<double>(next_step_) * run_.config.plant.dt;
    s.seed = static_cast<uint32_t>(seed_);
    s.block = static_cast<uint32_t>(block_);
    s.trial = static_cast<uint32_t>(trial_);
    s.trial_step = static_cast<uint32_t>(trial_steps_);
    assign_if_changed(s.sub_environment, env_name_);  // kept by the pooled sample (empty_for_next below)
    return s;
  }
  /// Publishes the State base_state() returned.
  void publish(bool wants_action) {
    step_ = state_out_.last()->step;
    ++next_step_;
    waiting_ = true;
    waiting_action_ = wants_action;
    deadline_.begin();  // from the next tick: no clock read per step
    state_out_.publish_next();  // kept: published again if step k's inputs miss the deadline
  }
  /// The trial's sums for its means: lambda_c(k) on a state that wanted an
  /// action, delta(k)^2 (Eq 20) on a transition.
  void accumulate(const Eigen::Ref<const Eigen::VectorXd>& lambda_c, const Eigen::Ref<const Eigen::VectorXd>& td, bool action_step,
                  bool transition) {
    if (lambda_sum_.empty()) {
      lambda_sum_.assign(static_cast<size_t>(lambda_c.size()), 0.0);
      td2_sum_.assign(static_cast<size_t>(lambda_c.size()), 0.0);
    }
    if (action_step) {
      for (Eigen::Index k = 0; k < lambda_c.size(); ++k) lambda_sum_[static_cast<size_t>(k)] += lambda_c[k];
      ++actions_count_;
    }
    if (transition) {
      for (Eigen::Index k = 0; k < td.size(); ++k) td2_sum_[static_cast<size_t>(k)] += td[k] * td[k];
      ++transitions_;
    }
  }
  /// The message path: acts when the inputs of the current step are there
  /// (the deadline's resend covers the rest, tick).
  void advance() {
    while (!done_) {
      const msg::Responsibility* rit = rl_.find(step_);
      if (waiting_action_) {
        const msg::Action* ait = actions_.find(step_);
        if (!ait || !rit) return;
        answers_.used(*ait);
        const double u = ait->u.at(0);
        accumulate(as_vector(rit->responsibility), as_vector(rit->error), true, trial_steps_ > 0);
        actions_.drop_through(step_);
        rl_.drop_through(step_);
        if (!act(u)) return;
        continue;  // wait for the RL responsibility of the final transition
      }
      // The trial's last state: no action, but its TD error counts.
      if (!rit) return;
      accumulate(as_vector(rit->responsibility), as_vector(rit->error), false, true);
      rl_.drop_through(step_);
      waiting_ = false;
      finish_trial();
    }
  }
  /// The fused path (the plant drives its learners' step): the rest of a
  /// trial from the State just published, each step's answers in the frame
  /// of the same call; then the next trial's first State, whose steps are
  /// posted to this strand behind the lane's other work (the recorder's
  /// summaries, the ticks: Node::post_yielding), which runs between trials.
  void run_fused_trial() {
    static const Eigen::VectorXd kNone;  // no TD errors at a trial's first state
    while (!done_) {
      const StepFrame* f = fused_->take(*state_out_.last());
      if (!f || (waiting_action_ && !f->u))
        return fail("step " + std::to_string(step_) + ": the fused learners did not answer the plant's State");
      const Eigen::VectorXd& td = f->rl.td_errors ? *f->rl.td_errors : kNone;
      if (waiting_action_) {
        accumulate(*f->lambda_c, td, true, trial_steps_ > 0);
        act((*f->u)[0]);
        continue;
      }
      accumulate(*f->lambda_c, td, false, true);
      waiting_ = false;
      finish_trial();
      if (!done_) node_->post_yielding([this] { run_fused_trial(); });  // the lane's other strands first
      return;
    }
  }
  /// u(k), clipped, applied: the pendulum steps to x(k+1) (Section 3) and
  /// State(k+1) is published. True when that state is the trial's last (it
  /// wants no action; its TD error is still to come); false when it wants
  /// an action, or the state was not finite (the run has failed).
  bool act(double u) {
    const double T = plant_->clip(u);
    waiting_ = false;
    const double r = sim::pendulum_reward(run_.config.task, env_, x_, T);
    cumulative_ += r * run_.config.plant.dt;
    const Eigen::Vector2d next = plant_->step(x_, T, sim::windy(env_), rng_);
    if (!next.allFinite()) {
      fail("seed " + std::to_string(seed_) + ", block " + std::to_string(block_) + ", trial " + std::to_string(trial_) +
           ", step " + std::to_string(trial_steps_ + 1) + ": the pendulum state is not finite");
      return false;
    }
    ++trial_steps_;
    over_rotated_ = std::abs(next[1]) > run_.config.task.over_rotation_speed;
    const bool end = over_rotated_ || trial_steps_ == steps_per_trial_;
    msg::State& s = base_state();
    // The sequences come empty in the pooled sample (empty_for_next), with their
    // capacity: push_back stores in place (vector::assign is an out-of-line call).
    s.x.push_back(next[0]);
    s.x.push_back(next[1]);
    s.x_prev.push_back(x_[0]);
    s.x_prev.push_back(x_[1]);
    s.u_prev.push_back(T);
    s.r_prev = r;
    euler_derivative(space_, next, x_, run_.config.plant.dt, xdot_);
    assign(s.xdot_prev, xdot_);
    s.trial_end = end;
    s.terminal = over_rotated_;
    if (over_rotated_) s.terminal_reason = "over_rotation";
    s.run_end = end && is_last_trial();
    x_ = next;
    publish(!end);
    return end;
  }
  bool is_last_trial() const {
    return seed_index_ + 1 == run_.config.seeds && block_ == run_.schedule.blocks() && trial_ == run_.schedule.trials_per_block;
  }
  void finish_trial() {
    msg::TrialSummary t;
    t.run_id = run_.run_id;
    t.step = step_;
    t.sim_time = static_cast<double>(step_) * run_.config.plant.dt;
    t.seed = static_cast<uint32_t>(seed_);
    t.block = static_cast<uint32_t>(block_);
    t.trial = static_cast<uint32_t>(trial_);
    t.sub_environment = sim::name(env_);
    t.cumulative_reward = cumulative_ - (over_rotated_ ? run_.config.task.over_rotation_penalty : 0.0);
    t.over_rotated = over_rotated_;
    t.steps = static_cast<uint32_t>(trial_steps_);
    for (size_t k = 0; k < lambda_sum_.size(); ++k) {
      t.mean_lambda_c.push_back(lambda_sum_[k] / actions_count_);
      t.mean_td2.push_back(td2_sum_[k] / transitions_);
    }
    t.deadline_misses = static_cast<uint32_t>(deadline_.misses());
    summary_pub_->publish(t);
    if (is_last_trial()) {
      done_ = true;
      return;
    }
    if (++trial_ > run_.schedule.trials_per_block) {
      trial_ = 1;
      const ResumeCut ended{seed_, block_};
      const bool seed_ends = block_ == run_.schedule.blocks();
      if (ckpt_.due(ended.block, seed_ends)) {
        // Before the next block's first draw: the state a resume continues from.
        Checkpoint c;
        c.put_integer("next_seed_index", seed_ends ? seed_index_ + 1 : seed_index_);
        c.put_integer("next_block", seed_ends ? 1 : block_ + 1);
        c.put_rng("rng", rng_);
        c.put_integer("next_step", static_cast<long long>(next_step_));
        c.put_integer("deadline_misses", deadline_.misses());
        ckpt_.write(std::move(c), ended);
      }
      if (++block_ > run_.schedule.blocks()) {
        ++seed_index_;
        begin_seed();
        return;
      }
    }
    begin_trial();
  }

  PendulumRun run_;
  ComponentCheckpoints ckpt_;
  std::optional<Checkpoint> resumed_;
  std::optional<sim::Pendulum> plant_;
  bridge::Node* node_ = nullptr;
  std::shared_ptr<FusedStep> fused_;  // null: the learners answer on messages
  std::shared_ptr<bridge::Publisher<msg::State>> state_pub_;
  std::shared_ptr<bridge::Publisher<msg::TrialSummary>> summary_pub_;
  std::shared_ptr<bridge::Subscription<msg::Action>> action_sub_;
  std::shared_ptr<bridge::Subscription<msg::Responsibility>> resp_sub_;
  Replayable<msg::State> state_out_;
  StepInbox<msg::Action> actions_;
  StepInbox<msg::Responsibility> rl_;
  std::mt19937_64 rng_;
  Eigen::Vector2d x_;
  Eigen::VectorXd xdot_;
  const StateSpace space_ = pendulum_state_space();
  sim::SubEnvironment env_ = sim::SubEnvironment::purple;
  std::string env_name_ = sim::name(env_);  // State's sub_environment, set once a trial
  int seed_index_ = 0, seed_ = 0, block_ = 1, trial_ = 1, trial_steps_ = 0, steps_per_trial_ = 200;
  uint64_t step_ = 0, next_step_ = 0;
  size_t rl_modules_ = 0;
  DropCounter drops_{"plant"};
  AnswerCheck answers_;
  bool waiting_ = false, waiting_action_ = false, over_rotated_ = false, done_ = false;
  StepDeadline deadline_;
  double cumulative_ = 0.0;
  int state_readers_ = 4;
  std::vector<double> lambda_sum_, td2_sum_;
  int actions_count_ = 0, transitions_ = 0;
  std::string error_;
};

}  // namespace mosaic

using mosaic::PendulumPlant;
MOSAIC_REGISTER_COMPONENT(PendulumPlant, "mosaic::PendulumPlant")
