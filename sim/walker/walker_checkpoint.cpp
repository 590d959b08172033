#include "walker_checkpoint.hpp"

#include <cmath>
#include <cstdio>

namespace mosaic {

std::string walker_checkpoint_key(const std::string& config_path, const WalkerExperimentConfig& c, bool quick) {
  const auto hex = [](double v) {
    char b[64];
    std::snprintf(b, sizeof b, "%a", v);
    return std::string(b);
  };
  return checkpoint_key({"walker", file_bytes(config_path), quick ? "quick" : "full", std::to_string(c.trials), hex(c.lqr.tau),
                         c.lqr.tau_rule == LqrDerivation::TauRule::shared ? "shared" : "unstable_rate", hex(c.lqr.kappa),
                         c.task.start_distribution == sim::WalkerTaskParams::StartDistribution::feasible ? "feasible" : "shipped",
                         std::to_string(c.task.feasibility_switches)});
}

void put_walker_modules(Checkpoint& c, const WalkerModules& m) {
  put_bank(c, "pretrained.reward", m.reward.bank());
  put_bank(c, "pretrained.forward", m.forward.bank());
  c.put_matrix("pretrained.reward_by_swing", m.reward_by_swing);
  c.put_matrix("pretrained.forward_by_swing", m.forward_by_swing);
  c.put_integer("pretrained.samples", m.samples);
}

WalkerModules restore_walker_modules(const Checkpoint& c, const WalkerExperimentConfig& config) {
  WalkerModules m;
  m.reward = RewardModuleBank(walker_state_space(), 1, config.reward);
  m.forward = ForwardModuleBank(walker_state_space(), 1, config.forward);
  restore_bank(c, "pretrained.reward", m.reward.bank_for_test());
  restore_bank(c, "pretrained.forward", m.forward.bank_for_test());
  m.reward_by_swing = c.matrix("pretrained.reward_by_swing", 2, m.reward.modules());
  m.forward_by_swing = c.matrix("pretrained.forward_by_swing", 2, m.forward.modules());
  const long long samples = c.integer("pretrained.samples");
  if (samples < 1 || samples > (1ll << 31) - 1) c.fail("pretrained.samples: " + std::to_string(samples) + " is out of range");
  m.samples = static_cast<int>(samples);
  try {
    m.rl = derive_lqr_modules(m.reward, m.forward, config.lqr);
  } catch (const LqrError& e) {
    c.fail(std::string("its reward and forward modules give no LQR modules: ") + e.what());
  }
  return m;
}

namespace {

/// Reads whole numbers out of a row, naming the row and field when one does not fit.
struct RowReader {
  const std::vector<double>& row;
  const std::string& source;
  size_t index;
  [[noreturn]] void fail(const std::string& what) const {
    throw CheckpointError(source + ": row " + std::to_string(index + 1) + ": " + what);
  }
  long long count(size_t i, const char* what, double lo, double hi) const {
    const double v = row[i];
    if (v != std::floor(v) || v < lo || v > hi) fail(std::string(what) + " " + std::to_string(v) + " is not a count in range");
    return static_cast<long long>(v);
  }
  void width(size_t expected) const {
    if (row.size() != expected) fail(std::to_string(row.size()) + " values, expected " + std::to_string(expected));
  }
};

}  // namespace

std::vector<double> walker_trial_row(const WalkerTrialRow& t) {
  const WalkerTrialRecord& r = t.record;
  std::vector<double> v{static_cast<double>(r.seed), static_cast<double>(r.trial), static_cast<double>(r.steps), r.seconds,
                        r.fell ? 1.0 : 0.0, r.stride_mean, r.stride_cv, static_cast<double>(r.strides_after_first_second),
                        r.cumulative_reward, static_cast<double>(r.top_switches), static_cast<double>(r.top_switches_near_contact),
                        static_cast<double>(t.control_steps), static_cast<double>(t.samples)};
  for (const auto* part : {&r.sum_lambda_c, &r.sum_lambda_c_left_swing, &r.sum_lambda_c_right_swing})
    v.insert(v.end(), part->begin(), part->end());
  return v;
}

WalkerTrialRow walker_trial_from_row(const std::vector<double>& row, int K, const std::string& source, size_t index) {
  const RowReader in{row, source, index};
  in.width(walker_trial_row_width(K));
  WalkerTrialRow t;
  WalkerTrialRecord& r = t.record;
  r.seed = static_cast<int>(in.count(0, "seed", 0, 2e9));
  r.trial = static_cast<int>(in.count(1, "trial", 0, 1e6));
  r.steps = static_cast<int>(in.count(2, "steps", 0, 1e9));
  r.seconds = row[3];
  r.fell = in.count(4, "fell", 0, 1) == 1;
  r.stride_mean = row[5];
  r.stride_cv = row[6];
  r.strides_after_first_second = static_cast<int>(in.count(7, "strides", 0, 1e9));
  r.cumulative_reward = row[8];
  r.top_switches = static_cast<int>(in.count(9, "top switches", 0, 1e9));
  r.top_switches_near_contact = static_cast<int>(in.count(10, "top switches near contact", 0, 1e9));
  t.control_steps = in.count(11, "control steps", 0, 1e12);
  t.samples = in.count(12, "samples", 0, 1e9);
  const auto part = [&](size_t k) { return std::vector<double>(row.begin() + 13 + k * K, row.begin() + 13 + (k + 1) * K); };
  r.sum_lambda_c = part(0);
  r.sum_lambda_c_left_swing = part(1);
  r.sum_lambda_c_right_swing = part(2);
  return t;
}

std::vector<double> walker_sample_row(const WalkerSampleRow& s) {
  const WalkerSample& w = s.sample;
  std::vector<double> v{static_cast<double>(s.seed), static_cast<double>(s.index), w.time, w.x[0], w.x[1], w.x[2], w.x[3],
                        w.stance == sim::Leg::left ? 0.0 : 1.0, w.u, w.heel_strike ? 1.0 : 0.0,
                        static_cast<double>(w.top_reward), static_cast<double>(w.top_forward)};
  v.insert(v.end(), w.lambda_c.data(), w.lambda_c.data() + w.lambda_c.size());
  return v;
}

WalkerSampleRow walker_sample_from_row(const std::vector<double>& row, int K, const std::string& source, size_t index) {
  const RowReader in{row, source, index};
  in.width(walker_sample_row_width(K));
  WalkerSampleRow s;
  s.seed = static_cast<int>(in.count(0, "seed", 0, 2e9));
  s.index = in.count(1, "sample index", 0, 1e9);
  WalkerSample& w = s.sample;
  w.time = row[2];
  w.x = Eigen::Vector4d(row[3], row[4], row[5], row[6]);
  w.stance = in.count(7, "stance", 0, 1) == 0 ? sim::Leg::left : sim::Leg::right;
  w.u = row[8];
  w.heel_strike = in.count(9, "heel strike", 0, 1) == 1;
  w.top_reward = static_cast<int>(in.count(10, "top reward module", 0, 1e6));
  w.top_forward = static_cast<int>(in.count(11, "top forward module", 0, 1e6));
  w.lambda_c = Eigen::Map<const Eigen::VectorXd>(row.data() + 12, K);
  return s;
}

}  // namespace mosaic
