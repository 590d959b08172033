// What the reward and forward components share: a bank of the task's
// pretrained modules (Sections 2.1-2.2) driven by the State topic, one step per
// State, answered with the layer's output message and its Responsibility
// message; an answer the plant lost is published again when the plant resends
// the State; the bank is checkpointed at every block's end and restored from
// the cut on --resume, and its input (the States) is journaled for a rejoin
// (framework/journal.hpp). In a fused step (framework/fused_step.hpp) the
// reward component takes the State and runs the step; the forward component
// runs on its frame; each publishes its messages only for readers that want
// them.
//
// A component derives from ModuleBankNode<Bank, Output>, names its Part, and
// gives the bank of a seed (pretrained), its equations (compute) and its two
// messages (fill_output, fill_responsibility): the plumbing
// around the equations is ModuleBankNodeBase's, once, compiled in the
// framework (module_bank_node.cpp), so the reward and forward plug-ins share
// one copy of its code (README "Speed and memory": the control step's code
// is what the first-level instruction cache has to hold).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "framework/checkpoints.hpp"
#include "framework/journal.hpp"
#include "framework/component.hpp"
#include "framework/fused_step.hpp"
#include "framework/learner_task.hpp"
#include "framework/lockstep.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

/// The plumbing of a module bank's node, whatever its bank and output type.
class ModuleBankNodeBase : public Component, public FusedStage {
 public:
  /// The layer's names: `name` in messages ("reward", "forward"), the
  /// checkpoint's bank record and the drop counter; module ids are
  /// <id_prefix><1..J>; the two topics the layer publishes; its stage in a
  /// fused step (the reward stage takes the State and runs the others).
  struct Part {
    const char* name;
    const char* id_prefix;
    const char* output_topic;
    const char* responsibility_topic;
    FusedStage::Role role;
  };

  void configure(bridge::Node& node, const ComponentContext& ctx) final;
  bool done() const override { return done_; }
  std::string status() const override { return drops_.status(); }
  bool can_rejoin() const override { return true; }
  Role role() const final { return part_.role; }
  void fused_step(StepFrame& f) final { take_step(f); }
  void publish_again() final;
  void take_state(const msg::State& s) final { on_state(s); }

 protected:
  explicit ModuleBankNodeBase(Part part);
  const Part& part() const { return part_; }
  /// Settings of the layer's stage read from the task, once, before any State.
  virtual void configure_stage(LearnerTask&) {}
  /// The layer's equations on step k's observation: its results into `f`.
  virtual void compute(const Observation& o, StepFrame& f) = 0;
  /// The layer's Responsibility message of step k from `f` (stamped, layer
  /// and module ids set; a pooled sample, see Replayable::next).
  virtual void fill_responsibility(const msg::State& s, const StepFrame& f, msg::Responsibility& r) = 0;

  // The typed side (ModuleBankNode):
  /// Makes the output topic's publisher, requiring `readers` readers.
  virtual Mutable& make_output(bridge::Node& node, int readers) = 0;
  /// Takes a copy of seed `seed`'s pretrained bank; returns its modules.
  virtual int use_bank(LearnerTask& task, int seed) = 0;
  virtual void put_bank_into(Checkpoint& c) const = 0;
  virtual void restore_bank_from(const Checkpoint& c) = 0;
  virtual bool output_wanted() const = 0;
  /// Fills the output's pooled sample of step k from `f` (stamped with s).
  virtual void fill_output_sample(const msg::State& s, const StepFrame& f) = 0;
  virtual void publish_output() = 0;
  virtual void replay_output() = 0;

  /// Whether step k's Responsibility message is built (known before compute).
  bool responsibility_wanted() const { return responsibility_sent_; }
  const LearnerTask& task() const { return *task_; }
  int state_dim() const { return n_; }
  int action_dim() const { return m_; }

 private:
  void on_state(const msg::State& s);
  /// Step k on f (its state and observation set): the cut's checkpoint, the
  /// layer's equations, its messages (in a fused step only those with readers).
  void take_step(StepFrame& f);
  void use_seed(int seed);

  Part part_;
  const std::string layer_;  // part_.name as Responsibility.layer (compared each step: no strlen)
  ComponentCheckpoints ckpt_;
  BlockTracker blocks_;
  InputJournal journal_;
  std::unique_ptr<LearnerTask> task_;
  std::string run_id_;
  int seed_ = -1, n_ = 0, m_ = 0, state_tag_ = 0;
  bool done_ = false;
  int output_readers_ = 1, responsibility_readers_ = 1;  // the readers required at the start (lock-step peers)
  bool output_sent_ = false, responsibility_sent_ = false;  // for the last step taken
  StateSequence sequence_;
  DropCounter drops_;
  std::vector<std::string> ids_;
  std::shared_ptr<FusedStep> fused_;  // null: every stage on its own messages
  StepFrame frame_;                   // the message path's (a fused step has one for all stages)
  Replayable<msg::Responsibility> resp_pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> sub_;
};

template <class Bank, class Output>
class ModuleBankNode : public ModuleBankNodeBase {
 protected:
  using ModuleBankNodeBase::ModuleBankNodeBase;
  /// Seed `seed`'s pretrained bank (copied: the run's bank learns).
  virtual const Bank& pretrained(LearnerTask& task, int seed) = 0;
  /// The layer's output message of step k from `f` (stamped with s; a
  /// pooled sample emptied, see Replayable::next).
  virtual void fill_output(const msg::State& s, const StepFrame& f, Output& out) = 0;

  Bank& bank() { return *bank_; }

 private:
  Mutable& make_output(bridge::Node& node, int readers) final {
    out_pub_ = Replayable<Output>(node.create_publisher<Output>(part().output_topic, lockstep_qos()));
    require_readers(out_pub_.publisher(), readers);
    return out_pub_;
  }
  int use_bank(LearnerTask& task, int seed) final {
    bank_ = std::make_unique<Bank>(pretrained(task, seed));
    return bank_->modules();
  }
  void put_bank_into(Checkpoint& c) const final { put_bank(c, part().name, bank_->bank()); }
  void restore_bank_from(const Checkpoint& c) final { restore_bank(c, part().name, bank_->bank_for_test()); }
  bool output_wanted() const final { return out_pub_.publisher()->has_readers(); }
  void fill_output_sample(const msg::State& s, const StepFrame& f) final {
    // Filled in a pooled sample (Replayable::next): no allocation per step.
    Output& out = out_pub_.next();
    stamp(out, s);
    fill_output(s, f, out);
  }
  void publish_output() final { out_pub_.publish_next(); }
  void replay_output() final { out_pub_.replay(); }

  std::unique_ptr<Bank> bank_;
  Replayable<Output> out_pub_;
};

}  // namespace mosaic
