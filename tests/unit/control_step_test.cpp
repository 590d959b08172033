// The one control step (components/core/control_step.hpp): the stages run
// apart, on copies of their inputs as the split components receive them,
// give exactly what MosaicMrLearner::step gives; each stage does what Figure 1
// and Eqs 1-29 say on a trial's first state, a transition and its last state.
#include <gtest/gtest.h>

#include <numbers>
#include <random>
#include <vector>

#include "mosaic/core/control_step.hpp"
#include "pendulum_experiment.hpp"

using namespace mosaic;

namespace {

std::vector<double> copy(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }
Eigen::VectorXd back(const std::vector<double>& v) { return Eigen::Map<const Eigen::VectorXd>(v.data(), v.size()); }

struct Pretrained {
  PendulumExperimentConfig c;
  PretrainedModules m;
  Pretrained() : m{RewardModuleBank(), ForwardModuleBank(), {}, {}, 0, 0, 0} {
    std::mt19937_64 rng = seed_stream(0, 1);
    m = pretrain_pendulum_modules(c, c.quick_pretraining, rng);
  }
};

const Pretrained& pretrained() {
  static const Pretrained p;
  return p;
}

}  // namespace

TEST(ControlStep, EulerDerivativeWrapsPeriodicCoordinates) {
  const StateSpace space{{true, false}};
  Observation o;
  o.x = Eigen::Vector2d(-std::numbers::pi + 0.01, 2.0);
  o.x_prev = Eigen::Vector2d(std::numbers::pi - 0.01, 1.0);
  Eigen::VectorXd xdot;
  euler_derivative(space, o.x, o.x_prev, 0.05, xdot);
  EXPECT_NEAR(xdot[0], 0.02 / 0.05, 1e-9);  // across the wrap, not -2 pi / dt
  EXPECT_DOUBLE_EQ(xdot[1], 1.0 / 0.05);
}

TEST(ControlStep, StagesApartEqualTheLearnerBitForBit) {
  const Pretrained& p = pretrained();
  const StateSpace space{{true, false}};
  const double dt = p.c.plant.dt;
  std::mt19937_64 rng_a = seed_stream(0, 2), rng_b = seed_stream(0, 2), noise = seed_stream(0, 3);
  MosaicMrLearner learner(space, dt, p.m.reward, p.m.forward,
                          std::make_unique<NgnetValueModules>(RLModuleBank(p.c.agent.rl, rng_a)), p.c.agent.arbiter);
  // The split form: one object per component, numbers passed as copies.
  RewardModuleBank reward = p.m.reward;
  ForwardModuleBank forward = p.m.forward;
  NgnetValueModules rl(RLModuleBank(p.c.agent.rl, rng_b));
  Arbiter arbiter(p.c.agent.arbiter);
  ForwardStage fs;
  fs.space = space;
  fs.dt = dt;
  const sim::Pendulum plant(p.c.plant);
  Observation o;
  o.u_prev.resize(1);
  int compared = 0;
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::Vector2d x = random_initial_state(p.c.task, noise);
    o.has_transition = false;
    o.x = x;
    for (int k = 0; k <= 60; ++k) {
      o.wants_action = k < 60;  // the trial's last state is still learned from
      const Eigen::VectorXd u_learner = learner.step(o);
      // split: reward -> forward -> rl -> arbiter -> rl learns, through copies
      const RewardStageOutput r = reward_stage(reward, o);
      const std::vector<double> lambda_r = copy(*r.lambda);
      forward_stage(forward, o, fs);
      const std::vector<double> lambda_f = copy(*fs.lambda), xdot_hat = copy(fs.xdot_hat);
      const RlStageOutput c = rl_stage(rl, o, r.r_hat, back(xdot_hat), fs.J);
      const std::vector<double> td = c.td_errors ? copy(*c.td_errors) : std::vector<double>{};
      const Eigen::MatrixXd actions = c.actions ? *c.actions : Eigen::MatrixXd();
      Eigen::VectorXd u;
      const Eigen::VectorXd lambda_c =
          arbiter_stage(arbiter, o, back(td), back(lambda_r), back(lambda_f), o.wants_action ? &actions : nullptr, u);
      learn_stage(rl, o, back(copy(lambda_c)));
      ASSERT_EQ(copy(lambda_c), copy(learner.rl_responsibility())) << "trial " << trial << " step " << k;
      if (o.wants_action) {
        ASSERT_EQ(u[0], u_learner[0]) << "trial " << trial << " step " << k;
        ++compared;
      } else {
        EXPECT_EQ(u_learner[0], 0.0);  // no action wanted: none given
      }
      if (!o.wants_action) break;
      const double T = plant.clip(u[0]);
      const Eigen::Vector2d next = plant.step(x, T, trial % 2 == 1, noise);
      o.has_transition = true;
      o.x_prev = x;
      o.u_prev[0] = T;
      o.r_prev = sim::pendulum_reward(p.c.task, sim::SubEnvironment::purple, x, T);
      o.x = next;
      x = next;
    }
  }
  EXPECT_EQ(compared, 180);
}

