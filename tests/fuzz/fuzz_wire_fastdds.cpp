// Every message type's Fast DDS decoder (the generated TypeSupport), then the
// components' input checks; see wire_target.hpp.
#include "wire_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return mosaic::fuzz::run_one(mosaic::bridge::wire::Vendor::fastdds, data, size);
}
