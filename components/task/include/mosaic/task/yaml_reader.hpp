// Strict reading of YAML maps: every key must be known, every value of the
// right type; errors name the file and line ("file:line: key: problem").
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace mosaic {

/// s with its control characters escaped (\n, \t, \x01): a message quoting
/// a file's key or value stays one line whatever the file holds.
std::string one_line(const std::string& s);

struct YamlError : std::runtime_error {
  explicit YamlError(const std::string& what) : std::runtime_error(one_line(what)) {}
};

class YamlMap {
 public:
  YamlMap(YAML::Node node, std::string file, std::string path);

  bool has(const std::string& key) const { return node_[key].IsDefined(); }
  /// Reads key into out when present. check(value) returns "" or a problem.
  void number(const std::string& key, double& out, const std::function<std::string(double)>& check = {});
  void integer(const std::string& key, int& out, const std::function<std::string(int)>& check = {});
  void boolean(const std::string& key, bool& out);
  void string(const std::string& key, std::string& out);
  void integers(const std::string& key, std::vector<int>& out);
  /// A nested map; marks key as known.
  YamlMap map(const std::string& key);
  /// A nested non-empty list of maps; marks key as known.
  std::vector<YamlMap> maps(const std::string& key);
  /// The raw node under key (marks it known); undefined when absent.
  YAML::Node raw(const std::string& key) { return get(key); }
  const std::string& file() const { return file_; }
  /// Throws on any key not read.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;
  std::string where(const YAML::Node& n) const;

 private:
  YAML::Node get(const std::string& key);
  YAML::Node node_;
  std::string file_, path_;
  std::set<std::string> known_;
};

/// Loads a YAML file whose top level is a map; parse errors become YamlError with file:line.
YAML::Node load_yaml_file(const std::string& path);

/// n as a string when it is a scalar (a key, a list entry), else a YamlError
/// "file:line: what: expected a name, not a map" (yaml-cpp's own BadConversion
/// names neither the file nor the key; found by fuzz_qos_file with `? ` keys).
std::string yaml_scalar(const YAML::Node& n, const std::string& file, const std::string& what);

// Common checks.
std::string positive(double v);
std::string positive_int(int v);
std::string non_negative(double v);
std::string open_unit(double v);  // in (0, 1)
/// A whole number in [1, hi]: every count a file can size (modules, grid
/// centres, trials, EM iterations) has a stated upper bound, checked before
/// anything is allocated.
std::function<std::string(int)> positive_up_to(int hi);
/// Upper bounds of the experiment files' counts.
inline constexpr int kMaxModules = 256;       // reward, forward or RL modules of a bank
inline constexpr int kMaxGridCentres = 200;   // NGNet centres per axis
inline constexpr int kMaxTrials = 100000;     // trials per block, pretraining trials / episodes, walking trials
inline constexpr int kMaxIterations = 10000;  // EM iterations, integration substeps
inline constexpr int kMaxRestarts = 100;      // EM restarts
inline constexpr int kMaxFileSeeds = 10000;   // seeds

}  // namespace mosaic
