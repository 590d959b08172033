#include "walker_experiment.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "mosaic/task/experiment_io.hpp"
#include "mosaic/task/seed_stream.hpp"
#include "mosaic/task/pretraining_data.hpp"
#include "walker_checkpoint.hpp"
#include "walker_starts.hpp"

namespace mosaic {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
int argmax(const Eigen::VectorXd& v) {
  Eigen::Index i = 0;
  v.maxCoeff(&i);
  return static_cast<int>(i);
}
}  // namespace

StateSpace walker_state_space() { return StateSpace{{false, false, false, false}}; }

WalkerExperimentConfig::WalkerExperimentConfig() {
  // Section 4: 2 quadratic reward modules over the leg angles, 20 linear
  // forward modules over the whole state with the action. (ours) Variances
  // and alphas: see launch_scripts/walker.yaml.
  reward.bank.modules = 2;
  reward.bank.features = {{0, 1}, 2, false};
  reward.bank.responsibility = {0.01, 0.001, 0.01};
  forward.bank.modules = 20;
  forward.bank.features = {{0, 1, 2, 3}, 1, true};
  forward.bank.spatial_dims = {0, 1};
  forward.bank.responsibility = {100.0, 0.001, 0.01};
  arbiter.responsibility = {0.15, 0.9, 0.01};
  propagate();
}

void WalkerExperimentConfig::propagate() {
  reward.action_cost = task.action_cost;
  reward.bank.responsibility.dt = plant.dt;
  forward.bank.responsibility.dt = plant.dt;
  arbiter.responsibility.dt = plant.dt;
  arbiter.reward_modules = reward.bank.modules;
  arbiter.forward_modules = forward.bank.modules;
  arbiter.rl_modules = reward.bank.modules * forward.bank.modules;
  lqr.action_cost = task.action_cost;
  lqr.action_limit = plant.torque_limit;
}

namespace {

void degrees(YamlMap& m, const std::string& key, double& radians, const std::function<std::string(double)>& check = {}) {
  double d = radians / kDeg;
  m.number(key, d, check);
  radians = d * kDeg;
}

void read_pretraining(YamlMap m, WalkerPretraining& p) {
  m.integer("episodes", p.episodes, positive_up_to(kMaxTrials));
  m.number("episode_seconds", p.episode_seconds, positive);
  m.number("action_hold", p.action_hold, positive);
  degrees(m, "angle_range_deg", p.angle_range, positive);
  m.number("stance_rate_range", p.stance_rate_range, non_negative);
  m.number("swing_rate_range", p.swing_rate_range, non_negative);
  m.integer("em_iterations", p.em_iterations, positive_up_to(kMaxIterations));
  m.integer("restarts", p.restarts, positive_up_to(kMaxRestarts));
  m.finish();
}

}  // namespace

