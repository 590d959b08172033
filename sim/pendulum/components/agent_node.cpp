// Agent component: a whole learner of the library (MOSAIC-MR, flat RL or
// MMRL, sim/pendulum/pendulum_agents.hpp) behind the plant's topics, so
// the baselines of Section 3.3 run as components too. MOSAIC-MR as separate
// reward, forward, rl and arbiter components is the shipped launch files'
// way; this one is for the baselines and for comparing the two.
//
// Ports (lock-step QoS):
//   subscribes state              mosaic_msgs/State            x(k) and the transition k-1 -> k
//   publishes  action             mosaic_msgs/Action           u(k) (not on a trial's last state)
//              rl/responsibility  mosaic_msgs/Responsibility   lambda_c and delta per RL module (layer rl)
// Parameters: config, run_id, algorithm, tau (or the container's --algorithm, --tau).
// The agent of seed s draws from seed stream 2, as the library runner's does,
// and learns the over-rotation terminal exactly where it does, so the
// numbers are the same.
#include "pendulum_agents.hpp"
#include "pendulum_results.hpp"
#include "framework/checkpoints.hpp"
#include "framework/journal.hpp"
#include "framework/component.hpp"
#include "framework/lockstep.hpp"
#include "pendulum_run.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class AgentNode final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    Parameters p(ctx);
    run_ = load_pendulum_run(p);
    p.finish();
    pretrain_all(run_);  // before the run starts: no deadline covers it
    action_pub_ = Replayable<msg::Action>(node.create_publisher<msg::Action>(topics::action, lockstep_qos()));
    resp_pub_ = Replayable<msg::Responsibility>(node.create_publisher<msg::Responsibility>(topics::rl_responsibility, lockstep_qos()));
    sub_ = node.create_subscription<msg::State>(topics::state, lockstep_qos(), [this](const msg::State& s) { on_state(s); });
    state_tag_ = journal_.topic<msg::State>([this](const msg::State& s, const InputJournal::Owner&) { on_state(s); });
    terminal_ = over_rotation_terminal(run_.config.task, run_.config.plant.dt);
    require_readers(action_pub_.publisher(), 1);
    require_readers(resp_pub_.publisher(), 1);
    require_writers(sub_);
    // Resuming: the cut's learner, built for its seed as a run builds it, then its learned state.
    ckpt_ = ComponentCheckpoints(ctx.name, "pendulum", run_.params);
    resume_at_cut(blocks_, ckpt_, journal_, {&action_pub_, &resp_pub_}, [&](const Checkpoint& c, ResumeCut cut) {
      use_seed(cut.seed);
      agent_->restore_learned(c);
      rng_ = c.rng("rng");
    });
  }
  bool done() const override { return done_; }
  std::string status() const override { return drops_.status(); }
  bool can_rejoin() const override { return true; }

 private:
  void use_seed(int seed) {
    seed_ = seed;
    modules_ = pretrained_modules(run_, seed_);
    rng_ = seed_stream(seed_, 2);
    agent_ = make_pendulum_agent(run_.config.agent, modules_.reward, modules_.forward, rng_);
    ids_.clear();
    for (int k = 0; k < agent_->rl_modules(); ++k) ids_.push_back(module_letter(k));
  }
  void on_state(const msg::State& s) {
    // Input from another process: this run's, the next step, the pendulum's sizes.
    if (std::string why = state_misfit(s, run_.run_id, 2, 1); !why.empty()) return drops_.drop("state", s.step, why);
    switch (sequence_.arrive(s.step)) {
      case StateSequence::Arrival::again:  // the plant lost an answer (lockstep.hpp Replayable)
        action_pub_.replay();
        resp_pub_.replay();
        return;
      case StateSequence::Arrival::other: return drops_.drop("state", s.step, sequence_.why_not());
      case StateSequence::Arrival::next: break;
    }
    checkpoint_at_block_end(blocks_, ckpt_, journal_, static_cast<int>(s.seed), static_cast<int>(s.block), s.step, [&](Checkpoint& c) {
      agent_->save_learned(c);
      c.put_rng("rng", rng_);
    });
    journal_.used(state_tag_, s);
    if (!agent_ || static_cast<int>(s.seed) != seed_) use_seed(static_cast<int>(s.seed));
    if (s.trial_start) agent_->begin_trial();
    const Observation obs = observation_of(s);
    const double u = agent_->step(obs);
    msg::Responsibility r;
    stamp(r, s);
    r.layer = "rl";
    r.module_ids = ids_;
    r.responsibility = to_std(agent_->rl_responsibility());
    r.error = to_std(agent_->td_errors());
    if (s.trial_end && s.terminal) agent_->terminal(obs.x, terminal_.reward_rate, terminal_.steps);
    journal_.commit();  // before anything computed from s leaves
    if (!s.trial_end) {
      msg::Action a;
      stamp(a, s);
      a.u = {u};
      action_pub_.publish(std::move(a));
    }
    resp_pub_.publish(std::move(r));
    done_ = s.run_end;
  }

  PendulumRun run_;
  ComponentCheckpoints ckpt_;
  BlockTracker blocks_;
  InputJournal journal_;
  int state_tag_ = 0;
  PretrainedModules modules_;
  std::mt19937_64 rng_;
  std::unique_ptr<PendulumAgent> agent_;
  OverRotationTerminal terminal_;
  std::vector<std::string> ids_;
  int seed_ = -1;
  bool done_ = false;
  StateSequence sequence_;
  DropCounter drops_{"agent"};
  Replayable<msg::Action> action_pub_;
  Replayable<msg::Responsibility> resp_pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> sub_;
};

}  // namespace mosaic

using mosaic::AgentNode;
MOSAIC_REGISTER_COMPONENT(AgentNode, "mosaic::PendulumAgent")