TEST(ControlStep, TrialStartUsesPriorsAndRestartsTemporalContinuity) {
  const Pretrained& p = pretrained();
  RewardModuleBank reward = p.m.reward;
  Observation o;
  o.x = Eigen::Vector2d(0.3, 0.0);
  o.x_prev = Eigen::Vector2d(0.2, 0.0);
  o.u_prev = Eigen::VectorXd::Constant(1, 1.0);
  o.r_prev = -5.0;  // a reward no module predicts: E grows
  o.has_transition = true;
  for (int k = 0; k < 5; ++k) reward_stage(reward, o);
  EXPECT_GT(reward.signal().low_passed_error().maxCoeff(), 0.0);
  o.has_transition = false;
  const RewardStageOutput r = reward_stage(reward, o);
  EXPECT_EQ(reward.signal().low_passed_error().maxCoeff(), 0.0) << "Eq 5 restarts at the trial's t = 0";
  EXPECT_DOUBLE_EQ(r.r_hat, 0.0);
  RewardModuleBank fresh = p.m.reward;
  EXPECT_EQ(copy(*r.lambda), copy(fresh.prior(o.x))) << "at a trial start lambda^r is the prior at x(k) (Eqs 4, 6)";
}

TEST(ControlStep, MixIsTheResponsibilityWeightedSumOfActions) {
  Eigen::MatrixXd actions(2, 3);
  actions << 1, 2, 3, -1, 0, 1;
  Eigen::VectorXd lambda(3), u;
  lambda << 0.5, 0.25, 0.25;
  mix_actions(actions, lambda, u);  // Eq 29
  EXPECT_DOUBLE_EQ(u[0], 0.5 + 0.5 + 0.75);
  EXPECT_DOUBLE_EQ(u[1], -0.5 + 0.0 + 0.25);
}

TEST(ControlStep, LqrModulesNeedNoInputJacobian) {
  LqrModule m;
  m.value.P = Eigen::Matrix2d::Identity();
  m.value.p = Eigen::Vector2d::Zero();
  m.B = Eigen::Vector2d(0.0, 1.0);
  LqrValueModules rl(LqrModuleBank({m}, 1.0, 0.1, 10.0));
  EXPECT_FALSE(rl.needs_input_jacobian());
  Observation o;
  o.x = Eigen::Vector2d(0.1, 0.2);
  o.wants_action = true;
  const RlStageOutput out = rl_stage(rl, o, 0.0, Eigen::Vector2d::Zero(), Eigen::MatrixXd());
  ASSERT_NE(out.actions, nullptr);
  EXPECT_EQ(out.td_errors, nullptr) << "no transition at a trial's first state: no TD error";
  // Eq 28 with V = -(x^T P x): u = -(2/c) B^T P x = -(2/0.1) * 0.2
  EXPECT_NEAR((*out.actions)(0, 0), -4.0, 1e-12);
}

