#include "launch_file.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>

#include <filesystem>
#include <cstdio>
#include <map>
#include <set>
#include <stdexcept>

#include "mosaic/bridge/security.hpp"
#include "mosaic/task/yaml_reader.hpp"

namespace mosaic {

const LaunchProcess* LaunchFile::find(const std::string& name) const {
  for (const auto& p : processes)
    if (p.name == name) return &p;
  return nullptr;
}

LaunchFile load_launch_file(const std::string& path) {
  LaunchFile lf;
  lf.path = path;
  try {
    YamlMap top(load_yaml_file(path), path, "");
    std::string experiment;
    YamlMap run = top.map("run");
    run.string("namespace", lf.ns);
    run.integer("domain_id", lf.domain_id, [](int v) { return v >= 0 && v <= 232 ? "" : "must lie in 0..232"; });
    run.string("dds", lf.dds);
    read_transport(run, lf.transport);
    run.string("parameters", experiment);
    run.boolean("intra_process", lf.intra_process);
    run.string("algorithm", lf.algorithm);
    if (!lf.algorithm.empty() && lf.algorithm != "mosaic-mr" && lf.algorithm != "flat" && lf.algorithm != "mmrl")
      run.fail("algorithm", "expected mosaic-mr, flat or mmrl, got '" + lf.algorithm + "'");
    run.number("tau", lf.tau, positive);
    run.integer("restart_limit", lf.restart_limit, [](int v) { return v >= 0 && v <= 100 ? "" : "must lie in 0..100"; });
    run.integer("checkpoint_every", lf.checkpoint_every, [](int v) { return v >= 0 && v <= 1000000 ? "" : "must lie in 0..1000000 blocks"; });
    run.integer("pipelines", lf.pipelines, [](int v) { return v >= 1 && v <= 256 ? "" : "must lie in 1..256"; });
    if (!lf.dds.empty() && lf.dds != "fastdds" && lf.dds != "cyclonedds")
      run.fail("dds", "expected fastdds or cyclonedds, got '" + lf.dds + "'");
    const std::filesystem::path base = std::filesystem::path(path).parent_path();
    auto resolve = [&](const std::string& p) {
      return p.empty() || std::filesystem::path(p).is_absolute() ? p : (base / p).lexically_normal().string();
    };
    std::string qos_file;
    run.string("qos", qos_file);
    if (!qos_file.empty()) {
      // The non-throwing test: a name the file system refuses (too long, a
      // loop of links) is this file's error, not a filesystem_error naming none.
      std::error_code ec;
      const std::string q = resolve(qos_file);
      if (!std::filesystem::exists(q, ec)) run.fail("qos", (ec ? "cannot read '" + q + "' (" + ec.message() + ")" : "no such file '" + q + "'"));
      lf.qos = load_qos_file(q);
    }
    run.string("security", lf.security);
    if (!lf.security.empty()) {
      lf.security = resolve(lf.security);
      if (const std::string problem = bridge::check_security_dir(lf.security); !problem.empty()) run.fail("security", problem);
    }
    bridge::QosOverrides run_overrides = lf.qos.overrides;
    if (run.has("qos_overrides")) run_overrides.merge(parse_qos_overrides(run.raw("qos_overrides"), path));
    run.finish();
    std::set<std::string> process_names, component_names;
    for (YamlMap& pm : top.maps("processes")) {
      LaunchProcess p;
      pm.string("name", p.name);
      pm.string("dds", p.dds);
      std::string restart = "never";
      pm.string("restart", restart);
      if (restart != "never" && restart != "on-failure" && restart != "rejoin")
        pm.fail("restart", "expected never, on-failure or rejoin, got '" + restart + "'");
      p.restart_on_failure = restart == "on-failure";
      p.rejoin = restart == "rejoin";
      pm.boolean("per_pipeline", p.per_pipeline);
      if (p.name.empty()) pm.fail("name", "every process needs a name");
      if (!process_names.insert(p.name).second) pm.fail("name", "duplicate process name '" + p.name + "'");
      if (!p.dds.empty() && p.dds != "fastdds" && p.dds != "cyclonedds")
        pm.fail("dds", "expected fastdds or cyclonedds, got '" + p.dds + "'");
      for (YamlMap& cm : pm.maps("components")) {
        LaunchComponent c;
        cm.string("plugin", c.plugin);
        cm.string("name", c.name);
        if (c.plugin.empty()) cm.fail("plugin", "every component needs a plugin name");
        if (c.name.empty()) c.name = c.plugin;
        if (!component_names.insert(c.name).second) cm.fail("name", "duplicate component name '" + c.name + "'");
        YAML::Node params = cm.raw("ros__parameters");
        if (params && !params.IsMap()) cm.fail("ros__parameters", "expected a map");
        c.parameters = params ? YAML::Clone(params) : YAML::Node(YAML::NodeType::Map);
        if (c.parameters["config"]) c.parameters["config"] = resolve(yaml_scalar(c.parameters["config"], path, "ros__parameters.config"));
        else if (!experiment.empty()) c.parameters["config"] = resolve(experiment);
        if (!c.parameters["run_id"]) c.parameters["run_id"] = lf.ns;
        c.qos_overrides = take_qos_overrides(c.parameters, run_overrides, path);
        cm.finish();
        p.components.push_back(std::move(c));
      }
      pm.finish();
      lf.processes.push_back(std::move(p));
    }
    top.finish();
  } catch (const YamlError& e) {
    throw std::runtime_error(e.what());
  }
  return lf;
}

bridge::QosOverrides take_qos_overrides(YAML::Node& parameters, const bridge::QosOverrides& run, const std::string& file) {
  bridge::QosOverrides out = run;
  if (parameters && parameters.IsMap() && parameters["qos_overrides"]) {
    out.merge(parse_qos_overrides(parameters["qos_overrides"], file));
    parameters.remove("qos_overrides");
  }
  return out;
}

void read_transport(YamlMap& run, bridge::TransportConfig& tc) {
  if (!run.has("transport")) return;
  const YAML::Node n = run.raw("transport");
  const auto check_profile = [&](const std::string& p) {
    if (p != "loopback" && p != "unicast" && p != "lan")
      run.fail("transport", "expected loopback, unicast or lan, got '" + p + "'");
  };
  if (n.IsScalar()) {
    tc.profile = n.Scalar();
    check_profile(tc.profile);
    return;
  }
  if (!n.IsMap()) run.fail("transport", "expected a profile name or a map (profile, interfaces, peers, shared_memory)");
  YamlMap t(n, run.file(), "transport");
  t.string("profile", tc.profile);
  check_profile(tc.profile);
  const auto addresses = [&](const std::string& key, std::vector<std::string>& out) {
    if (!t.has(key)) return;
    const YAML::Node list = t.raw(key);
    if (!list.IsSequence() || list.size() == 0) t.fail(key, "expected a non-empty list of IPv4 addresses");
    out.clear();
    for (const auto& a : list) {
      const std::string s = yaml_scalar(a, run.file(), "transport." + key);
      unsigned b[4];
      char extra;
      if (std::sscanf(s.c_str(), "%u.%u.%u.%u%c", &b[0], &b[1], &b[2], &b[3], &extra) != 4 || b[0] > 255 || b[1] > 255 ||
          b[2] > 255 || b[3] > 255)
        t.fail(key, "'" + s + "' is not an IPv4 address");
      out.push_back(s);
    }
  };
  addresses("interfaces", tc.interfaces);
  addresses("peers", tc.peers);
  t.boolean("shared_memory", tc.shared_memory);
  if (tc.profile == "lan" && (t.has("interfaces") || t.has("peers")))
    t.fail("profile", "lan uses the vendors' multicast defaults; give interfaces and peers with profile unicast");
  t.finish();
}

std::string keep_local_interfaces(bridge::TransportConfig& tc) {
  if (!tc.unicast()) return "";
  std::set<std::string> mine;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return "cannot list this host's addresses (getifaddrs)";
  for (const ifaddrs* a = list; a; a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET || !(a->ifa_flags & IFF_UP)) continue;
    char text[INET_ADDRSTRLEN];
    if (::inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(a->ifa_addr)->sin_addr, text, sizeof text)) mine.insert(text);
  }
  ::freeifaddrs(list);
  std::vector<std::string> kept;
  for (const auto& i : tc.interfaces)
    if (mine.count(i)) kept.push_back(i);
  if (kept.empty()) {
    std::string listed, have;
    for (const auto& i : tc.interfaces) listed += (listed.empty() ? "" : ", ") + i;
    for (const auto& i : mine) have += (have.empty() ? "" : ", ") + i;
    return "transport.interfaces: none of " + listed + " is an address of this host (it has " + (have.empty() ? "none up" : have) + ")";
  }
  tc.interfaces = kept;
  return "";
}

void move_overrides_namespace(bridge::QosOverrides& overrides, const std::string& from, const std::string& to) {
  if (from == to) return;
  const std::string prefix = "/" + from + "/";
  std::map<std::string, bridge::QosOverrides::Entry> moved;
  for (auto& [topic, entry] : overrides.topics)
    moved[topic.rfind(prefix, 0) == 0 ? "/" + to + "/" + topic.substr(prefix.size()) : topic] = entry;
  overrides.topics = std::move(moved);
}

std::string pipeline_process_name(const std::string& process, int j) { return process + "_p" + std::to_string(j); }

std::vector<std::string> barrier_names(const LaunchFile& lf, int pipelines) {
  std::vector<std::string> out;
  for (const auto& p : lf.processes) {
    if (!p.per_pipeline) {
      out.push_back(p.name);
      continue;
    }
    for (int j = 0; j < pipelines; ++j) out.push_back(pipeline_process_name(p.name, j));
  }
  return out;
}

}  // namespace mosaic