WalkerExperimentConfig load_walker_config(const std::string& path) {
  WalkerExperimentConfig c;
  c.source = path;
  YamlMap top(load_yaml_file(path), path, "");
  read_experiment_head(top, "walker", c.seeds, c.first_seed);
  top.integer("trials", c.trials, positive_up_to(kMaxTrials));
  if (top.has("plant")) {
    YamlMap p = top.map("plant");
    p.number("leg_mass", c.plant.leg_mass, positive);
    p.number("leg_length", c.plant.leg_length, positive);
    p.number("com_from_hip", c.plant.com_from_hip, positive);
    p.number("gyration_radius", c.plant.gyration_radius, non_negative);
    p.number("hip_mass", c.plant.hip_mass, non_negative);
    p.number("gravity", c.plant.gravity, non_negative);
    degrees(p, "slope_deg", c.plant.slope, [](double v) { return std::abs(v) < 30 ? "" : "must lie in (-30, 30) deg"; });
    p.number("hip_damping", c.plant.hip_damping, non_negative);
    p.number("torque_limit", c.plant.torque_limit, positive);
    p.number("dt", c.plant.dt, positive);
    p.integer("substeps", c.plant.substeps, positive_up_to(kMaxIterations));
    degrees(p, "min_step_angle_deg", c.plant.min_step_angle, non_negative);
    if (c.plant.com_from_hip > c.plant.leg_length) p.fail("com_from_hip", "must not exceed leg_length");
    p.finish();
  }
  if (top.has("task_params")) {
    YamlMap t = top.map("task_params");
    degrees(t, "stance_goal_deg", c.task.stance_goal);
    degrees(t, "swing_goal_deg", c.task.swing_goal);
    t.number("action_cost", c.task.action_cost, positive);
    t.number("trial_seconds", c.task.trial_seconds, positive);
    t.number("fall_hip_height", c.task.fall_hip_height, open_unit);
    degrees(t, "fall_leg_angle_deg", c.task.fall_leg_angle, positive);
    degrees(t, "initial_angle_min_deg", c.task.initial_angle_min, non_negative);
    degrees(t, "initial_angle_max_deg", c.task.initial_angle_max, non_negative);
    t.number("initial_stance_rate_min", c.task.initial_stance_rate_min);
    t.number("initial_stance_rate_max", c.task.initial_stance_rate_max);
    t.number("initial_swing_rate_min", c.task.initial_swing_rate_min);
    t.number("initial_swing_rate_max", c.task.initial_swing_rate_max);
    if (c.task.initial_angle_min > c.task.initial_angle_max)
      t.fail("initial_angle_min_deg", "must not exceed initial_angle_max_deg");
    if (c.task.initial_stance_rate_min > c.task.initial_stance_rate_max)
      t.fail("initial_stance_rate_min", "must not exceed initial_stance_rate_max");
    if (c.task.initial_swing_rate_min > c.task.initial_swing_rate_max)
      t.fail("initial_swing_rate_min", "must not exceed initial_swing_rate_max");
    if (t.has("start_distribution")) {
      std::string d;
      t.string("start_distribution", d);
      using D = sim::WalkerTaskParams::StartDistribution;
      if (d == "feasible") c.task.start_distribution = D::feasible;
      else if (d == "shipped") c.task.start_distribution = D::shipped;
      else t.fail("start_distribution", "must be feasible or shipped, not '" + d + "'");
    }
    t.integer("feasibility_switches", c.task.feasibility_switches,
              [](int v) { return v >= 0 && v <= 3 ? "" : "must be 0, 1, 2 or 3"; });
    t.finish();
  }
  if (top.has("pretraining")) read_pretraining(top.map("pretraining"), c.pretraining);
  if (top.has("quick_pretraining")) read_pretraining(top.map("quick_pretraining"), c.quick_pretraining);
  if (top.has("reward_modules")) read_bank(top.map("reward_modules"), c.reward.bank);
  if (top.has("forward_modules")) read_bank(top.map("forward_modules"), c.forward.bank);
  if (top.has("rl_modules")) {
    YamlMap r = top.map("rl_modules");
    r.number("tau", c.lqr.tau, positive);
    if (r.has("tau_rule")) {
      std::string rule;
      r.string("tau_rule", rule);
      if (rule == "shared") c.lqr.tau_rule = LqrDerivation::TauRule::shared;
      else if (rule == "unstable_rate") c.lqr.tau_rule = LqrDerivation::TauRule::unstable_rate;
      else r.fail("tau_rule", "must be shared or unstable_rate, not '" + rule + "'");
    }
    r.number("kappa", c.lqr.kappa, positive);
    r.number("q_floor", c.lqr.q_floor, non_negative);
    r.finish();
  }
  if (top.has("arbiter")) read_arbiter(top.map("arbiter"), c.arbiter);
  top.finish();
  c.propagate();
  return c;
}

// ---------------------------------------------------------------------------

WalkerTrial::WalkerTrial(const sim::WalkerParams& plant, const sim::WalkerTaskParams& task, sim::WalkerState start)
    : walker_(plant), task_(task), s_(start) {
  fallen_ = sim::walker_fallen(walker_, task_, s_);
}

bool WalkerTrial::done() const { return fallen_ || t_ >= task_.trial_seconds - 1e-9; }

double WalkerTrial::apply(double u) {
  const double T = applied_ = walker_.clip(u);
  const double r = sim::walker_reward(task_, swinging(), s_.x, T);  // Eqs 35-36
  event_ = walker_.step(s_, T);
  if (event_.heel_strike) strides_.push_back({t_ + event_.strike_time, event_.step_length, event_.landed});
  t_ += walker_.params().dt;
  fallen_ = sim::walker_fallen(walker_, task_, s_);
  return r;
}

// ---------------------------------------------------------------------------

