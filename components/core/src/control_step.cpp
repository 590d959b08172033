#include "mosaic/core/control_step.hpp"

namespace mosaic {

void euler_derivative(const StateSpace& space, const Eigen::Ref<const Eigen::VectorXd>& x,
                      const Eigen::Ref<const Eigen::VectorXd>& x_prev, double dt, Eigen::VectorXd& xdot) {
  xdot.resize(x.size());
  space.difference(x, x_prev, xdot);
  xdot /= dt;
}

RewardStageOutput reward_stage(RewardModuleBank& bank, const Observation& o) {
  RewardStageOutput out;
  if (o.has_transition) {
    out.lambda = &bank.observe(o.x_prev, o.u_prev, o.r_prev);  // Eqs 1-5
    out.r_hat = bank.reward_estimate();                         // Eq 21
  } else {
    bank.reset();                   // Eq 5 sums from the trial's t = 0
    out.lambda = &bank.prior(o.x);  // Eqs 4, 6 at x(k)
  }
  return out;
}

void forward_stage(ForwardModuleBank& bank, const Observation& o, ForwardStage& s) {
  s.next_prior = nullptr;
  if (o.has_transition) {
    euler_derivative(s.space, o.x, o.x_prev, s.dt, s.xdot);
    s.lambda = &bank.observe(o.x_prev, o.u_prev, s.xdot);  // Eqs 11-15
    bank.prediction(s.xdot_hat);                            // Eq 22
  } else {
    bank.reset();  // Eq 15 sums from the trial's t = 0
  }
  const bool wants_jacobian = o.wants_action && s.input_jacobian;
  if (!o.has_transition || wants_jacobian || s.always_next_prior) s.next_prior = &bank.prior(o.x);  // Eqs 14, 16
  if (!o.has_transition) s.lambda = s.next_prior;
  if (wants_jacobian) bank.input_jacobian(*s.next_prior, s.J);  // d xdot_hat / d u at x(k)
}

RlStageOutput rl_stage(ValueModules& rl, const Observation& o, double r_hat,
                       const Eigen::Ref<const Eigen::MatrixXd>& xdot_hat, const Eigen::MatrixXd& J) {
  RlStageOutput out;
  if (o.has_transition) out.td_errors = &rl.td_errors(o.x_prev, r_hat, xdot_hat);  // Eq 20
  if (o.wants_action) out.actions = &rl.greedy_actions(o.x, J);                    // Eq 28
  return out;
}

void mix_actions(const Eigen::MatrixXd& actions, const Eigen::VectorXd& lambda, Eigen::VectorXd& u) {
  u.resize(actions.rows());
  for (Eigen::Index r = 0; r < actions.rows(); ++r) u[r] = actions.row(r).dot(lambda);  // Eq 29
}

const Eigen::VectorXd& arbiter_stage(Arbiter& arbiter, const Observation& o, const Eigen::VectorXd& td_errors,
                                     const Eigen::VectorXd& lambda_r, const Eigen::VectorXd& lambda_f,
                                     const Eigen::MatrixXd* actions, Eigen::VectorXd& u) {
  const Eigen::VectorXd* lambda_c;
  if (o.has_transition) {
    lambda_c = &arbiter.observe(td_errors, lambda_r, lambda_f);  // Eqs 17, 19, 23, 24
  } else {
    arbiter.reset();                                // Eq 24 sums from the trial's t = 0
    lambda_c = &arbiter.prior(lambda_r, lambda_f);  // Eq 23 alone
  }
  if (o.wants_action && actions) mix_actions(*actions, *lambda_c, u);
  return *lambda_c;
}

MosaicMrLearner::MosaicMrLearner(const StateSpace& space, double dt, RewardModuleBank reward,
                                 ForwardModuleBank forward, std::unique_ptr<ValueModules> rl,
                                 const ArbiterParams& arbiter)
    : reward_(std::move(reward)), forward_bank_(std::move(forward)), rl_(std::move(rl)), arbiter_(arbiter) {
  forward_.space = space;
  forward_.dt = dt;
  forward_.input_jacobian = rl_->needs_input_jacobian();
  lambda_c_ = Eigen::VectorXd::Constant(rl_->modules(), 1.0 / rl_->modules());
  u_ = Eigen::VectorXd::Zero(rl_->action_dim());
}

const Eigen::VectorXd& MosaicMrLearner::step(const Observation& o) {
  reward_out_ = reward_stage(reward_, o);
  forward_stage(forward_bank_, o, forward_);
  const RlStageOutput rl = rl_stage(*rl_, o, reward_out_.r_hat, forward_.xdot_hat, forward_.J);
  static const Eigen::VectorXd kNone;
  lambda_c_ = arbiter_stage(arbiter_, o, rl.td_errors ? *rl.td_errors : kNone, *reward_out_.lambda, *forward_.lambda,
                            rl.actions, u_);
  if (!o.wants_action) u_.setZero();
  learn_stage(*rl_, o, lambda_c_);
  return u_;
}

}  // namespace mosaic
