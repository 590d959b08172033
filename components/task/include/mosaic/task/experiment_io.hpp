// What the experiment runners (pendulum, walker) share for their files:
// atomic output files, JSON number formatting, and the YAML block of a module
// bank.
#pragma once

#include <Eigen/Dense>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "mosaic/core/arbiter.hpp"
#include "mosaic/core/local_model_bank.hpp"
#include "mosaic/task/yaml_reader.hpp"

namespace mosaic {

/// A file written beside its final name and renamed into place on commit(),
/// so an interrupted run leaves no partial file; destroyed uncommitted, the
/// temporary file is removed. Doubles are written with 17 digits.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  std::ofstream& out() { return out_; }
  void commit();

 private:
  std::filesystem::path path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

/// 12 significant digits; null for NaN and infinities.
std::string json_number(double v);
std::string json_vector(const Eigen::VectorXd& v);
/// One JSON array per row.
std::string json_matrix(const Eigen::MatrixXd& m);
std::string json_string(const std::string& s);

/// Peak resident set size of this process (VmHWM) [MB].
double peak_rss_mb();

/// Mean and sample standard deviation (divisor n - 1) of `v`; the deviation
/// is 0 for fewer than two values and both are 0 for none.
struct MeanStd {
  double mean = 0.0, std = 0.0;
};
MeanStd mean_and_sample_std(const std::vector<double>& v);

/// Reads a bank's block (count, variance, alpha, min_spatial_variance, ridge,
/// online_learning_rate) strictly; finishes the map.
void read_bank(YamlMap m, LocalModelBankParams& b);

/// Reads the head every experiment file shares: `task` (absent means
/// `expected`; a file for another task is an error naming both), `seeds` and
/// `first_seed`.
void read_experiment_head(YamlMap& top, const std::string& expected, int& seeds, int& first_seed);

/// Reads the arbiter block (variance, alpha, selection_frequency_prior,
/// frequency_pseudo_count, reset_each_trial) strictly; finishes the map.
/// Module counts and dt are not read here: they follow from the banks and
/// the plant (each config's propagate()).
void read_arbiter(YamlMap m, ArbiterParams& a);

}  // namespace mosaic
