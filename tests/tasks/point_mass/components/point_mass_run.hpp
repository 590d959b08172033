// What the point mass's components read from their context: the experiment
// file (the container's --config, else the `config` parameter), --seeds and
// --first-seed, and the run's id.
#pragma once

#include <algorithm>
#include <set>
#include <stdexcept>
#include <string>

#include "framework/component.hpp"
#include "point_mass.hpp"

namespace mosaic {

struct PointMassRun {
  point_mass::Config config;
  std::string run_id = "run";
};

/// Parameters: config, run_id, and the names in `extra` (the caller reads
/// those); anything else is an error naming the component and the parameter.
inline PointMassRun load_point_mass_run(const ComponentContext& ctx, const std::set<std::string>& extra) {
  const std::string where = ctx.source + ": component '" + ctx.name + "': ";
  const YAML::Node p = ctx.parameters;
  if (ctx.quick) throw std::runtime_error(where + "the point mass has no --quick schedule (its run is short already)");
  if (ctx.pipelines > 1) throw std::runtime_error(where + "the point mass runs without --pipelines");
  std::string path = ctx.config;
  if (path.empty() && p && p["config"] && p["config"].IsScalar()) path = p["config"].as<std::string>();
  if (path.empty()) throw std::runtime_error(where + "parameter 'config' (the experiment YAML) is required");
  PointMassRun run;
  run.config = point_mass::load_config(path);
  if (ctx.seeds > 0) run.config.seeds = ctx.seeds;
  if (ctx.first_seed >= 0) run.config.first_seed = ctx.first_seed;
  if (p && p["run_id"]) run.run_id = p["run_id"].as<std::string>();
  if (p && p.IsMap())
    for (const auto& kv : p) {
      const std::string k = kv.first.as<std::string>();
      if (k != "config" && k != "run_id" && !extra.count(k)) {
        std::string known = "config, run_id";
        for (const auto& e : extra) known += ", " + e;
        throw std::runtime_error(where + "unknown parameter '" + k + "' (known: " + known + ")");
      }
    }
  return run;
}

}  // namespace mosaic
