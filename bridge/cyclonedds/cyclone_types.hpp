// Cyclone DDS type support for the neutral messages (generated table).
#pragma once

#include <dds/dds.h>

#include <string>
#include <vector>

#include "mosaic/msg/all.hpp"

namespace mosaic::bridge::cyclone {

struct TypeSupport {
  const char* name;      // neutral name, "State"
  const char* ros_type;  // wire type name, "mosaic_msgs::msg::dds_::State_"
  const dds_topic_descriptor_t* descriptor;
  size_t size;
  /// Fills the C struct from the neutral message without copying payloads:
  /// strings and sequences point into the neutral message (and `strings`).
  void (*to_dds)(const void* neutral, void* c_struct, std::vector<const char*>& strings);
  void (*from_dds)(const void* c_struct, void* neutral);
};

const std::vector<TypeSupport>& type_supports();

}  // namespace mosaic::bridge::cyclone
