// Walker plant component: the two-link walker of Section 4 through its trials,
// in lock-step with a learner over DDS or in-process.
//
// Ports (namespace-relative topics, lock-step QoS):
//   publishes  state                  mosaic_msgs/State           every step k; sub_environment is the
//                                                                 stance leg ("left"/"right": ground truth
//                                                                 for analysis, no learner reads it)
//   subscribes action                 mosaic_msgs/Action          u(k)
//              rl/responsibility      mosaic_msgs/Responsibility  lambda_c(k)
//              reward/responsibility  mosaic_msgs/Responsibility  lambda_r(k)
//              forward/responsibility mosaic_msgs/Responsibility  lambda_f(k)
//   publishes  walker_trial           mosaic_msgs/WalkerTrial     at every trial's end (lock-step log QoS)
//              walker_sample          mosaic_msgs/WalkerSample    every control step of a seed's first
//                                                                 trial (lock-step QoS: reliable keep-all)
// Parameters: config, run_id, action_deadline (seconds, default 5),
// deadline_misses_to_fail (default 12), state_readers (learners reading state
// before the start: 4, or 1 for mosaic::WalkerAgent).
//
// It publishes State(k) and waits for Action(k) and the three responsibilities
// of step k; when they miss the deadline it counts and logs the miss and
// publishes State(k) again (lockstep.hpp StepDeadline and Replayable: a step
// lost while a process was away is recovered without changing the numbers);
// after deadline_misses_to_fail misses in a row it ends the run naming the
// inputs it lacks. Every message is checked (run, step window, sizes, finite
// values) and dropped and counted when it does not fit. Initial states come
// from walker_trial_starts (seed stream 2), as in the library runner (with
// --pipelines J, of this pipeline's seed share). The
// walker's record needs the strides, which only the plant sees (the strike
// time and step length inside a control step), so this component keeps each
// trial's book (the library runner's WalkerTrialBook) and publishes the
// finished record with its strides on walker_trial, and the first trial's
// samples on walker_sample; mosaic::WalkerRecorder writes the files.
// The walker has no block schedule: each trial is a block of its own
// (State.block is the 1-based trial, State.trial 1), and with checkpoints (framework/checkpoints.hpp)
// the plant writes, after each due trial, where the run stands: the next
// seed and trial, the step count and the deadline misses (the trial starts
// are the seed's, drawn again from seed stream 2).
//
// When the container fuses this pipeline's four learners in the same process
// (framework/fused_step.hpp), the walker plant drives the fused step, as the
// pendulum's does: it publishes State(k) for readers elsewhere, hands it to
// FusedStep::take and reads u(k), lambda_c(k), and lambda_r(k) and
// lambda_f(k) (for the top reward and forward modules of the trial's book)
// from the step's frame in the same call: the numbers the three
// responsibilities carry on the message path, with no message, queue or
// deadline between them. It runs a trial's steps in one go and posts the
// next trial to its strand with Node::post_yielding, so the container's
// ticks and the recorder's trial rows and samples run in between.
#include <chrono>
#include <cstdio>
#include <map>
#include <optional>

