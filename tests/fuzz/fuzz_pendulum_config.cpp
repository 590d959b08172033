// The pendulum experiment file (sim/pendulum/pendulum_config.cpp), as
// `mosaic_pendulum --config FILE` reads it; then the RL module bank the file
// sizes (K modules of an NGNet grid, Section 3.2), the largest allocation a
// file's counts make before the run starts: the loader's bounds
// (yaml_reader.hpp kMaxModules, kMaxGridCentres) must keep it under
// -rss_limit_mb, and the bank must take whatever the loader accepted.
#include <random>

#include "mosaic/core/rl_module_bank.hpp"
#include "pendulum_config.hpp"
#include "yaml_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return mosaic::fuzz::load_input("pendulum.yaml", data, size, [](const std::string& path) {
    const mosaic::PendulumExperimentConfig c = mosaic::load_pendulum_config(path);
    std::mt19937_64 rng(1);
    const mosaic::RLModuleBank bank(c.agent.rl, rng);
    (void)bank;
  });
}