WalkerModules pretrain_walker(const WalkerExperimentConfig& c, const WalkerPretraining& p, int seed) {
  std::mt19937_64 data_rng = seed_stream(seed, 0), em_rng = seed_stream(seed, 1);
  std::uniform_real_distribution<double> angle(-p.angle_range, p.angle_range);
  std::uniform_real_distribution<double> stance_rate(-p.stance_rate_range, p.stance_rate_range);
  std::uniform_real_distribution<double> swing_rate(-p.swing_rate_range, p.swing_rate_range);
  std::uniform_real_distribution<double> torque(-c.plant.torque_limit, c.plant.torque_limit);
  std::bernoulli_distribution left(0.5);
  const int steps = std::max(1, static_cast<int>(std::lround(p.episode_seconds / c.plant.dt)));
  const int hold = std::max(1, static_cast<int>(std::lround(p.action_hold / c.plant.dt)));
  PretrainingSamples samples(4);
  std::vector<int> swing;  // each sample's swinging leg (0 left, 1 right), for reward_by_swing / forward_by_swing
  for (int e = 0; e < p.episodes; ++e) {
    sim::WalkerState s;
    s.stance = left(data_rng) ? sim::Leg::left : sim::Leg::right;
    const double a0 = angle(data_rng), a1 = angle(data_rng), r0 = stance_rate(data_rng), r1 = swing_rate(data_rng);
    const int st = s.stance == sim::Leg::left ? 0 : 1;
    s.x[st] = a0;
    s.x[1 - st] = a1;
    s.x[2 + st] = r0;
    s.x[3 - st] = r1;
    // The episode steps through the same plant, reward and fall rule as a walking trial.
    WalkerTrial episode(c.plant, c.task, s);
    if (episode.fallen()) continue;
    samples.start_episode();  // every episode that starts adds at least one sample
    double T = 0.0;
    for (int k = 0; k < steps && !episode.fallen(); ++k) {
      if (k % hold == 0) T = torque(data_rng);
      const Eigen::Vector4d x0 = episode.state().x;
      swing.push_back(episode.swinging() == sim::Leg::left ? 0 : 1);
      const double r = episode.apply(T);
      samples.add(x0, T, r, (episode.state().x - x0) / c.plant.dt);
    }
  }
  const int n = samples.size();
  if (n == 0) throw std::runtime_error("walker pretraining produced no samples (every start had fallen)");

  WalkerModules m;
  m.samples = n;
  m.reward = RewardModuleBank(walker_state_space(), 1, c.reward);
  m.forward = ForwardModuleBank(walker_state_space(), 1, c.forward);
  Eigen::MatrixXd lr, lf;
  m.reward.fit(samples.reward_data(), p.em_iterations, p.restarts, em_rng, &lr);  // Eqs 7-9
  m.forward.fit(samples.forward_data(), p.em_iterations, p.restarts, em_rng, &lf);
  m.reward_by_swing = mean_responsibility_by(lr, swing, 2);
  m.forward_by_swing = mean_responsibility_by(lf, swing, 2);
  m.rl = derive_lqr_modules(m.reward, m.forward, c.lqr);
  return m;
}

// ---------------------------------------------------------------------------

namespace {

void stride_stats(const std::vector<WalkerTrial::Stride>& strides, WalkerTrialRecord& rec) {
  std::vector<double> L;
  for (const auto& s : strides)
    if (s.time > 1.0) L.push_back(s.length);
  rec.strides_after_first_second = static_cast<int>(L.size());
  if (L.empty()) return;
  const MeanStd ms = mean_and_sample_std(L);
  rec.stride_mean = ms.mean;
  rec.stride_cv = ms.mean > 0 ? ms.std / ms.mean : 0.0;
}

}  // namespace

WalkerTrialBook::WalkerTrialBook(int seed, int trial, int K, bool keep_trajectory) : keep_(keep_trajectory) {
  rec_.seed = seed;
  rec_.trial = trial;
  rec_.sum_lambda_c.assign(K, 0.0);
  rec_.sum_lambda_c_left_swing.assign(K, 0.0);
  rec_.sum_lambda_c_right_swing.assign(K, 0.0);
}

void WalkerTrialBook::before(const WalkerTrial& run, const Eigen::Ref<const Eigen::VectorXd>& lc, int top_reward,
                             int top_forward) {
  const int top = argmax(lc);
  if (top_prev_ >= 0 && top != top_prev_) switch_times_.push_back(run.time());
  top_prev_ = top;
  auto& by_swing = run.swinging() == sim::Leg::left ? rec_.sum_lambda_c_left_swing : rec_.sum_lambda_c_right_swing;
  for (Eigen::Index k = 0; k < lc.size(); ++k) {
    rec_.sum_lambda_c[k] += lc[k];
    by_swing[k] += lc[k];
  }
  if (keep_) pending_ = {run.time(), run.state().x, run.state().stance, 0.0, false, lc, top_reward, top_forward};
}

void WalkerTrialBook::after(const WalkerTrial& run, double r) {
  rec_.cumulative_reward += r * run.dt();
  if (!keep_) return;
  pending_.u = run.applied_torque();
  pending_.heel_strike = run.last_event().heel_strike;
  trajectory_.push_back(std::move(pending_));
}

WalkerTrialRecord WalkerTrialBook::finish(const WalkerTrial& run) {
  rec_.steps = run.steps();
  rec_.seconds = run.time();
  rec_.fell = run.fallen();
  stride_stats(run.strides(), rec_);
  rec_.top_switches = static_cast<int>(switch_times_.size());
  for (double ts : switch_times_)
    for (const auto& s : run.strides())
      if (std::abs(ts - s.time) <= 0.05) {
        ++rec_.top_switches_near_contact;
        break;
      }
  return rec_;
}

