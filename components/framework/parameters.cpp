#include "parameters.hpp"

#include <stdexcept>

#include "run_options.hpp"

namespace mosaic {

Parameters::Parameters(const ComponentContext& ctx)
    : node_(ctx.parameters), where_(ctx.source + ": component '" + ctx.name + "': ") {
  if (node_ && !node_.IsNull() && !node_.IsMap()) throw std::runtime_error(where_ + "its parameters must be a map");
}

void Parameters::fail(const std::string& key, const std::string& problem) const {
  throw std::runtime_error(where_ + key + ": " + problem);
}

YAML::Node Parameters::get(const std::string& key) {
  declared_.insert(key);
  const YAML::Node& node = node_;  // const: yaml-cpp's non-const operator[] would insert the key
  if (!node || !node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node v = node[key];
  if (!v.IsDefined() || v.IsNull()) return YAML::Node(YAML::NodeType::Undefined);  // absent: the default
  if (!v.IsScalar()) fail(key, "expected a single value");
  return v;
}

std::string Parameters::string(const std::string& key, const std::string& def) {
  const YAML::Node n = get(key);
  return n ? n.as<std::string>() : def;
}

double Parameters::number(const std::string& key, double def, const std::function<std::string(double)>& check) {
  const YAML::Node n = get(key);
  double v = def;
  if (n) {
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, "expected a number, got '" + n.as<std::string>() + "'");
    }
  }
  if (check && n)
    if (const std::string problem = check(v); !problem.empty()) fail(key, problem);
  return v;
}

int Parameters::integer(const std::string& key, int def, const std::function<std::string(int)>& check) {
  const YAML::Node n = get(key);
  int v = def;
  if (n) {
    try {
      v = n.as<int>();
    } catch (const YAML::Exception&) {
      fail(key, "expected a whole number, got '" + n.as<std::string>() + "'");
    }
  }
  if (check && n)
    if (const std::string problem = check(v); !problem.empty()) fail(key, problem);
  return v;
}

bool Parameters::boolean(const std::string& key, bool def) {
  const YAML::Node n = get(key);
  if (!n) return def;
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    fail(key, "expected true or false, got '" + n.as<std::string>() + "'");
  }
}

void Parameters::finish() const {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (declared_.count(k)) continue;
    std::string known;
    for (const auto& d : declared_) known += (known.empty() ? "" : ", ") + d;
    throw std::runtime_error(where_ + "unknown parameter '" + k + "' (known: " + known + ")");
  }
}

RunParameters declare_run_parameters(Parameters& p) {
  RunParameters r;
  r.config = p.string("config", "");
  if (r.config.empty()) p.fail("config", "the experiment YAML is required (parameter 'config' or the container's --config)");
  r.run_id = p.string("run_id", r.run_id);
  r.seeds = p.integer("seeds", 0, [](int v) { return v >= 1 ? "" : "must be >= 1"; });
  r.first_seed = p.integer("first_seed", -1, [](int v) { return v >= 0 ? "" : "must be >= 0"; });
  r.quick = p.boolean("quick", false);
  r.out_dir = p.string("out_dir", "");
  r.algorithm = p.string("algorithm", "");
  r.tau = p.number("tau", 0.0, [](double v) { return v > 0.0 && v < 1e6 ? "" : "must be > 0 [s]"; });
  r.pipelines = p.integer("pipelines", 1, [](int v) { return v >= 1 ? "" : "must be >= 1"; });
  r.pipeline = p.integer("pipeline", 0, [&](int v) { return v >= -1 && v < r.pipelines ? "" : "must be -1 or below pipelines"; });
  r.checkpoint_dir = p.string("checkpoint_dir", "");
  r.checkpoint_every = p.integer("checkpoint_every", 10, [](int v) { return v >= 0 && v <= 1000000 ? "" : "must lie in [0, 1000000] blocks"; });
  r.resume_cuts = p.string("resume_cuts", "");
  r.observers = p.integer("observers", 0, [](int v) {
    return v >= 0 && v <= kMaxObservers ? "" : "must lie in [0, " + std::to_string(kMaxObservers) + "]";
  });
  r.journal = p.boolean("journal", false);
  r.rejoin = p.boolean("rejoin", false);
  p.known("task");  // read by make_learner_task
  return r;
}

YAML::Node run_parameter_overrides(const RunParameters& r, bool has_config, bool has_out) {
  YAML::Node o(YAML::NodeType::Map);
  if (has_config) o["config"] = r.config;
  if (r.seeds > 0) o["seeds"] = r.seeds;
  if (r.first_seed >= 0) o["first_seed"] = r.first_seed;
  if (r.quick) o["quick"] = true;
  if (has_out) o["out_dir"] = r.out_dir;
  if (!r.algorithm.empty()) o["algorithm"] = r.algorithm;
  if (r.tau > 0.0) o["tau"] = r.tau;
  o["pipeline"] = r.pipeline;
  o["pipelines"] = r.pipelines;
  if (!r.checkpoint_dir.empty()) {
    o["checkpoint_dir"] = r.checkpoint_dir;
    o["checkpoint_every"] = r.checkpoint_every;
  }
  if (!r.resume_cuts.empty()) o["resume_cuts"] = r.resume_cuts;
  if (r.observers > 0) o["observers"] = r.observers;
  if (r.journal) o["journal"] = true;
  if (r.rejoin) o["rejoin"] = true;
  return o;
}

StepDeadline declare_step_deadline(Parameters& p) {
  StepDeadline d;
  const double seconds = p.number("action_deadline", d.seconds(), [](double v) {
    return v > 0 && v <= 3600 ? "" : "must be in (0, 3600] [s]";
  });
  const int limit = p.integer("deadline_misses_to_fail", d.limit(), [](int v) { return v >= 1 && v <= 1000000 ? "" : "must be in [1, 1000000]"; });
  d.set(seconds, limit);
  return d;
}

}  // namespace mosaic
