#include "framework/module_bank_node.hpp"

namespace mosaic {

ModuleBankNodeBase::ModuleBankNodeBase(Part part) : part_(part), layer_(part.name), drops_(part.name) {}

void ModuleBankNodeBase::configure(bridge::Node& node, const ComponentContext& ctx) {
  task_ = make_learner_task(ctx);
  task_->pretrain_all();  // before the run starts: no deadline covers it
  run_id_ = task_->run_id();
  n_ = task_->state_space().dim();
  m_ = task_->action_dim();
  configure_stage(*task_);
  Mutable& out = make_output(node);
  resp_pub_ = Replayable<msg::Responsibility>(node.create_publisher<msg::Responsibility>(part_.responsibility_topic, lockstep_qos()));
  sub_ = node.create_subscription<msg::State>(topics::state, lockstep_qos(), [this](const msg::State& s) { on_state(s); });
  state_tag_ = journal_.topic<msg::State>([this](const msg::State& s, const InputJournal::Owner&) { on_state(s); });
  require_readers(resp_pub_.publisher(), task_->responsibility_readers());
  require_writers(sub_);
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
      replay_output();
      resp_pub_.replay();
      return;
    case StateSequence::Arrival::other: return drops_.drop("state", s.step, sequence_.why_not());
    case StateSequence::Arrival::next: break;
  }
  // A block has ended: the bank as it is now (after the block's last state) is the cut's.
  checkpoint_at_block_end(blocks_, ckpt_, journal_, static_cast<int>(s.seed), static_cast<int>(s.block), s.step,
                          [&](Checkpoint& c) { put_bank_into(c); });
  journal_.used(state_tag_, s);
  if (static_cast<int>(s.seed) != seed_) use_seed(static_cast<int>(s.seed));
  observe(s, obs_);
  // Filled in a pooled sample (Replayable::next): no allocation per step.
  msg::Responsibility& r = resp_pub_.next();
  stamp(r, s);
  assign_if_changed(r.layer, layer_);  // kept by the pooled sample (empty_for_next)
  assign_if_changed(r.module_ids, ids_);
  take_step(s, obs_, r);
  journal_.commit();  // before anything computed from s leaves
  publish_output();
  resp_pub_.publish_next();
  done_ = s.run_end;
}

void ModuleBankNodeBase::use_seed(int seed) {
  seed_ = seed;
  const int modules = use_bank(*task_, seed_);
  ids_.clear();
  for (int j = 0; j < modules; ++j) ids_.push_back(part_.id_prefix + std::to_string(j + 1));
}

}  // namespace mosaic
