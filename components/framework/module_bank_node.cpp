#include "framework/module_bank_node.hpp"

namespace mosaic {

ModuleBankNodeBase::ModuleBankNodeBase(Part part) : part_(part), layer_(part.name), drops_(part.name) {}

void ModuleBankNodeBase::configure(bridge::Node& node, const ComponentContext& ctx) {
  task_ = make_learner_task(ctx);
  task_->pretrain_all();  // before the run starts: no deadline covers it
  run_id_ = task_->run_id();
  n_ = task_->state_space().dim();
  m_ = task_->action_dim();
  fused_ = ctx.fused;
  configure_stage(*task_);
  // In a fused step the rl and arbiter stages take this layer's numbers from
  // the step's frame: the output has no reader to wait for, the
  // responsibility one fewer (the arbiter's); none when the plant drives
  // the step, since a plant that reads it (the walker's, one of the task's
  // responsibility_readers) then reads it in the frame too.
  output_readers_ = fused_ ? 0 : 1;
  responsibility_readers_ =
      !fused_ ? task_->responsibility_readers() : fused_->plant_drives() ? 0 : task_->responsibility_readers() - 1;
  Mutable& out = make_output(node, output_readers_);
  resp_pub_ = Replayable<msg::Responsibility>(node.create_publisher<msg::Responsibility>(part_.responsibility_topic, lockstep_qos()));
  if (!fused_ || (part_.role == FusedStage::reward && !fused_->plant_drives()))
    sub_ = node.create_subscription<msg::State>(topics::state, lockstep_qos(), [this](const msg::State& s) { on_state(s); });
  else  // the reward stage hands State(k) on in the same call (and the plant hands it to the reward stage: take_state)
    sub_ = node.create_matching_subscription<msg::State>(topics::state, lockstep_qos());
  state_tag_ = journal_.topic<msg::State>([this](const msg::State& s, const InputJournal::Owner&) { on_state(s); });
  require_readers(resp_pub_.publisher(), responsibility_readers_);
  require_writers(sub_);
  if (fused_) fused_->join(*this);
  // Resuming: the bank of the cut's seed as it was at the cut's end.
  ckpt_ = ComponentCheckpoints(ctx.name, task_->name(), task_->run_parameters());
  resume_at_cut(blocks_, ckpt_, journal_, {&out, &resp_pub_}, [&](const Checkpoint& c, ResumeCut cut) {
    use_seed(cut.seed);
    restore_bank_from(c);
    sequence_.resume(static_cast<uint64_t>(c.integer("next_step")) - 1);
  });
}

void ModuleBankNodeBase::on_state(const msg::State& s) {
  // Input from another process: this run's, the next step, the right sizes.
  if (std::string why = state_misfit(s, run_id_, n_, m_); !why.empty()) [[unlikely]]
    return drops_.drop("state", s.step, why);
  switch (sequence_.arrive(s.step)) {
    case StateSequence::Arrival::again:  // the plant lost an answer of this step
      if (fused_) return fused_->replay();
      return publish_again();
    case StateSequence::Arrival::other: return drops_.drop("state", s.step, sequence_.why_not());
    case StateSequence::Arrival::next: break;
  }
  StepFrame& f = fused_ ? fused_->frame() : frame_;
  f.state = &s;
  observe(s, f.obs);
  take_step(f);
  if (fused_) fused_->run_after_reward();
}

void ModuleBankNodeBase::take_step(StepFrame& f) {
  const msg::State& s = *f.state;
  // A block has ended: the bank as it is now (after the block's last state) is the cut's.
  checkpoint_at_block_end(blocks_, ckpt_, journal_, static_cast<int>(s.seed), static_cast<int>(s.block), s.step,
                          [&](Checkpoint& c) { put_bank_into(c); });
  journal_.used(state_tag_, s);
  if (static_cast<int>(s.seed) != seed_) use_seed(static_cast<int>(s.seed));
  // A message a lock-step peer waits for (its readers were required at the
  // start) is always built, so a resend of State(k) can replay it even after
  // its reader was away past its lease; one only readers outside the run may
  // want is built while it has one.
  output_sent_ = output_readers_ > 0 || output_wanted();
  responsibility_sent_ = responsibility_readers_ > 0 || resp_pub_.publisher()->has_readers();
  compute(f.obs, f);
  // Each message is filled in a pooled sample (Replayable::next): no allocation per step.
  if (output_sent_) fill_output_sample(s, f);
  if (responsibility_sent_) {
    msg::Responsibility& r = resp_pub_.next();
    stamp(r, s);
    assign_if_changed(r.layer, layer_);  // kept by the pooled sample (empty_for_next)
    assign_if_changed(r.module_ids, ids_);
    fill_responsibility(s, f, r);
  }
  journal_.commit();  // before anything computed from s leaves
  if (output_sent_) publish_output();
  if (responsibility_sent_) resp_pub_.publish_next();
  done_ = s.run_end;
}

void ModuleBankNodeBase::publish_again() {
  if (output_sent_) replay_output();
  if (responsibility_sent_) resp_pub_.replay();
}

void ModuleBankNodeBase::use_seed(int seed) {
  seed_ = seed;
  const int modules = use_bank(*task_, seed_);
  ids_.clear();
  for (int j = 0; j < modules; ++j) ids_.push_back(part_.id_prefix + std::to_string(j + 1));
}

}  // namespace mosaic
