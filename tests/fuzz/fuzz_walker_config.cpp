// The walker experiment file (sim/walker/walker_experiment.cpp), as
// `mosaic_walker --config FILE` reads it.
#include "walker_experiment.hpp"
#include "yaml_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return mosaic::fuzz::load_input("walker.yaml", data, size, [](const std::string& path) { (void)mosaic::load_walker_config(path); });
}