WalkerSeedResult run_walker_seed(const WalkerExperimentConfig& c, const WalkerPretraining& p, int seed,
                                 const SeedCheckpointing* checkpoints) {
  WalkerSeedResult res;
  res.seed = seed;
  // Resuming: the seed's last checkpoint, read and checked whole before anything is used.
  SeedCheckpoint ckpt(checkpoints, "walker", seed, {"trials", "samples"});
  const std::optional<Checkpoint> resumed = ckpt.resumed(c.trials);
  res.modules = resumed ? restore_walker_modules(*resumed, c) : pretrain_walker(c, p, seed);  // Section 4's pretraining, once
  WalkerAgent agent(c.plant.dt, c.arbiter, res.modules.reward, res.modules.forward, res.modules.rl);
  const int K = agent.rl_modules();
  const WalkerStarts starts = walker_trial_starts(c.plant, c.task, c.trials, seed);
  res.starts = starts.counts;
  std::vector<long long> trial_steps;  // control steps of each trial, for the trial log
  int first_trial = 0;
  if (resumed) {
    const Checkpoint& ck = *resumed;
    const std::string trials_log = seed_log_path(checkpoints->dir, seed, "trials");
    const std::string samples_log = seed_log_path(checkpoints->dir, seed, "samples");
    const auto rows = ckpt.rows(ck, 0, walker_trial_row_width(K));
    if (static_cast<long long>(rows.size()) != ck.header.block)
      ck.fail(trials_log + " holds " + std::to_string(rows.size()) + " trials, the checkpoint " + std::to_string(ck.header.block));
    size_t samples = 0;
    for (size_t i = 0; i < rows.size(); ++i) {
      const WalkerTrialRow t = walker_trial_from_row(rows[i], K, trials_log, i);
      if (t.record.seed != seed || t.record.trial != static_cast<int>(i))
        ck.fail(trials_log + ": row " + std::to_string(i + 1) + " is not trial " + std::to_string(i) + " of seed " + std::to_string(seed));
      res.trials.push_back(t.record);
      res.control_steps += t.control_steps;
      trial_steps.push_back(t.control_steps);
      samples += static_cast<size_t>(t.samples);
    }
    const auto sample_rows = ckpt.rows(ck, 1, walker_sample_row_width(K));
    if (sample_rows.size() != samples)
      ck.fail(samples_log + " holds " + std::to_string(sample_rows.size()) + " samples, its trials " + std::to_string(samples));
    for (size_t i = 0; i < sample_rows.size(); ++i) {
      WalkerSampleRow w = walker_sample_from_row(sample_rows[i], K, samples_log, i);
      if (w.seed != seed || w.index != static_cast<long long>(i)) ck.fail(samples_log + ": row " + std::to_string(i + 1) + " is out of order");
      res.trajectory.push_back(std::move(w.sample));
    }
    agent.restore_learned(ck);
    first_trial = ck.header.block;
    if (first_trial < c.trials) ckpt.continue_logs(ck);
  } else {
    ckpt.start();
  }
  size_t logged = res.trials.size();
  const auto checkpoint = [&](int trials_done) {
    for (; logged < res.trials.size(); ++logged) {
      const long long samples = logged == 0 ? static_cast<long long>(res.trajectory.size()) : 0;
      ckpt.append(0, walker_trial_row({res.trials[logged], trial_steps[logged], samples}));
      for (long long i = 0; i < samples; ++i) ckpt.append(1, walker_sample_row({seed, i, res.trajectory[static_cast<size_t>(i)]}));
    }
    Checkpoint ck;
    put_walker_modules(ck, res.modules);
    agent.save_learned(ck);
    ckpt.write(std::move(ck), trials_done);
  };
  for (int trial = first_trial; trial < c.trials; ++trial) {
    const long long steps_before = res.control_steps;
    WalkerTrial run(c.plant, c.task, starts.states[trial]);
    agent.begin_trial();
    WalkerTrialBook book(seed, trial, agent.rl_modules(), trial == 0);
    WalkerObservation obs;
    obs.u_prev.resize(1);
    while (true) {
      obs.x = run.state().x;
      obs.wants_action = !run.done();
      const double u = agent.step(obs);
      if (!obs.wants_action) break;
      book.before(run, agent.rl_responsibility(), argmax(agent.reward_responsibility()),
                  argmax(agent.forward_responsibility()));
      obs.x_prev = run.state().x;
      obs.r_prev = run.apply(u);
      obs.u_prev[0] = run.applied_torque();
      obs.has_transition = true;
      book.after(run, obs.r_prev);
      ++res.control_steps;
    }
    res.trials.push_back(book.finish(run));
    if (trial == 0) res.trajectory = std::move(book.trajectory());
    trial_steps.push_back(res.control_steps - steps_before);
    if (ckpt.due(trial + 1, trial + 1 == c.trials)) checkpoint(trial + 1);
  }
  return res;
}

namespace {

/// The plant's equations of `stance` linearised at (x0, T0) by central
/// differences: xdot ~ A x + B T + c.
AffineModel linearise(const sim::Walker& walker, const Eigen::Vector4d& x0, sim::Leg stance, double T0) {
  AffineModel m{Eigen::MatrixXd(4, 4), Eigen::MatrixXd(4, 1), Eigen::VectorXd(4)};
  const double h = 1e-6;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector4d d = Eigen::Vector4d::Unit(i) * h;
    m.A.col(i) = (walker.derivative(x0 + d, stance, T0) - walker.derivative(x0 - d, stance, T0)) / (2 * h);
  }
  m.B.col(0) = (walker.derivative(x0, stance, T0 + h) - walker.derivative(x0, stance, T0 - h)) / (2 * h);
  m.c = walker.derivative(x0, stance, T0) - m.A * x0;
  if (T0 != 0.0) m.c -= m.B.col(0) * T0;
  return m;
}

