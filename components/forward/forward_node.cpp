// Forward component: the forward module bank (Eqs 11-16) on the State topic,
// for any task (the task's pretrained modules, components/framework/learner_task.hpp).
//
// Ports (lock-step QoS):
//   subscribes state                   mosaic_msgs/State
//   publishes  forward/prediction      mosaic_msgs/ForwardPrediction  xdot_hat(k-1 -> k) and
//                                      d xdot_hat / d u at x(k) (Eq 28 needs it)
//              forward/responsibility  mosaic_msgs/Responsibility     lambda^f, or the prior at
//                                      x(k) on a trial's first state; next_prior: the prior at x(k)
// Parameters: config, run_id, task (else the experiment file's). Runs the
// core's forward_stage (control_step.hpp), the one the library learner runs;
// the Jacobian only when the task's value modules read it.
#include "framework/checkpoints.hpp"
#include "framework/component.hpp"
#include "framework/learner_task.hpp"
#include "framework/lockstep.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class ForwardNode final : public Component {
 public:
  void configure(bridge::Node& node, const ComponentContext& ctx) override {
    task_ = make_learner_task(ctx);
    task_->pretrain_all();  // before the run starts: no deadline covers it
    stage_.space = task_->state_space();
    stage_.dt = task_->dt();
    stage_.always_next_prior = true;  // published as next_prior on every step
    stage_.input_jacobian = task_->needs_input_jacobian();
    m_ = task_->action_dim();
    pred_pub_ = Replayable<msg::ForwardPrediction>(node.create_publisher<msg::ForwardPrediction>(topics::forward_prediction, lockstep_qos()));
    resp_pub_ = Replayable<msg::Responsibility>(node.create_publisher<msg::Responsibility>(topics::forward_responsibility, lockstep_qos()));
    sub_ = node.create_subscription<msg::State>(topics::state, lockstep_qos(), [this](const msg::State& s) { on_state(s); });
    require_readers(pred_pub_.publisher(), 1);
    require_readers(resp_pub_.publisher(), task_->responsibility_readers());
    require_writers(sub_);
    // Resuming: the bank of the cut's seed as it was at the cut's end.
    ckpt_ = ComponentCheckpoints(ctx.name, task_->name(), task_->run_parameters());
    if (const ResumeCut cut = ckpt_.resume_cut(); cut.valid()) {
      const Checkpoint c = ckpt_.read(cut);
      use_seed(cut.seed);
      restore_bank(c, "forward", bank_->bank_for_test());
      sequence_.resume(static_cast<uint64_t>(c.integer("next_step")) - 1);
      blocks_.resume(cut);
    } else {
      ckpt_.clear();
    }
  }
  bool done() const override { return done_; }
  std::string status() const override { return drops_.status(); }

 private:
  void on_state(const msg::State& s) {
    // Input from another process: this run's, the next step, the right sizes.
    if (std::string why = state_misfit(s, task_->run_id(), stage_.space.dim(), m_); !why.empty())
      return drops_.drop("state", s.step, why);
    switch (sequence_.arrive(s.step)) {
      case StateSequence::Arrival::again: return replay();  // the plant lost an answer of this step
      case StateSequence::Arrival::other: return drops_.drop("state", s.step, sequence_.why_not());
      case StateSequence::Arrival::next: break;
    }
    // A block has ended: the bank as it is now (after the block's last state) is the cut's.
    checkpoint_at_block_end(blocks_, ckpt_, static_cast<int>(s.seed), static_cast<int>(s.block), s.step, [&](Checkpoint& c) {
      put_bank(c, "forward", bank_->bank());
    });
    if (!bank_ || static_cast<int>(s.seed) != seed_) use_seed(static_cast<int>(s.seed));
    Observation& o = obs_;
    observe(s, o);
    forward_stage(*bank_, o, stage_);  // Eqs 11-16, 22 and d xdot_hat / d u at x(k)
    // The messages are filled in pooled samples (Replayable::next): no allocation per step.
    msg::ForwardPrediction& p = pred_pub_.next();
    msg::Responsibility& r = resp_pub_.next();
    stamp(p, s);
    stamp(r, s);
    p.state_dim = static_cast<uint32_t>(stage_.space.dim());
    p.action_dim = static_cast<uint32_t>(task_->action_dim());
    r.layer = "forward";
    r.module_ids = ids_;
    if (o.has_transition) {
      assign(p.xdot_hat, stage_.xdot_hat);
      const Eigen::MatrixXd& P = bank_->module_predictions();
      p.module_predictions.assign(P.data(), P.data() + P.size());
      assign(r.responsibility, *stage_.lambda);
      assign(r.prior, bank_->signal().last_prior());
      assign(r.log_likelihood, bank_->signal().log_likelihood());
      for (int i = 0; i < P.cols(); ++i) r.error.push_back((P.col(i) - stage_.xdot).norm());
    }
    assign(r.next_prior, *stage_.next_prior);
    if (!o.has_transition) r.responsibility = r.prior = r.next_prior;
    if (o.wants_action && stage_.input_jacobian) {
      // row-major n x m; for m = 1 column-major is the same order
      for (Eigen::Index i = 0; i < stage_.J.rows(); ++i)
        for (Eigen::Index j = 0; j < stage_.J.cols(); ++j) p.input_jacobian.push_back(stage_.J(i, j));
    }
    pred_pub_.publish_next();
    resp_pub_.publish_next();
    done_ = s.run_end;
  }
  void use_seed(int seed) {
    seed_ = seed;
    bank_ = std::make_unique<ForwardModuleBank>(task_->forward_modules(seed_));
    ids_.clear();
    for (int i = 0; i < bank_->modules(); ++i) ids_.push_back("f_" + std::to_string(i + 1));
  }

  void replay() {
    pred_pub_.replay();
    resp_pub_.replay();
  }

  ComponentCheckpoints ckpt_;
  BlockTracker blocks_;
  std::unique_ptr<LearnerTask> task_;
  std::unique_ptr<ForwardModuleBank> bank_;
  ForwardStage stage_;
  int seed_ = -1, m_ = 0;
  bool done_ = false;
  StateSequence sequence_;
  DropCounter drops_{"forward"};
  std::vector<std::string> ids_;
  Observation obs_;
  Replayable<msg::ForwardPrediction> pred_pub_;
  Replayable<msg::Responsibility> resp_pub_;
  std::shared_ptr<bridge::Subscription<msg::State>> sub_;
};

}  // namespace mosaic

using mosaic::ForwardNode;
MOSAIC_REGISTER_COMPONENT(ForwardNode, "mosaic::ForwardModules")
