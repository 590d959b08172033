// mosaic_point_mass: the point-mass task on the library (core::MosaicMrLearner,
// no DDS): the reference the component runs and the Python plant must equal.
#include <exception>
#include <iostream>
#include <string>

#include "mosaic/task/cli_args.hpp"
#include "point_mass.hpp"

namespace {
constexpr const char* kProgram = "mosaic_point_mass";
constexpr const char* kUsage = R"(usage: mosaic_point_mass --config FILE --out DIR [--seeds N] [--first-seed N]

Runs MOSAIC-MR on the point mass (tests/tasks/point_mass) with the library
learner and writes DIR/trials.csv: one row per trial with seed, block, trial,
sub-environment, cumulative reward, steps and mean lambda_c per RL module.
exit status: 0 success, 2 bad input
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace mosaic;
  std::string config, out;
  int seeds = 0, first_seed = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) cli::usage_error(kProgram, a + " needs a value");
      return argv[++i];
    };
    if (a == "--config") config = next();
    else if (a == "--out") out = next();
    else if (a == "--seeds") seeds = cli::parse_int(kProgram, a, next(), 1);
    else if (a == "--first-seed") first_seed = cli::parse_int(kProgram, a, next(), 0);
    else if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else cli::usage_error(kProgram, "unknown option '" + a + "'");
  }
  if (config.empty()) cli::usage_error(kProgram, "--config is required");
  if (out.empty()) cli::usage_error(kProgram, "--out is required");
  point_mass::Config c;
  try {
    c = point_mass::load_config(config);
  } catch (const std::exception& e) {
    std::cerr << kProgram << ": " << e.what() << '\n';
    return 2;
  }
  if (seeds > 0) c.seeds = seeds;
  if (first_seed >= 0) c.first_seed = first_seed;
  cli::check_output_dir(kProgram, out);
  std::vector<point_mass::TrialRecord> all;
  for (int s = c.first_seed; s < c.first_seed + c.seeds; ++s) {
    auto t = point_mass::run_seed(c, s);
    all.insert(all.end(), t.begin(), t.end());
  }
  point_mass::write_trials(out, c, all);
  return 0;
}