/// Eqs 35-36 of the phase with `stance` on the ground (the other leg swings),
/// as a QuadraticReward; goal: the phase's goal posture.
QuadraticReward phase_reward(const WalkerExperimentConfig& c, sim::Leg stance, Eigen::Vector4d& goal) {
  const int st = stance == sim::Leg::left ? 0 : 1;
  goal = Eigen::Vector4d::Zero();
  goal[st] = c.task.stance_goal;
  goal[1 - st] = c.task.swing_goal;
  QuadraticReward r;
  r.Q = Eigen::MatrixXd::Zero(4, 4);
  r.Q(0, 0) = r.Q(1, 1) = 1.0;
  r.Q = psd_projection(r.Q, c.lqr.q_floor);
  r.q = r.Q * goal;
  r.r0 = -goal.dot(r.Q * goal);
  r.action_cost = c.task.action_cost;
  return r;
}

/// Action cost of the holding LQR (ours, not Eqs 35-36's 0.1): gentler gains
/// that saturate less in the 0.01 N m margin (held 10 s in 19 of 20 trials
/// against 11 of 20 with 0.1, in a throwaway probe of both).
constexpr double kStandActionCost = 10.0;

/// The standing controller's trials: from the balance posture with the angles
/// perturbed by U[-0.25, 0.25] deg and the rates by U[-0.025, 0.025] rad/s
/// (seed stream 2). Its basin is small: the holding torque leaves 20% of the
/// limit to correct with.
WalkerSeedResult run_walker_stand_seed(const WalkerExperimentConfig& c, int seed) {
  const sim::Walker walker(c.plant);
  const WalkerStandPosture stand = walker_stand_posture(c.plant, c.task, kStandTorqueShare);
  // Deviation form about the balance posture: d xdot = A dx + B dT, reward
  // -dx^T Q dx - 1/2 c dT^2 with Eqs 35-36's weights on the angles. The trial
  // itself is rated by Eqs 35-36 as every other (WalkerTrial::apply).
  AffineModel m = linearise(walker, stand.x, sim::Leg::left, stand.torque);
  m.c.setZero();
  QuadraticReward r;
  r.Q = Eigen::MatrixXd::Zero(4, 4);
  r.Q(0, 0) = r.Q(1, 1) = 1.0;
  r.Q = psd_projection(r.Q, c.lqr.q_floor);
  r.q = Eigen::VectorXd::Zero(4);
  r.action_cost = kStandActionCost;
  const QuadraticValue V = solve_discounted_lqr(m, r, c.lqr.tau);
  WalkerSeedResult res;
  res.seed = seed;
  std::mt19937_64 rng = seed_stream(seed, 2);
  std::uniform_real_distribution<double> angle(-0.25 * kDeg, 0.25 * kDeg), rate(-0.025, 0.025);
  for (int trial = 0; trial < c.trials; ++trial) {
    sim::WalkerState start;
    start.stance = sim::Leg::left;
    for (int i = 0; i < 2; ++i) start.x[i] = stand.x[i] + angle(rng);
    for (int i = 2; i < 4; ++i) start.x[i] = rate(rng);
    WalkerTrial run(c.plant, c.task, start);
    WalkerTrialBook book(seed, trial, 1, false);
    while (!run.done()) {
      const Eigen::Vector4d dx = run.state().x - stand.x;
      const double u = stand.torque - (2.0 / kStandActionCost) * (m.B.transpose() * (V.P * dx))(0);  // Eq 28
      book.before(run, Eigen::VectorXd::Ones(1), 0, 0);
      book.after(run, run.apply(u));
      ++res.control_steps;
    }
    res.trials.push_back(book.finish(run));
  }
  return res;
}

}  // namespace

WalkerStandPosture walker_stand_posture(const sim::WalkerParams& plant, const sim::WalkerTaskParams& task,
                                        double torque_share) {
  // Static balance on the left foot (Lagrange's equations at rest, walker.cpp):
  // the swing leg held by T = g m b sin(theta_R), and the whole robot's centre
  // of mass above the foot: (m a + (m_H + m) l) sin(theta_L) = m b sin(theta_R).
  const double m = plant.leg_mass, l = plant.leg_length, b = plant.com_from_hip, a = l - b, g = plant.gravity;
  const double ratio = m * b / (m * a + (plant.hip_mass + m) * l);
  WalkerStandPosture best;
  best.posture_error = std::numeric_limits<double>::infinity();
  for (int i = -9000; i <= 9000; ++i) {  // theta_R over [-90, 90] deg in 0.01 deg
    const double w = i * 0.01 * kDeg, T = g * m * b * std::sin(w);
    if (std::abs(T) > torque_share * plant.torque_limit) continue;
    const double s = std::asin(ratio * std::sin(w));
    const double e = (s - task.stance_goal) * (s - task.stance_goal) + (w - task.swing_goal) * (w - task.swing_goal);
    if (e < best.posture_error) {
      best.posture_error = e;
      best.x = Eigen::Vector4d(s, w, 0.0, 0.0);
      best.torque = T;
    }
  }
  return best;
}