#include "mosaic/task/seed_stream.hpp"
#include "framework/checkpoints.hpp"
#include "framework/component.hpp"
#include "framework/fused_step.hpp"
#include "framework/lockstep.hpp"
#include "walker_run.hpp"
#include "walker_starts.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class WalkerPlant final : public Component, public FusedPlant {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    Parameters p(ctx);
    deadline_ = declare_step_deadline(p);
    // state_readers: how many learners read the state before the run may
    // start (4: reward, forward, rl and arbiter; 1: the whole WalkerAgent).
    state_readers_ = p.integer("state_readers", state_readers_, [](int v) { return v >= 1 ? "" : "must be >= 1"; });
    run_ = load_walker_run(p);
    p.finish();
    trial_pub_ = node.create_publisher<msg::WalkerTrial>(topics::walker_trial, trial_summary_qos());
    sample_pub_ = node.create_publisher<msg::WalkerSample>(topics::walker_sample, lockstep_qos());
    state_pub_ = node.create_publisher<msg::State>(topics::state, lockstep_qos());
    node_ = &node;
    fused_ = ctx.fused;  // set only when this plant drives its learners' fused step
    if (fused_) {
      // The learners answer in the step's frame; the four readers are matched for the graph (and the learners) to see.
      action_sub_ = node.create_matching_subscription<msg::Action>(topics::action, lockstep_qos());
      for (int l = 0; l < 3; ++l) resp_sub_[l] = node.create_matching_subscription<msg::Responsibility>(kLayers[l], lockstep_qos());
    } else {
      subscribe(node);
    }
    require_readers(state_pub_, state_readers_);
    // The recorder (and --observers); walker_sample is volatile, so the recorder must be matched before step 0.
    require_readers(trial_pub_, 1 + run_.params.observers);
    require_readers(sample_pub_, 1);
    require_writers(action_sub_);
    for (auto& s : resp_sub_) require_writers(s);
    // Resuming: where the run stood after the cut, read and checked now (a
    // bad file stops the container before the run starts).
    ckpt_ = ComponentCheckpoints(ctx.name, "walker", run_.params);
    if (const ResumeCut cut = ckpt_.resume_cut(); cut.valid()) {
      resumed_ = ckpt_.read(cut);
      const long long index = resumed_->integer("next_seed_index"), trial = resumed_->integer("next_trial");
      if (index < 0 || index >= c().seeds || trial < 0 || trial >= c().trials)
        resumed_->fail("the next seed index " + std::to_string(index) + " / trial " + std::to_string(trial) +
                       " lies outside this run's " + std::to_string(c().seeds) + " seeds x " + std::to_string(c().trials) +
                       " trials");
      if (resumed_->integer("next_step") < 0 || resumed_->integer("deadline_misses") < 0)
        resumed_->fail("a negative step or deadline-miss count");
    } else {
      ckpt_.clear();
    }
  }
  void start() override {
    if (resumed_) {
      const Checkpoint& ck = *resumed_;
      seed_index_ = static_cast<int>(ck.integer("next_seed_index"));
      next_step_ = static_cast<uint64_t>(ck.integer("next_step"));
      deadline_.set_misses(static_cast<int>(ck.integer("deadline_misses")));
      begin_seed(static_cast<int>(ck.integer("next_trial")));
      resumed_.reset();
    } else {
      seed_index_ = 0;
      begin_seed();
    }
    if (fused_) run_fused_trial();
  }
  void fail(const std::string& why) {
    error_ = why;
    std::fprintf(stderr, "walker plant: %s\n", error_.c_str());
    done_ = true;
  }
  void tick(std::chrono::steady_clock::time_point now) override {
    if (fused_ || done_ || !waiting_) return;  // a fused step has its answers in the same call
    const auto missing = [&] {
      std::string m = !trial_run_->done() && !actions_.count(step_) ? "action" : "";
      for (int l = 0; l < 3; ++l)
        if (!resp_[l].count(step_)) m += (m.empty() ? "" : ", ") + std::string(kLayers[l]);
      return m;
    };
    if (const std::string failed = deadline_.on_tick(now, step_, missing, "walker plant", *state_pub_, *last_state_); !failed.empty())
      fail(failed);
  }
  bool done() const override { return done_; }
  int exit_code() const override { return error_.empty() ? 0 : 1; }
  std::string status() const override {
    if (!error_.empty()) return error_;
    return "deadline misses: " + std::to_string(deadline_.misses()) + (drops_.count() ? ", " + drops_.status() : "");
  }

 private:
  /// The message path: Action(k) and the three responsibilities of step k,
  /// each from its topic, input from another process: checked, then held
  /// until the step is taken.
  void subscribe(bridge::Node& node) {
    action_sub_ = node.create_subscription<msg::Action>(topics::action, lockstep_qos(), [this](const msg::Action& a) {
      // input: this run's, one finite torque, a step being waited for
      const std::string why = action_misfit(a, run_.run_id, 1);
      if (why.empty() && !done_)
        if (const std::string c = answers_.check(a, actions_); !c.empty()) return fail(c);
      if (drops_.admit("action", a.step, step_, why)) actions_[a.step] = a;
      advance();
    });
    const size_t sizes[3] = {static_cast<size_t>(c().arbiter.rl_modules), static_cast<size_t>(c().arbiter.reward_modules),
                             static_cast<size_t>(c().arbiter.forward_modules)};
    for (int l = 0; l < 3; ++l)
      resp_sub_[l] = node.create_subscription<msg::Responsibility>(kLayers[l], lockstep_qos(), [this, l, sizes](const msg::Responsibility& r) {
        if (drops_.admit(kLayers[l], r.step, step_, responsibility_misfit(r, run_.run_id, sizes[l]))) resp_[l][r.step] = r;
        advance();
      });
  }

  const WalkerExperimentConfig& c() const { return run_.config; }
  void begin_seed(int trial = 0) {
    seed_ = c().first_seed + seed_index_;
    starts_ = &walker_run_starts(run_, seed_);  // the library runner's starts (shared with the recorder)
    trial_ = trial;
    begin_trial();
  }
  void begin_trial() {
    trial_run_.emplace(c().plant, c().task, starts_->states[trial_]);
    book_.emplace(seed_, trial_, c().arbiter.rl_modules, trial_ == 0);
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
    s.block = static_cast<uint32_t>(trial_ + 1);  // each trial is a block of its own ...
    s.trial = 1;                                   // ... and the block's one trial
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
    deadline_.begin();  // from the next tick: no clock read per step
    last_state_ = state_pub_->publish_kept(std::move(s));  // published again if step k's inputs miss the deadline
  }
  /// The top module of a responsibility (the first of equal ones), as the library runner's book counts it.
  template <class V>
  static int top(const V& lambda) {
    return static_cast<int>(std::max_element(lambda.begin(), lambda.end()) - lambda.begin());
  }
  void advance() {
    while (!done_ && waiting_) {
      const msg::Responsibility* now[3];  // lambda_c, lambda_r, lambda_f of step k (null: missing)
      for (int l = 0; l < 3; ++l) {
        const auto it = resp_[l].find(step_);
        now[l] = it == resp_[l].end() ? nullptr : &it->second;
        if (!now[l]) return;
      }
      const bool last = trial_run_->done();
      auto ait = actions_.find(step_);
      if (!last && ait == actions_.end()) return;
      waiting_ = false;
      if (last) {
        forget_through(step_);
        finish_trial();
        continue;
      }
      answers_.used(ait->second);
      const double u = ait->second.u.at(0);
      book_->before(*trial_run_, as_vector(now[0]->responsibility), top(now[1]->responsibility), top(now[2]->responsibility));
      forget_through(step_);
      apply(u);
    }
  }
  /// The fused path (the plant drives its learners' step): the rest of a
  /// trial from the State just published, each step's answers in the frame
  /// of the same call (lambda_c(k) from the arbiter, lambda_r(k) and
  /// lambda_f(k) from the reward and forward stages: the numbers their
  /// Responsibility messages carry); then the next trial's first State, whose
  /// steps are posted to this strand behind the lane's other work
  /// (Node::post_yielding).
  void run_fused_trial() {
    while (!done_) {
      const StepFrame* f = fused_->take(*last_state_);
      const bool last = trial_run_->done();
      if (!f || (!last && !f->u))  // a frame with lambda_c has lambda_r and lambda_f too (the arbiter read them)
        return fail("step " + std::to_string(step_) + ": the fused learners did not answer the walker plant's State");
      waiting_ = false;
      if (last) {
        finish_trial();
        if (!done_) node_->post_yielding([this] { run_fused_trial(); });  // the lane's other strands first
        return;
      }
      book_->before(*trial_run_, *f->lambda_c, top(*f->reward.lambda), top(*f->forward->lambda));
      apply((*f->u)[0]);
    }
  }
  /// u(k) applied: the walker steps to x(k+1) (its book takes the step) and
  /// State(k+1) is published.
  void apply(double u) {
    const Eigen::Vector4d x_prev = trial_run_->state().x;
    const double r = trial_run_->apply(u);
    const double u_applied = trial_run_->applied_torque();
    book_->after(*trial_run_, r);
    ++control_steps_;
    if (trial_ == 0) publish_sample(book_->trajectory().back());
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
  /// Drops the pending messages of steps up to `step` (used, or late for a missed deadline).
  void forget_through(uint64_t step) {
    for (auto& q : resp_) q.erase(q.begin(), q.upper_bound(step));
    actions_.erase(actions_.begin(), actions_.upper_bound(step));
  }
  void publish_sample(const WalkerSample& w) {
    msg::WalkerSample m;
    m.run_id = run_.run_id;
    m.seed = static_cast<uint32_t>(seed_);
    m.trial = static_cast<uint32_t>(trial_);
    m.sample_index = static_cast<uint32_t>(book_->trajectory().size() - 1);
    m.trial_time = w.time;
    m.x = {w.x[0], w.x[1], w.x[2], w.x[3]};
    m.stance = sim::name(w.stance);
    m.u = w.u;
    m.heel_strike = w.heel_strike;
    m.lambda_c = as_std(w.lambda_c);
    m.top_reward = w.top_reward;
    m.top_forward = w.top_forward;
    sample_pub_->publish(std::move(m));
  }
  static std::vector<double> as_std(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
  void finish_trial() {
    const WalkerTrialRecord rec = book_->finish(*trial_run_);
    msg::WalkerTrial t;
    t.run_id = run_.run_id;
    t.step = step_;
    t.sim_time = static_cast<double>(step_) * c().plant.dt;
    t.seed = static_cast<uint32_t>(rec.seed);
    t.trial = static_cast<uint32_t>(rec.trial);
    t.steps = static_cast<uint32_t>(rec.steps);
    t.seconds = rec.seconds;
    t.fell = rec.fell;
    t.stride_mean = rec.stride_mean;
    t.stride_cv = rec.stride_cv;
    t.strides_after_first_second = static_cast<uint32_t>(rec.strides_after_first_second);
    t.cumulative_reward = rec.cumulative_reward;
    t.sum_lambda_c = rec.sum_lambda_c;
    t.sum_lambda_c_left_swing = rec.sum_lambda_c_left_swing;
    t.sum_lambda_c_right_swing = rec.sum_lambda_c_right_swing;
    t.top_switches = static_cast<uint32_t>(rec.top_switches);
    t.top_switches_near_contact = static_cast<uint32_t>(rec.top_switches_near_contact);
    for (const auto& st : trial_run_->strides()) {
      t.stride_time.push_back(st.time);
      t.stride_length.push_back(st.length);
      t.stride_landed.push_back(sim::name(st.landed));
    }
    t.control_steps = static_cast<uint32_t>(control_steps_);
    t.trajectory_samples = static_cast<uint32_t>(book_->trajectory().size());
    t.deadline_misses = static_cast<uint32_t>(deadline_.misses());
    trial_pub_->publish(std::move(t));
    control_steps_ = 0;
    const bool seed_ends = trial_ + 1 == c().trials;
    if (!(seed_ends && seed_index_ + 1 == c().seeds) && ckpt_.due(trial_ + 1, seed_ends)) {
      // Before the next trial's first State: the state a resume continues from.
      Checkpoint ck;
      ck.put_integer("next_seed_index", seed_ends ? seed_index_ + 1 : seed_index_);
      ck.put_integer("next_trial", seed_ends ? 0 : trial_ + 1);
      ck.put_integer("next_step", static_cast<long long>(next_step_));
      ck.put_integer("deadline_misses", deadline_.misses());
      ckpt_.write(std::move(ck), {seed_, trial_ + 1});
    }
    if (++trial_ < c().trials) {
      begin_trial();
      return;
    }
    if (++seed_index_ < c().seeds) {
      begin_seed();
      return;
    }
    done_ = true;
  }

  static constexpr const char* kLayers[3] = {topics::rl_responsibility, topics::reward_responsibility, topics::forward_responsibility};
  WalkerRun run_;
  ComponentCheckpoints ckpt_;
  std::optional<Checkpoint> resumed_;
  std::shared_ptr<bridge::Publisher<msg::State>> state_pub_;
  std::shared_ptr<bridge::Publisher<msg::WalkerTrial>> trial_pub_;
  std::shared_ptr<bridge::Publisher<msg::WalkerSample>> sample_pub_;
  std::shared_ptr<bridge::Subscription<msg::Action>> action_sub_;
  std::shared_ptr<bridge::Subscription<msg::Responsibility>> resp_sub_[3];
  bridge::Node* node_ = nullptr;
  std::shared_ptr<FusedStep> fused_;  // null: the learners answer on messages
  std::map<uint64_t, msg::Action> actions_;
  std::map<uint64_t, msg::Responsibility> resp_[3];
  const WalkerStarts* starts_ = nullptr;  // this seed's (walker_run_starts: alive for the process)
  std::optional<WalkerTrial> trial_run_;
  std::optional<WalkerTrialBook> book_;
  int seed_index_ = 0, seed_ = 0, trial_ = 0;
  long long control_steps_ = 0;  // applied in the current trial
  uint64_t step_ = 0, next_step_ = 0;
  bool waiting_ = false, done_ = false;
  StepDeadline deadline_;
  std::shared_ptr<const msg::State> last_state_;
  DropCounter drops_{"walker plant"};
  AnswerCheck answers_;
  std::string error_;
  int state_readers_ = 4;
};

}  // namespace mosaic

using mosaic::WalkerPlant;
MOSAIC_REGISTER_COMPONENT(WalkerPlant, "mosaic::WalkerPlant")
