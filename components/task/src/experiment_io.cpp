#include "mosaic/task/experiment_io.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace mosaic {

AtomicFile::AtomicFile(std::filesystem::path path)
    : path_(std::move(path)),
      tmp_(path_.parent_path() / ("." + path_.filename().string() + ".tmp." + std::to_string(::getpid()))) {
  out_.open(tmp_);
  if (!out_) throw std::runtime_error("cannot write " + tmp_.string());
  out_ << std::setprecision(17);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void AtomicFile::commit() {
  out_.close();
  if (!out_) throw std::runtime_error("writing " + tmp_.string() + " failed");
  std::filesystem::rename(tmp_, path_);
  committed_ = true;
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream o;
  o << std::setprecision(12) << v;
  return o.str();
}

std::string json_vector(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json_number(v[i]);
  return s + "]";
}

std::string json_matrix(const Eigen::MatrixXd& m) {
  std::string s = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) s += (r ? ", " : "") + json_vector(m.row(r).transpose());
  return s + "]";
}

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') o += '\\';
    o += ch;
  }
  return o + "\"";
}

double peak_rss_mb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0.0;
}

MeanStd mean_and_sample_std(const std::vector<double>& v) {
  double m = 0;
  for (double e : v) m += e;
  m /= static_cast<double>(std::max<size_t>(1, v.size()));
  double var = 0;
  for (double e : v) var += (e - m) * (e - m);
  return {m, v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0.0};
}

void read_bank(YamlMap m, LocalModelBankParams& b) {
  m.integer("count", b.modules, positive_up_to(kMaxModules));
  m.number("variance", b.responsibility.variance, positive);
  m.number("alpha", b.responsibility.alpha, open_unit);
  m.number("min_spatial_variance", b.min_spatial_variance, positive);
  m.number("ridge", b.ridge, non_negative);
  m.number("online_learning_rate", b.online_learning_rate, [](double v) { return v >= 0 && v < 1 ? "" : "must lie in [0, 1)"; });
  const int modules = b.modules;
  m.integer("episode_groups", b.episode_groups, [modules](int v) {
    return v == 0 || (v >= 2 && v <= modules && modules % v == 0) ? "" : "must be 0 (off) or at least 2 and divide count";
  });
  m.finish();
}

void read_experiment_head(YamlMap& top, const std::string& expected, int& seeds, int& first_seed) {
  std::string task = expected;
  top.string("task", task);
  if (task != expected) top.fail("task", "this file is for the '" + task + "' task, expected '" + expected + "'");
  top.integer("seeds", seeds, positive_up_to(kMaxFileSeeds));
  top.integer("first_seed", first_seed, [](int v) { return v >= 0 && v <= 1000000000 ? "" : "must lie in [0, 1000000000]"; });
}

void read_arbiter(YamlMap m, ArbiterParams& a) {
  m.number("variance", a.responsibility.variance, positive);
  m.number("alpha", a.responsibility.alpha, open_unit);
  m.boolean("selection_frequency_prior", a.selection_frequency_prior);
  m.number("frequency_pseudo_count", a.frequency_pseudo_count, positive);
  m.boolean("reset_each_trial", a.reset_each_trial);
  // Readings of Eq 24 (README, Section 3.2 "Module specialisation"); absent: the equation as written.
  std::string low_pass = a.responsibility.low_pass == ResponsibilityParams::LowPass::normalised ? "normalised" : "leaky_sum";
  m.string("low_pass", low_pass);
  if (low_pass == "leaky_sum")
    a.responsibility.low_pass = ResponsibilityParams::LowPass::leaky_sum;
  else if (low_pass == "normalised")
    a.responsibility.low_pass = ResponsibilityParams::LowPass::normalised;
  else
    m.fail("low_pass", "expected leaky_sum or normalised, got '" + low_pass + "'");
  m.boolean("alpha_per_step", a.responsibility.alpha_per_step);
  m.number("prior_power", a.prior_power, positive);
  m.finish();
}

}  // namespace mosaic