WalkerSeedResult run_walker_oracle_seed(const WalkerExperimentConfig& c, int seed, OracleLinearization at) {
  if (at == OracleLinearization::stand) return run_walker_stand_seed(c, seed);
  const sim::Walker walker(c.plant);
  std::vector<LqrModule> modules;  // every_step: none, derived at every step below
  for (sim::Leg stance : {sim::Leg::left, sim::Leg::right}) {
    if (at == OracleLinearization::every_step) break;
    const int st = stance == sim::Leg::left ? 0 : 1;
    Eigen::Vector4d goal;
    const QuadraticReward r = phase_reward(c, stance, goal);  // Eqs 35-36 of the phase in which the other leg swings
    const Eigen::Vector4d x0 = at == OracleLinearization::goal ? goal : Eigen::Vector4d::Zero();
    const AffineModel m = linearise(walker, x0, stance, 0.0);
    modules.push_back({0, st, solve_discounted_lqr(m, r, module_tau(c.lqr, m.A)), m.B});
  }
  LqrModuleBank rl(std::move(modules), c.lqr.tau, c.lqr.action_cost, c.lqr.action_limit);
  WalkerSeedResult res;
  res.seed = seed;
  const WalkerStarts starts = walker_trial_starts(c.plant, c.task, c.trials, seed);
  res.starts = starts.counts;
  for (int trial = 0; trial < c.trials; ++trial) {
    WalkerTrial run(c.plant, c.task, starts.states[trial]);
    WalkerTrialBook book(seed, trial, 2, false);
    while (!run.done()) {
      const int k = run.state().stance == sim::Leg::left ? 0 : 1;
      double u = 0.0;
      if (at == OracleLinearization::every_step) {
        // The true model linearised at this state, the LQR solved anew (Eq 28 of it).
        const Eigen::Vector4d& x = run.state().x;
        Eigen::Vector4d goal;
        const QuadraticReward r = phase_reward(c, run.state().stance, goal);
        const AffineModel m = linearise(walker, x, run.state().stance, 0.0);
        QuadraticValue V;
        try {
          V = solve_discounted_lqr(m, r, module_tau(c.lqr, m.A));
        } catch (const LqrError& e) {
          throw LqrError("oracle re-linearised at step " + std::to_string(res.control_steps) + " of trial " +
                         std::to_string(trial) + ": " + e.what());
        }
        u = greedy_action(V.gradient(x), m.B, c.lqr.action_cost, c.lqr.action_limit)[0];  // Eq 28
      } else {
        u = rl.greedy_actions(run.state().x)(0, k);  // Eq 28 of the true phase's module
      }
      book.before(run, Eigen::Vector2d::Unit(k), 0, k);
      book.after(run, run.apply(u));
      ++res.control_steps;
    }
    res.trials.push_back(book.finish(run));
  }
  return res;
}

int modules_carrying(const std::vector<double>& sum_lambda, double share) {
  std::vector<double> v = sum_lambda;
  std::sort(v.begin(), v.end(), std::greater<>());
  double total = 0;
  for (double x : v) total += x;
  if (total <= 0) return 0;
  double acc = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    acc += v[i];
    if (acc >= share * total - 1e-12) return static_cast<int>(i + 1);
  }
  return static_cast<int>(v.size());
}

