// Walker agent component: MOSAIC-MR for the walker of Section 4
// (sim/walker/walker_agent.hpp) behind the walker plant's topics.
//
// Ports (lock-step QoS):
//   subscribes state                  mosaic_msgs/State           x(k) and the transition k-1 -> k
//   publishes  action                 mosaic_msgs/Action          u(k) (not on a trial's last state)
//              rl/responsibility      mosaic_msgs/Responsibility  lambda_c and delta per RL module (40)
//              reward/responsibility  mosaic_msgs/Responsibility  lambda_r (2)
//              forward/responsibility mosaic_msgs/Responsibility  lambda_f (20)
// Parameters: config, run_id (or the container's --config). Every seed's
// modules are pretrained in configure(), before the lock-step run starts.
// With checkpoints (framework/checkpoints.hpp) it writes its learner after
// each due trial and, resuming, continues from the cut's.
#include "walker_agent.hpp"
#include "framework/checkpoints.hpp"
#include "framework/journal.hpp"
#include "framework/component.hpp"
#include "framework/lockstep.hpp"
#include "walker_run.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class WalkerAgentNode final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    Parameters p(ctx);
    run_ = load_walker_run(p);
    p.finish();
    pretrain_all(run_);  // before the run starts: no deadline covers it
    action_pub_ = Replayable<msg::Action>(node.create_publisher<msg::Action>(topics::action, lockstep_qos()));
    rl_pub_ = Replayable<msg::Responsibility>(node.create_publisher<msg::Responsibility>(topics::rl_responsibility, lockstep_qos()));
    reward_pub_ = Replayable<msg::Responsibility>(node.create_publisher<msg::Responsibility>(topics::reward_responsibility, lockstep_qos()));
    forward_pub_ = Replayable<msg::Responsibility>(node.create_publisher<msg::Responsibility>(topics::forward_responsibility, lockstep_qos()));
    sub_ = node.create_subscription<msg::State>(topics::state, lockstep_qos(), [this](const msg::State& s) { on_state(s); });
    state_tag_ = journal_.topic<msg::State>([this](const msg::State& s, const InputJournal::Owner&) { on_state(s); });
    for (auto* p : {&rl_pub_, &reward_pub_, &forward_pub_}) require_readers(p->publisher(), 1);
    require_readers(action_pub_.publisher(), 1);
    require_writers(sub_);
    // Resuming: the cut's learner, built for its seed as a run builds it, then its learned state.
    ckpt_ = ComponentCheckpoints(ctx.name, "walker", run_.params);
    resume_at_cut(blocks_, ckpt_, journal_, {&action_pub_, &rl_pub_, &reward_pub_, &forward_pub_}, [&](const Checkpoint& c, ResumeCut cut) {
      use_seed(cut.seed);
      agent_->restore_learned(c);
      sequence_.resume(static_cast<uint64_t>(c.integer("next_step")) - 1);
    });
  }
  bool done() const override { return done_; }
  std::string status() const override { return drops_.status(); }
  bool can_rejoin() const override { return true; }

 private:
  void on_state(const msg::State& s) {
    // Input from another process: this run's, the next step, the walker's sizes.
    if (std::string why = state_misfit(s, run_.run_id, 4, 1); !why.empty()) return drops_.drop("state", s.step, why);
    switch (sequence_.arrive(s.step)) {
      case StateSequence::Arrival::again:  // the plant lost an answer (lockstep.hpp Replayable)
        for (auto* p : {&rl_pub_, &reward_pub_, &forward_pub_}) p->replay();
        action_pub_.replay();
        return;
      case StateSequence::Arrival::other: return drops_.drop("state", s.step, sequence_.why_not());
      case StateSequence::Arrival::next: break;
    }
    // A trial (the walker's block) has ended: the learner as it is now is the cut's.
    checkpoint_at_block_end(blocks_, ckpt_, journal_, static_cast<int>(s.seed), static_cast<int>(s.block), s.step, [&](Checkpoint& c) {
      agent_->save_learned(c);
    });
    journal_.used(state_tag_, s);
    if (!agent_ || static_cast<int>(s.seed) != seed_) use_seed(static_cast<int>(s.seed));
    if (s.trial_start) agent_->begin_trial();
    const WalkerObservation obs = observation_of(s);
    const double u = agent_->step(obs);
    journal_.commit();  // before anything computed from s leaves
    publish(rl_pub_, s, "rl", agent_->rl_responsibility(), &agent_->td_errors());
    publish(reward_pub_, s, "reward", agent_->reward_responsibility(), nullptr);
    publish(forward_pub_, s, "forward", agent_->forward_responsibility(), nullptr);
    if (!s.trial_end) {
      msg::Action a;
      stamp(a, s);
      a.u = {u};
      action_pub_.publish(std::move(a));
    }
    done_ = s.run_end;
  }
  void use_seed(int seed) {
    seed_ = seed;
    const WalkerModules& m = walker_modules(run_, seed_);
    agent_.emplace(run_.config.plant.dt, run_.config.arbiter, m.reward, m.forward, m.rl);
  }
  void publish(Replayable<msg::Responsibility>& pub, const msg::State& s, const char* layer,
               const Eigen::VectorXd& lambda, const Eigen::VectorXd* error) {
    msg::Responsibility r;
    stamp(r, s);
    r.layer = layer;
    r.responsibility = to_std(lambda);
    if (error) r.error = to_std(*error);
    pub.publish(std::move(r));
  }

  WalkerRun run_;
  ComponentCheckpoints ckpt_;
  BlockTracker blocks_;
  InputJournal journal_;
  int state_tag_ = 0;
  std::optional<WalkerAgent> agent_;
  int seed_ = -1;
  bool done_ = false;
  StateSequence sequence_;
  DropCounter drops_{"walker agent"};
  Replayable<msg::Action> action_pub_;
  Replayable<msg::Responsibility> rl_pub_, reward_pub_, forward_pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> sub_;
};

}  // namespace mosaic

using mosaic::WalkerAgentNode;
MOSAIC_REGISTER_COMPONENT(WalkerAgentNode, "mosaic::WalkerAgent")
