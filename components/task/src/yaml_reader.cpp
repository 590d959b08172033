#include "mosaic/task/yaml_reader.hpp"

#include <filesystem>

#include <cmath>
#include <fstream>

namespace mosaic {

std::string one_line(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') out += "\\n";
    else if (c == '\t') out += "\\t";
    else if (c == '\r') out += "\\r";
    else if (u < 0x20 || u == 0x7f) {
      static const char hex[] = "0123456789abcdef";
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else out += c;
  }
  return out;
}

YamlMap::YamlMap(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {
  if (!node_.IsMap()) throw YamlError(where(node_) + ": " + (path_.empty() ? "top level" : path_) + ": expected a map");
}

std::string yaml_scalar(const YAML::Node& n, const std::string& file, const std::string& what) {
  if (n.IsScalar()) return n.Scalar();
  const auto mark = n.Mark();
  const char* kind = n.IsMap() ? "a map" : n.IsSequence() ? "a list" : "nothing";
  throw YamlError(file + ":" + std::to_string(mark.line >= 0 ? mark.line + 1 : 1) + ": " + what + ": expected a name, not " + kind);
}

std::string YamlMap::where(const YAML::Node& n) const {
  const auto mark = n.Mark();
  return file_ + ":" + std::to_string(mark.line >= 0 ? mark.line + 1 : 1);
}

void YamlMap::fail(const std::string& key, const std::string& problem) const {
  const YAML::Node n = node_[key];
  throw YamlError(where(n.IsDefined() ? n : node_) + ": " + (path_.empty() ? "" : path_ + ".") + key + ": " + problem);
}

YAML::Node YamlMap::get(const std::string& key) {
  known_.insert(key);
  return node_[key];
}

void YamlMap::number(const std::string& key, double& out, const std::function<std::string(double)>& check) {
  const YAML::Node n = get(key);
  if (!n.IsDefined()) return;
  double v = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v))
    fail(key, "expected a finite number, got '" + (n.IsScalar() ? n.Scalar() : std::string("a non-scalar")) + "'");
  if (check) {
    const std::string problem = check(v);
    if (!problem.empty()) fail(key, problem + ", got " + n.Scalar());
  }
  out = v;
}

void YamlMap::integer(const std::string& key, int& out, const std::function<std::string(int)>& check) {
  const YAML::Node n = get(key);
  if (!n.IsDefined()) return;
  int v = 0;
  if (!n.IsScalar() || !YAML::convert<int>::decode(n, v))
    fail(key, "expected an integer, got '" + (n.IsScalar() ? n.Scalar() : std::string("a non-scalar")) + "'");
  if (check) {
    const std::string problem = check(v);
    if (!problem.empty()) fail(key, problem + ", got " + n.Scalar());
  }
  out = v;
}

void YamlMap::boolean(const std::string& key, bool& out) {
  const YAML::Node n = get(key);
  if (!n.IsDefined()) return;
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v))
    fail(key, "expected true or false, got '" + (n.IsScalar() ? n.Scalar() : std::string("a non-scalar")) + "'");
  out = v;
}

void YamlMap::string(const std::string& key, std::string& out) {
  const YAML::Node n = get(key);
  if (!n.IsDefined()) return;
  if (!n.IsScalar()) fail(key, "expected a string");
  out = n.Scalar();
}

void YamlMap::integers(const std::string& key, std::vector<int>& out) {
  const YAML::Node n = get(key);
  if (!n.IsDefined()) return;
  if (!n.IsSequence()) fail(key, "expected a list of integers");
  std::vector<int> v;
  for (const auto& e : n) {
    int i = 0;
    if (!e.IsScalar() || !YAML::convert<int>::decode(e, i)) fail(key, "expected a list of integers");
    v.push_back(i);
  }
  out = v;
}

YamlMap YamlMap::map(const std::string& key) {
  const YAML::Node n = get(key);
  if (!n.IsMap()) fail(key, "expected a map");
  return YamlMap(n, file_, path_.empty() ? key : path_ + "." + key);
}

std::vector<YamlMap> YamlMap::maps(const std::string& key) {
  const YAML::Node n = get(key);
  if (!n.IsSequence() || n.size() == 0) fail(key, "expected a non-empty list");
  std::vector<YamlMap> out;
  for (size_t i = 0; i < n.size(); ++i)
    out.emplace_back(n[i], file_, (path_.empty() ? key : path_ + "." + key) + "[" + std::to_string(i) + "]");
  return out;
}

void YamlMap::finish() const {
  for (const auto& kv : node_) {
    const std::string key = kv.first.Scalar();
    if (!known_.count(key)) {
      std::string list;
      for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
      throw YamlError(where(kv.first) + ": unknown key '" + (path_.empty() ? "" : path_ + ".") + key +
                      "' (known here: " + list + ")");
    }
  }
}

YAML::Node load_yaml_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw YamlError(path + ": is a folder, not a YAML file");
  std::ifstream in(path);
  if (!in) throw YamlError(path + ": cannot open the file");
  try {
    YAML::Node n = YAML::Load(in);
    if (!n.IsMap()) throw YamlError(path + ":1: the top level must be a map");
    return n;
  } catch (const YAML::Exception& e) {
    throw YamlError(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  } catch (const std::ios_base::failure& e) {  // a special file that cannot be read as text
    throw YamlError(path + ": cannot read the file (" + e.what() + ")");
  }
}

std::string positive(double v) { return v > 0 ? "" : "must be > 0"; }
std::string positive_int(int v) { return v > 0 ? "" : "must be a positive integer"; }
std::string non_negative(double v) { return v >= 0 ? "" : "must be >= 0"; }
std::string open_unit(double v) { return (v > 0 && v < 1) ? "" : "must lie in (0, 1)"; }
std::function<std::string(int)> positive_up_to(int hi) {
  return [hi](int v) { return v >= 1 && v <= hi ? "" : "must lie in [1, " + std::to_string(hi) + "]"; };
}

}  // namespace mosaic
