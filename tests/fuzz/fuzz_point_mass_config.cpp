// The point mass experiment file (tests/tasks/point_mass/point_mass.cpp), as
// `mosaic_point_mass --config FILE` reads it.
#include "point_mass.hpp"
#include "yaml_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return mosaic::fuzz::load_input("point_mass.yaml", data, size, [](const std::string& path) { (void)mosaic::point_mass::load_config(path); });
}
