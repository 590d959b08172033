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
#include "framework/module_bank_node.hpp"

namespace mosaic {

class ForwardNode final : public ModuleBankNode<ForwardModuleBank, msg::ForwardPrediction> {
 public:
  ForwardNode()
      : ModuleBankNode({"forward", "f_", topics::forward_prediction, topics::forward_responsibility, FusedStage::forward}) {}

 private:
  void configure_stage(LearnerTask& task) override {
    stage_.space = task.state_space();
    stage_.dt = task.dt();
    stage_.input_jacobian = task.needs_input_jacobian();
  }
  const ForwardModuleBank& pretrained(LearnerTask& task, int seed) override { return task.forward_modules(seed); }
  void compute(const Observation& o, StepFrame& f) override {
    // The prior at x(k) goes out as next_prior on every step its message is
    // built (Eqs 14, 16); the stages after this one need it only where
    // forward_stage computes it anyway. It leaves the bank as it was.
    stage_.always_next_prior = responsibility_wanted();
    forward_stage(bank(), o, stage_);  // Eqs 11-16, 22 and d xdot_hat / d u at x(k)
    f.forward = &stage_;
  }
  void fill_output(const msg::State&, const StepFrame& f, msg::ForwardPrediction& p) override {
    const Observation& o = f.obs;
    p.state_dim = static_cast<uint32_t>(stage_.space.dim());
    p.action_dim = static_cast<uint32_t>(action_dim());
    if (o.has_transition) {
      assign(p.xdot_hat, stage_.xdot_hat);
      const Eigen::MatrixXd& P = bank().module_predictions();
      p.module_predictions.assign(P.data(), P.data() + P.size());
    }
    if (o.wants_action && stage_.input_jacobian) {
      // row-major n x m; for m = 1 column-major is the same order
      const Eigen::Index n = stage_.J.rows(), m = stage_.J.cols();
      p.input_jacobian.resize(static_cast<size_t>(n * m));
      for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index j = 0; j < m; ++j) p.input_jacobian[static_cast<size_t>(i * m + j)] = stage_.J(i, j);
    }
  }
  void fill_responsibility(const msg::State&, const StepFrame& f, msg::Responsibility& r) override {
    if (f.obs.has_transition) {
      const Eigen::MatrixXd& P = bank().module_predictions();
      assign(r.responsibility, *stage_.lambda);
      assign(r.prior, bank().signal().last_prior());
      assign(r.log_likelihood, bank().signal().log_likelihood());
      r.error.resize(static_cast<size_t>(P.cols()));
      for (int i = 0; i < P.cols(); ++i) r.error[static_cast<size_t>(i)] = (P.col(i) - stage_.xdot).norm();
    }
    assign(r.next_prior, *stage_.next_prior);
    if (!f.obs.has_transition) r.responsibility = r.prior = r.next_prior;
  }

  ForwardStage stage_;
};

}  // namespace mosaic

using mosaic::ForwardNode;
MOSAIC_REGISTER_COMPONENT(ForwardNode, "mosaic::ForwardModules")