TEST(ControlStep, LearnedModelsRestoredAtATrialBoundaryContinueBitForBit) {
  // Model / data split: the reward and forward modules' states, the RL
  // weights and the arbiter's counts are the whole learned state; scratch is
  // re-derived at a trial's first step. Run two trials, copy the models into
  // fresh banks, and the third trial is the same bits in both.
  const Pretrained& p = pretrained();
  const StateSpace space{{true, false}};
  const double dt = p.c.plant.dt;
  std::mt19937_64 rng = seed_stream(0, 2), other = seed_stream(5, 2), noise = seed_stream(0, 3);
  struct Learner {
    RewardModuleBank reward;
    ForwardModuleBank forward;
    NgnetValueModules rl;
    Arbiter arbiter;
  };
  const auto make = [&](std::mt19937_64& r) {
    return Learner{p.m.reward, p.m.forward, NgnetValueModules(RLModuleBank(p.c.agent.rl, r)), Arbiter(p.c.agent.arbiter)};
  };
  const sim::Pendulum plant(p.c.plant);
  ForwardStage fs;
  fs.space = space;
  fs.dt = dt;
  // One trial of `steps` steps from x0 with fixed noise; returns the actions.
  const auto trial = [&](Learner& L, Eigen::Vector2d x, std::vector<double> noise_draws) {
    std::vector<double> us;
    Observation o;
    o.u_prev.resize(1);
    o.x = x;
    for (size_t k = 0; k <= noise_draws.size(); ++k) {
      o.wants_action = k < noise_draws.size();
      const RewardStageOutput r = reward_stage(L.reward, o);
      forward_stage(L.forward, o, fs);
      const RlStageOutput c = rl_stage(L.rl, o, r.r_hat, fs.xdot_hat, fs.J);
      Eigen::VectorXd u;
      static const Eigen::VectorXd none;
      const Eigen::VectorXd lambda_c =
          arbiter_stage(L.arbiter, o, c.td_errors ? *c.td_errors : none, *r.lambda, *fs.lambda, c.actions, u);
      learn_stage(L.rl, o, lambda_c);
      if (!o.wants_action) break;
      const double T = plant.clip(u[0]);
      us.push_back(T);
      const Eigen::Vector2d next = plant.step_with_noise(x, T, 0.0, noise_draws[k]);
      o.has_transition = true;
      o.x_prev = x;
      o.u_prev[0] = T;
      o.r_prev = sim::pendulum_reward(p.c.task, sim::SubEnvironment::cyan, x, T);
      o.x = next;
      x = next;
    }
    return us;
  };
  std::normal_distribution<double> n01(0.0, 0.1);
  std::vector<std::vector<double>> draws(3, std::vector<double>(80));
  for (auto& d : draws)
    for (double& v : d) v = n01(noise);
  Learner a = make(rng);
  trial(a, Eigen::Vector2d(3.0, 0.0), draws[0]);
  trial(a, Eigen::Vector2d(-2.0, 1.0), draws[1]);
  Learner b = make(other);  // other initial weights: only the restored model can make it equal
  for (int m = 0; m < b.reward.modules(); ++m) b.reward.bank_for_test().set_module_state(m, a.reward.bank().module_state(m));
  for (int m = 0; m < b.forward.modules(); ++m) b.forward.bank_for_test().set_module_state(m, a.forward.bank().module_state(m));
  RLModuleBank restored(p.c.agent.rl, other);
  restored.set_model(a.rl.bank().model());
  b.rl = NgnetValueModules(restored);
  b.arbiter.set_counts(a.arbiter.counts());
  const std::vector<double> ua = trial(a, Eigen::Vector2d(1.0, -3.0), draws[2]);
  const std::vector<double> ub = trial(b, Eigen::Vector2d(1.0, -3.0), draws[2]);
  EXPECT_EQ(ua, ub);
  EXPECT_EQ(a.rl.bank().model(), b.rl.bank().model());
  EXPECT_EQ(a.arbiter.counts(), b.arbiter.counts());
  // Shapes that do not fit are refused.
  EXPECT_THROW(restored.set_model({}), std::invalid_argument);
  EXPECT_THROW(b.arbiter.set_counts(Eigen::MatrixXd::Ones(2, 2)), std::invalid_argument);
}
