// What the point mass's components read from their parameters: the run-wide
// ones (framework/parameters.hpp: the experiment file, seeds, first_seed, the
// run's id and output folder).
#pragma once

#include <algorithm>
#include <set>
#include <stdexcept>
#include <string>

#include "framework/component.hpp"
#include "framework/parameters.hpp"
#include "point_mass.hpp"

namespace mosaic {

struct PointMassRun {
  point_mass::Config config;
  std::string run_id = "run";
  std::string out_dir;
};

/// Declares the run parameters on `p` (framework/parameters.hpp); the caller
/// declares its own and calls p.finish().
inline PointMassRun load_point_mass_run(Parameters& p) {
  const RunParameters r = declare_run_parameters(p);
  if (r.quick) p.fail("quick", "the point mass has no --quick schedule (its run is short already)");
  if (r.pipelines > 1) p.fail("pipelines", "the point mass runs without --pipelines");
  if (r.tau > 0.0) p.fail("tau", "the point mass takes tau from its experiment file");
  if (!r.algorithm.empty() && r.algorithm != "mosaic-mr") p.fail("algorithm", "the point mass runs MOSAIC-MR only");
  PointMassRun run;
  run.config = point_mass::load_config(r.config);
  if (r.seeds > 0) run.config.seeds = r.seeds;
  if (r.first_seed >= 0) run.config.first_seed = r.first_seed;
  run.run_id = r.run_id;
  run.out_dir = r.out_dir;
  return run;
}

}  // namespace mosaic
