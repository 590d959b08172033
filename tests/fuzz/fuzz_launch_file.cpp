// The launch file (components/framework/launch_file.cpp), as mosaic_launch
// and mosaic_container read it. The input's folder also holds the shipped
// qos.yaml, so `run.qos: qos.yaml` (as the shipped launch files say) loads it.
#include <filesystem>

#include "framework/launch_file.hpp"
#include "yaml_input.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const auto& dir = mosaic::fuzz::input_folder().dir();
  std::filesystem::copy_file(MOSAIC_SOURCE_DIR "/launch_scripts/qos.yaml", dir / "qos.yaml");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return mosaic::fuzz::load_input("launch.yaml", data, size, [](const std::string& path) { (void)mosaic::load_launch_file(path); });
}
