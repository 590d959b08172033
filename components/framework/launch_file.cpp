#include "launch_file.hpp"

#include <filesystem>
#include <set>
#include <stdexcept>

#include "mosaic/yaml_reader.hpp"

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
    run.string("transport", lf.transport);
    run.string("parameters", experiment);
    run.boolean("intra_process", lf.intra_process);
    if (lf.transport != "loopback" && lf.transport != "lan")
      run.fail("transport", "expected loopback or lan, got '" + lf.transport + "'");
    if (!lf.dds.empty() && lf.dds != "fastdds" && lf.dds != "cyclonedds")
      run.fail("dds", "expected fastdds or cyclonedds, got '" + lf.dds + "'");
    run.finish();
    const std::filesystem::path base = std::filesystem::path(path).parent_path();
    auto resolve = [&](const std::string& p) {
      return p.empty() || std::filesystem::path(p).is_absolute() ? p : (base / p).lexically_normal().string();
    };
    std::set<std::string> process_names, component_names;
    for (YamlMap& pm : top.maps("processes")) {
      LaunchProcess p;
      pm.string("name", p.name);
      pm.string("dds", p.dds);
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
        if (c.parameters["config"]) c.parameters["config"] = resolve(c.parameters["config"].as<std::string>());
        else if (!experiment.empty()) c.parameters["config"] = resolve(experiment);
        if (!c.parameters["run_id"]) c.parameters["run_id"] = lf.ns;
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

}  // namespace mosaic
