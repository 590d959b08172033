// The QoS file (components/framework/qos_config.cpp), as a launch file's
// run.qos or `--qos FILE` names it.
#include "framework/qos_config.hpp"
#include "yaml_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return mosaic::fuzz::load_input("qos.yaml", data, size, [](const std::string& path) { (void)mosaic::load_qos_file(path); });
}
