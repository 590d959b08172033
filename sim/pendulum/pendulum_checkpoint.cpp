#include "pendulum_checkpoint.hpp"

#include <cmath>
#include <cstdio>

namespace mosaic {

std::string pendulum_checkpoint_key(const std::string& config_path, Algorithm algorithm, double tau, bool quick) {
  char tau_hex[64];
  std::snprintf(tau_hex, sizeof tau_hex, "%a", tau);
  return checkpoint_key({"pendulum", file_bytes(config_path), name(algorithm), tau_hex, quick ? "quick" : "full"});
}

void put_pretrained(Checkpoint& c, const PretrainedModules& m) {
  put_bank(c, "pretrained.reward", m.reward.bank());
  put_bank(c, "pretrained.forward", m.forward.bank());
  c.put_matrix("pretrained.reward_responsibility", m.reward_responsibility);
  c.put_matrix("pretrained.forward_responsibility", m.forward_responsibility);
  c.put_matrix("pretrained.log_evidence", Eigen::Vector2d(m.reward_log_evidence, m.forward_log_evidence));
  c.put_integer("pretrained.samples", m.samples);
}

void restore_pretrained(const Checkpoint& c, PretrainedModules& m) {
  LocalModelBank reward = m.reward.bank(), forward = m.forward.bank();
  restore_bank(c, "pretrained.reward", reward);
  restore_bank(c, "pretrained.forward", forward);
  const Eigen::MatrixXd& lr = c.matrix("pretrained.reward_responsibility", 2, m.reward.modules());
  const Eigen::MatrixXd& lf = c.matrix("pretrained.forward_responsibility", 2, m.forward.modules());
  const Eigen::MatrixXd& ev = c.matrix("pretrained.log_evidence", 2, 1);
  const long long samples = c.integer("pretrained.samples");
  if (samples < 0 || samples > (1ll << 31) - 1) c.fail("pretrained.samples: " + std::to_string(samples) + " is out of range");
  m.reward.bank_for_test() = std::move(reward);
  m.forward.bank_for_test() = std::move(forward);
  m.reward_responsibility = lr;
  m.forward_responsibility = lf;
  m.reward_log_evidence = ev(0, 0);
  m.forward_log_evidence = ev(1, 0);
  m.samples = static_cast<int>(samples);
}

std::vector<double> trial_row(const TrialRecord& t) {
  std::vector<double> r{static_cast<double>(t.seed), static_cast<double>(t.block), static_cast<double>(t.trial),
                        static_cast<double>(static_cast<int>(t.sub_environment)), t.cumulative_reward,
                        t.over_rotated ? 1.0 : 0.0, static_cast<double>(t.steps)};
  r.insert(r.end(), t.mean_lambda_c.begin(), t.mean_lambda_c.end());
  r.insert(r.end(), t.mean_td2.begin(), t.mean_td2.end());
  return r;
}

TrialRecord trial_from_row(const std::vector<double>& row, int K, const std::string& source, size_t index) {
  const auto fail = [&](const std::string& what) {
    throw CheckpointError(source + ": row " + std::to_string(index + 1) + ": " + what);
  };
  if (row.size() != trial_row_width(K)) fail(std::to_string(row.size()) + " values, expected " + std::to_string(trial_row_width(K)));
  const auto count = [&](double v, const char* what, double lo, double hi) {
    if (v != std::floor(v) || v < lo || v > hi) fail(std::string(what) + " " + std::to_string(v) + " is not a count in range");
    return static_cast<int>(v);
  };
  TrialRecord t;
  t.seed = count(row[0], "seed", 0, 2e9);
  t.block = count(row[1], "block", 1, 1e6);
  t.trial = count(row[2], "trial", 1, 1e6);
  t.sub_environment = static_cast<sim::SubEnvironment>(count(row[3], "sub-environment", 0, sim::kSubEnvironments - 1));
  t.cumulative_reward = row[4];
  t.over_rotated = count(row[5], "over-rotated", 0, 1) == 1;
  t.steps = count(row[6], "steps", 0, 1e9);
  t.mean_lambda_c.assign(row.begin() + 7, row.begin() + 7 + K);
  t.mean_td2.assign(row.begin() + 7 + K, row.end());
  return t;
}

}  // namespace mosaic
