#include "learner_task.hpp"

#include "mosaic/task/yaml_reader.hpp"
#include "plugin_manifest.hpp"

#include <yaml-cpp/yaml.h>

#include <stdexcept>

namespace mosaic {

std::map<std::string, LearnerTaskFactory>& learner_task_registry() {
  static std::map<std::string, LearnerTaskFactory> r;
  return r;
}

std::unique_ptr<LearnerTask> make_learner_task(const ComponentContext& ctx) {
  const std::string where = ctx.source + ": component '" + ctx.name + "': ";
  const YAML::Node params = ctx.parameters;
  std::string task;
  if (params && params.IsMap() && params["task"]) {
    if (!params["task"].IsScalar()) throw std::runtime_error(where + "parameter 'task' must be a task name");
    task = params["task"].as<std::string>();
  } else {
    const std::string config =
        params && params.IsMap() && params["config"] && params["config"].IsScalar() ? params["config"].as<std::string>() : "";
    if (config.empty()) throw std::runtime_error(where + "parameter 'config' (the experiment YAML) is required");
    YAML::Node file;
    try {
      file = load_yaml_file(config);  // file:line errors, a folder or unreadable file named
    } catch (const YamlError& e) {
      throw std::runtime_error(where + e.what());
    }
    task = file.IsMap() && file["task"] && file["task"].IsScalar() ? file["task"].as<std::string>() : "pendulum";
  }
  const auto& reg = learner_task_registry();
  if (!reg.count(task)) {
    try {
      load_plugin(PluginKind::task, task);  // plugin_manifest.hpp
    } catch (const std::exception& e) {
      throw std::runtime_error(where + e.what());
    }
  }
  const auto it = reg.find(task);
  if (it == reg.end())
    throw std::runtime_error(where + "the library the manifest lists for task '" + task +
                             "' does not register it (its mosaic_component() TASKS list is wrong)");
  return it->second(ctx);  // the task's loader declares `task` as known
}

}  // namespace mosaic
