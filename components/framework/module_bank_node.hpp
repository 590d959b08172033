// What the reward and forward components share: a bank of the task's
// pretrained modules (Sections 2.1-2.2) driven by the State topic, one step per
// State, answered with the layer's output message and its Responsibility
// message; an answer the plant lost is published again when the plant resends
// the State; the bank is checkpointed at every block's end and restored from
// the cut on --resume, and its input (the States) is journaled for a rejoin
// (framework/journal.hpp).
//
// A component derives from ModuleBankNode<Bank, Output>, names its Part, and
// gives the bank of a seed (pretrained) and the step (step): the plumbing
// around the equations is this header's, once.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "framework/checkpoints.hpp"
#include "framework/journal.hpp"
#include "framework/component.hpp"
#include "framework/learner_task.hpp"
#include "framework/lockstep.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

template <class Bank, class Output>
class ModuleBankNode : public Component {
 public:
  /// The layer's names: `name` in messages ("reward", "forward"), the
  /// checkpoint's bank record and the drop counter; module ids are
  /// <id_prefix><1..J>; the two topics the layer publishes.
  struct Part {
    const char* name;
    const char* id_prefix;
    const char* output_topic;
    const char* responsibility_topic;
  };

  void configure(bridge::Node& node, const ComponentContext& ctx) final {
    task_ = make_learner_task(ctx);
    task_->pretrain_all();  // before the run starts: no deadline covers it
    run_id_ = task_->run_id();
    n_ = task_->state_space().dim();
    m_ = task_->action_dim();
    configure_stage(*task_);
    out_pub_ = Replayable<Output>(node.create_publisher<Output>(part_.output_topic, lockstep_qos()));
    resp_pub_ = Replayable<msg::Responsibility>(node.create_publisher<msg::Responsibility>(part_.responsibility_topic, lockstep_qos()));
    sub_ = node.create_subscription<msg::State>(topics::state, lockstep_qos(), [this](const msg::State& s) { on_state(s); });
    state_tag_ = journal_.topic<msg::State>([this](const msg::State& s, const InputJournal::Owner&) { on_state(s); });
    require_readers(out_pub_.publisher(), 1);
    require_readers(resp_pub_.publisher(), task_->responsibility_readers());
    require_writers(sub_);
    // Resuming: the bank of the cut's seed as it was at the cut's end.
    ckpt_ = ComponentCheckpoints(ctx.name, task_->name(), task_->run_parameters());
    resume_at_cut(blocks_, ckpt_, journal_, {&out_pub_, &resp_pub_}, [&](const Checkpoint& c, ResumeCut cut) {
      use_seed(cut.seed);
      restore_bank(c, part_.name, bank_->bank_for_test());
      sequence_.resume(static_cast<uint64_t>(c.integer("next_step")) - 1);
    });
  }
  bool done() const override { return done_; }
  std::string status() const override { return drops_.status(); }
  bool can_rejoin() const override { return true; }

 protected:
  explicit ModuleBankNode(Part part) : part_(part), drops_(part.name) {}
  /// Settings of the layer's stage read from the task, once, before any State.
  virtual void configure_stage(LearnerTask&) {}
  /// Seed `seed`'s pretrained bank (copied: the run's bank learns).
  virtual const Bank& pretrained(LearnerTask& task, int seed) = 0;
  /// Step k on State(k) = s, observed as `o`: the layer's equations on bank(),
  /// filling `out` and `r` (stamped with s, r's layer and module ids set;
  /// both pooled samples emptied, see Replayable::next).
  virtual void step(const msg::State& s, const Observation& o, Output& out, msg::Responsibility& r) = 0;

  Bank& bank() { return *bank_; }
  const LearnerTask& task() const { return *task_; }
  int state_dim() const { return n_; }
  int action_dim() const { return m_; }

 private:
  void on_state(const msg::State& s) {
    // Input from another process: this run's, the next step, the right sizes.
    if (std::string why = state_misfit(s, run_id_, n_, m_); !why.empty()) return drops_.drop("state", s.step, why);
    switch (sequence_.arrive(s.step)) {
      case StateSequence::Arrival::again:  // the plant lost an answer of this step
        out_pub_.replay();
        resp_pub_.replay();
        return;
      case StateSequence::Arrival::other: return drops_.drop("state", s.step, sequence_.why_not());
      case StateSequence::Arrival::next: break;
    }
    // A block has ended: the bank as it is now (after the block's last state) is the cut's.
    checkpoint_at_block_end(blocks_, ckpt_, journal_, static_cast<int>(s.seed), static_cast<int>(s.block), s.step, [&](Checkpoint& c) {
      put_bank(c, part_.name, bank_->bank());
    });
    journal_.used(state_tag_, s);
    if (!bank_ || static_cast<int>(s.seed) != seed_) use_seed(static_cast<int>(s.seed));
    observe(s, obs_);
    // The messages are filled in pooled samples (Replayable::next): no allocation per step.
    Output& out = out_pub_.next();
    msg::Responsibility& r = resp_pub_.next();
    stamp(out, s);
    stamp(r, s);
    assign_if_changed(r.layer, part_.name);  // kept by the pooled sample (empty_for_next)
    assign_if_changed(r.module_ids, ids_);
    step(s, obs_, out, r);
    journal_.commit();  // before anything computed from s leaves
    out_pub_.publish_next();
    resp_pub_.publish_next();
    done_ = s.run_end;
  }
  void use_seed(int seed) {
    seed_ = seed;
    bank_ = std::make_unique<Bank>(pretrained(*task_, seed_));
    ids_.clear();
    for (int j = 0; j < bank_->modules(); ++j) ids_.push_back(part_.id_prefix + std::to_string(j + 1));
  }

  Part part_;
  ComponentCheckpoints ckpt_;
  BlockTracker blocks_;
  InputJournal journal_;
  std::unique_ptr<LearnerTask> task_;
  std::string run_id_;
  std::unique_ptr<Bank> bank_;
  int seed_ = -1, n_ = 0, m_ = 0, state_tag_ = 0;
  bool done_ = false;
  StateSequence sequence_;
  DropCounter drops_;
  std::vector<std::string> ids_;
  Observation obs_;
  Replayable<Output> out_pub_;
  Replayable<msg::Responsibility> resp_pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> sub_;
};

}  // namespace mosaic
