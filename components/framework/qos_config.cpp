#include "qos_config.hpp"

#include <cmath>
#include <stdexcept>

#include "mosaic/task/yaml_reader.hpp"

namespace mosaic {
namespace {

using bridge::Qos;
using bridge::QosOverride;

template <class E>
void choice(YamlMap& m, const std::string& key, std::optional<E>& out, std::initializer_list<std::pair<const char*, E>> values) {
  if (!m.has(key)) return;
  std::string v;
  m.string(key, v);
  std::string names;
  for (const auto& [name, e] : values) {
    if (v == name) {
      out = e;
      return;
    }
    names += (names.empty() ? "" : ", ") + std::string(name);
  }
  m.fail(key, "expected one of " + names + ", got '" + v + "'");
}

/// Seconds, or ROS's {sec, nsec}; 0 is infinite.
void duration(YamlMap& m, const std::string& key, std::optional<double>& out) {
  if (!m.has(key)) return;
  const YAML::Node n = m.raw(key);
  if (n.IsMap()) {
    YamlMap d(n, m.file(), key);
    int sec = 0, nsec = 0;
    d.integer("sec", sec, [](int v) { return v >= 0 ? "" : "must be >= 0"; });
    d.integer("nsec", nsec, [](int v) { return v >= 0 && v < 1000000000 ? "" : "must lie in 0..999999999"; });
    d.finish();
    out = sec + nsec * 1e-9;
    return;
  }
  double s = 0.0;
  m.number(key, s, [](double v) { return std::isfinite(v) && v >= 0.0 ? "" : "must be a duration >= 0 [s]"; });
  out = s;
}

QosOverride read_policies(YamlMap& m) {
  QosOverride o;
  choice<Qos::Reliability>(m, "reliability", o.reliability,
                           {{"reliable", Qos::Reliability::reliable}, {"best_effort", Qos::Reliability::best_effort}});
  choice<Qos::Durability>(m, "durability", o.durability,
                          {{"volatile", Qos::Durability::volatile_}, {"transient_local", Qos::Durability::transient_local}});
  choice<Qos::History>(m, "history", o.history, {{"keep_last", Qos::History::keep_last}, {"keep_all", Qos::History::keep_all}});
  if (m.has("depth")) {
    int d = 0;
    m.integer("depth", d, positive_int);
    o.depth = d;
  }
  duration(m, "deadline", o.deadline_seconds);
  duration(m, "lifespan", o.lifespan_seconds);
  choice<Qos::Liveliness>(m, "liveliness", o.liveliness,
                          {{"automatic", Qos::Liveliness::automatic}, {"manual_by_topic", Qos::Liveliness::manual_by_topic}});
  duration(m, "liveliness_lease_duration", o.liveliness_lease_seconds);
  return o;
}

bridge::QosOverrides overrides_from(const YAML::Node& node, const std::string& file) {
  bridge::QosOverrides out;
  YamlMap all(node.IsMap() ? node : YAML::Node(YAML::NodeType::Map), file, "qos_overrides");
  if (!node.IsMap()) throw YamlError(file + ": qos_overrides: expected a map of topic names");
  for (const auto& kv : node) {
    const std::string topic = yaml_scalar(kv.first, file, "qos_overrides");
    YamlMap t(kv.second, file, "qos_overrides." + topic);
    if (topic.empty() || topic.front() != '/')
      all.fail(topic, "the topic must be fully qualified (/namespace/name, as ROS 2 tools show it)");
    if (!kv.second.IsMap()) all.fail(topic, "expected publisher: and/or subscription:");
    bridge::QosOverrides::Entry e;
    if (t.has("publisher")) {
      YamlMap p = t.map("publisher");
      e.publisher = read_policies(p);
      p.finish();
    }
    if (t.has("subscription")) {
      YamlMap s = t.map("subscription");
      e.subscription = read_policies(s);
      s.finish();
    }
    t.finish();
    out.topics[topic] = e;
  }
  return out;
}

}  // namespace

bridge::QosOverrides parse_qos_overrides(const YAML::Node& node, const std::string& file) {
  try {
    return overrides_from(node, file);
  } catch (const YamlError& e) {
    throw std::runtime_error(e.what());
  }
}

QosFile load_qos_file(const std::string& path) {
  QosFile f;
  try {
    YamlMap top(load_yaml_file(path), path, "");
    if (top.has("qos_profiles")) {
      const YAML::Node profiles = top.raw("qos_profiles");
      if (!profiles.IsMap()) top.fail("qos_profiles", "expected a map of profile names");
      for (const auto& kv : profiles) {
        const std::string name = yaml_scalar(kv.first, path, "qos_profiles");
        YamlMap p(kv.second, path, "qos_profiles." + name);
        std::string base = "default";
        p.string("base", base);
        std::optional<Qos> start;
        if (auto it = f.profiles.find(base); it != f.profiles.end()) start = it->second;
        else start = bridge::qos_profile(base);
        if (!start) p.fail("base", "unknown profile '" + base + "' (define it above, or use a built-in one)");
        f.profiles[name] = read_policies(p).apply(*start);
        p.finish();
      }
    }
    if (top.has("qos_overrides")) f.overrides = overrides_from(top.raw("qos_overrides"), path);
    top.finish();
  } catch (const YamlError& e) {
    throw std::runtime_error(e.what());
  }
  return f;
}

void install_qos_profiles(const QosFile& f) {
  for (const auto& [name, q] : f.profiles) bridge::set_qos_profile(name, q);
}

}  // namespace mosaic