namespace {
int median(std::vector<int> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

WalkerSummary summarize_walker(const std::vector<WalkerSeedResult>& seeds) {
  WalkerSummary s;
  s.seeds = static_cast<int>(seeds.size());
  std::vector<int> left, right;
  int cv_trials = 0, switches = 0, near = 0;
  s.min_steps = seeds.empty() ? 0 : 1 << 30;
  for (const auto& seed : seeds) {
    s.control_steps += seed.control_steps;
    s.starts.draws += seed.starts.draws;
    s.starts.draws_feasible += seed.starts.draws_feasible;
    s.starts.draws_zero_torque += seed.starts.draws_zero_torque;
    s.starts.draws_bang_bang += seed.starts.draws_bang_bang;
    s.starts.starts += seed.starts.starts;
    s.starts.starts_feasible += seed.starts.starts_feasible;
    s.starts.starts_zero_torque += seed.starts.starts_zero_torque;
    std::vector<double> sum, sl, sr;
    for (const auto& t : seed.trials) {
      ++s.trials;
      const double rate = t.seconds > 0 ? t.cumulative_reward / t.seconds : 0.0;
      s.reward_rate += rate;
      if (!t.fell) {
        ++s.trials_no_fall;
        s.reward_rate_no_fall += rate;
      }
      s.mean_steps += t.steps;
      s.min_steps = std::min(s.min_steps, t.steps);
      s.falls += t.fell ? 1 : 0;
      if (sum.empty()) {
        sum.assign(t.sum_lambda_c.size(), 0.0);
        sl = sum;
        sr = sum;
      }
      for (size_t k = 0; k < sum.size(); ++k) {
        sum[k] += t.sum_lambda_c[k];
        sl[k] += t.sum_lambda_c_left_swing[k];
        sr[k] += t.sum_lambda_c_right_swing[k];
      }
      if (t.strides_after_first_second >= 2) {
        ++cv_trials;
        s.stride_cv += t.stride_cv;
        s.stride_cv_max = std::max(s.stride_cv_max, t.stride_cv);
      }
      switches += t.top_switches;
      near += t.top_switches_near_contact;
    }
    s.rl_modules_used_95_per_seed.push_back(modules_carrying(sum, 0.95));
    left.push_back(modules_carrying(sl, 0.95));
    right.push_back(modules_carrying(sr, 0.95));
  }
  if (s.trials) s.mean_steps /= s.trials;
  s.reward_rate = s.trials ? s.reward_rate / s.trials : std::numeric_limits<double>::quiet_NaN();
  s.reward_rate_no_fall = s.trials_no_fall ? s.reward_rate_no_fall / s.trials_no_fall : std::numeric_limits<double>::quiet_NaN();
  if (cv_trials) s.stride_cv /= cv_trials;
  else s.stride_cv = std::numeric_limits<double>::quiet_NaN();
  s.rl_modules_used_95 = median(s.rl_modules_used_95_per_seed);
  s.rl_modules_used_95_left = median(left);
  s.rl_modules_used_95_right = median(right);
  s.top_switch_near_contact = switches ? static_cast<double>(near) / switches : 0.0;
  return s;
}

void write_walker_outputs(const std::string& dir_name, const WalkerExperimentConfig& c,
                          const std::vector<WalkerSeedResult>& seeds, const WalkerSummary& s) {
  const std::filesystem::path dir(dir_name);
  std::filesystem::create_directories(dir);
  const bool oracle = s.controller != "mosaic-mr";
  const int K = seeds.empty() || seeds.front().trials.empty() ? 0 : static_cast<int>(seeds.front().trials.front().sum_lambda_c.size());
  const int F = oracle || seeds.empty() ? 1 : seeds.front().modules.forward.modules();
  auto label = [&](int k) {
    if (oracle) return std::string(k == 0 ? "oracle-left-stance" : "oracle-right-stance");
    return lqr_module_label(k % F, k / F);
  };

  AtomicFile trials(dir / "trials.csv");
  trials.out() << "seed,trial,steps,seconds,fell,stride_mean,stride_cv,strides_after_1s,cumulative_reward,top_module,"
                  "modules_95,top_switches,top_switches_near_contact\n";
  for (const auto& seed : seeds)
    for (const auto& t : seed.trials) {
      int top = 0;
      for (int k = 1; k < K; ++k)
        if (t.sum_lambda_c[k] > t.sum_lambda_c[top]) top = k;
      trials.out() << t.seed << ',' << t.trial << ',' << t.steps << ',' << t.seconds << ',' << (t.fell ? 1 : 0) << ','
                   << t.stride_mean << ',' << t.stride_cv << ',' << t.strides_after_first_second << ','
                   << t.cumulative_reward << ',' << label(top) << ',' << modules_carrying(t.sum_lambda_c, 0.95) << ','
                   << t.top_switches << ',' << t.top_switches_near_contact << '\n';
    }

  // An oracle run has no learned modules: no trajectory.csv or modules.json.
  std::optional<AtomicFile> traj_file, modules_file;
  if (!oracle) {
    AtomicFile& traj = traj_file.emplace(dir / "trajectory.csv");
    AtomicFile& modules = modules_file.emplace(dir / "modules.json");
    traj.out() << "seed,time,theta_L,theta_R,theta_L_dot,theta_R_dot,contact,torque,heel_strike,top_reward,top_forward";
    for (int k = 0; k < K; ++k) traj.out() << ",lambda_c_" << label(k);
    traj.out() << '\n';
    for (const auto& seed : seeds)
      for (const auto& r : seed.trajectory) {
        traj.out() << seed.seed << ',' << r.time << ',' << r.x[0] << ',' << r.x[1] << ',' << r.x[2] << ',' << r.x[3] << ','
                   << sim::name(r.stance) << ',' << r.u << ',' << (r.heel_strike ? 1 : 0) << ',' << r.top_reward + 1 << ','
                   << r.top_forward + 1;
        for (int k = 0; k < K; ++k) traj.out() << ',' << r.lambda_c[k];
        traj.out() << '\n';
      }

    modules.out() << "{\"seeds\": [";
    for (size_t i = 0; i < seeds.size(); ++i) {
      const WalkerModules& m = seeds[i].modules;
      modules.out() << (i ? ", " : "") << "{\"seed\": " << seeds[i].seed << ", \"samples\": " << m.samples
                    << ", \"reward_by_swing\": " << json_matrix(m.reward_by_swing)
                    << ", \"forward_by_swing\": " << json_matrix(m.forward_by_swing) << ", \"reward_modules\": [";
      for (int j = 0; j < m.reward.modules(); ++j) {
        const QuadraticReward q = quadratic_reward(m.reward, j, c.task.action_cost);
        modules.out() << (j ? ", " : "") << "{\"Q\": " << json_matrix(q.Q) << ", \"q\": " << json_vector(q.q)
                      << ", \"r0\": " << json_number(q.r0) << "}";
      }
      modules.out() << "], \"forward_modules\": [";
      for (int f = 0; f < m.forward.modules(); ++f) {
        const AffineModel a = affine_model(m.forward, f);
        modules.out() << (f ? ", " : "") << "{\"A\": " << json_matrix(a.A) << ", \"B\": " << json_matrix(a.B)
                      << ", \"c\": " << json_vector(a.c) << ", \"centre\": " << json_vector(m.forward.bank().spatial(f).centre())
                      << "}";
      }
      modules.out() << "], \"rl_modules\": [";
      for (int k = 0; k < m.rl.modules(); ++k) {
        const LqrModule& l = m.rl.module(k);
        modules.out() << (k ? ", " : "") << "{\"label\": " << json_string(label(k)) << ", \"P\": " << json_matrix(l.value.P)
                      << ", \"p\": " << json_vector(l.value.p) << ", \"v\": " << json_number(l.value.v) << "}";
      }
      modules.out() << "]}";
    }
    modules.out() << "]}\n";
  }

  AtomicFile summary(dir / "summary.json");
  auto fraction = [](int a, int b) { return b > 0 ? static_cast<double>(a) / b : std::numeric_limits<double>::quiet_NaN(); };
  auto ints = [](const std::vector<int>& v) {
    std::string o = "[";
    for (size_t i = 0; i < v.size(); ++i) o += (i ? ", " : "") + std::to_string(v[i]);
    return o + "]";
  };
  summary.out() << "{\"task\": \"walker\", \"controller\": " << json_string(s.controller) << ", \"seeds\": " << s.seeds << ", \"trials\": " << s.trials
                << ", \"mean_steps\": " << json_number(s.mean_steps) << ", \"min_steps\": " << s.min_steps
                << ", \"falls\": " << s.falls << ", \"rl_modules_used_95\": " << s.rl_modules_used_95
                << ", \"rl_modules_used_95_per_seed\": " << ints(s.rl_modules_used_95_per_seed)
                << ", \"rl_modules_used_95_left_swing\": " << s.rl_modules_used_95_left
                << ", \"rl_modules_used_95_right_swing\": " << s.rl_modules_used_95_right
                << ", \"stride_cv\": " << json_number(s.stride_cv) << ", \"stride_cv_max\": " << json_number(s.stride_cv_max)
                << ", \"top_switch_near_contact\": " << json_number(s.top_switch_near_contact)
                << ", \"trial_seconds\": " << json_number(c.task.trial_seconds) << ", \"tau\": " << json_number(c.lqr.tau)
                << ", \"tau_rule\": " << json_string(c.lqr.tau_rule == LqrDerivation::TauRule::shared ? "shared" : "unstable_rate")
                << ", \"kappa\": " << json_number(c.lqr.kappa)
                << ", \"start_distribution\": "
                << json_string(c.task.start_distribution == sim::WalkerTaskParams::StartDistribution::feasible ? "feasible" : "shipped")
                << ", \"feasibility_switches\": " << c.task.feasibility_switches
                << ", \"start_draws\": " << s.starts.draws << ", \"start_draws_feasible\": " << s.starts.draws_feasible
                << ", \"start_draws_zero_torque\": " << s.starts.draws_zero_torque
                << ", \"start_draws_bang_bang\": " << s.starts.draws_bang_bang
                << ", \"shipped_starts_feasible_fraction\": " << json_number(fraction(s.starts.draws_feasible, s.starts.draws))
                << ", \"shipped_starts_zero_torque_fraction\": " << json_number(fraction(s.starts.draws_zero_torque, s.starts.draws))
                << ", \"trial_starts_feasible_fraction\": " << json_number(fraction(s.starts.starts_feasible, s.starts.starts))
                << ", \"trial_starts_zero_torque_fraction\": " << json_number(fraction(s.starts.starts_zero_torque, s.starts.starts))
                << ", \"reward_rate\": " << json_number(s.reward_rate) << ", \"trials_no_fall\": " << s.trials_no_fall
                << ", \"reward_rate_no_fall\": " << json_number(s.reward_rate_no_fall)
                << ", \"control_steps\": " << s.control_steps << ", \"deadline_misses\": " << s.deadline_misses << ", \"wall_seconds\": " << json_number(s.wall_seconds)
                << ", \"peak_rss_mb\": " << json_number(s.peak_rss_mb) << ", \"config\": " << json_string(c.source) << "}\n";
  trials.commit();
  if (traj_file) traj_file->commit();
  if (modules_file) modules_file->commit();
  summary.commit();
}

}  // namespace mosaic
