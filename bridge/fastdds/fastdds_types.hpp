// Fast DDS type support for the neutral messages (generated table).
#pragma once

#include <fastdds/dds/topic/TypeSupport.hpp>

#include <vector>

#include "mosaic/msg/all.hpp"

namespace mosaic::bridge::fastdds {

struct TypeSupport {
  const char* name;      // neutral name, "State"
  const char* ros_type;  // wire type name fastddsgen -typeros2 registers
  eprosima::fastdds::dds::TypeSupport (*make_type)();
  void* (*create)();
  void (*destroy)(void*);
  void (*to_dds)(const void* neutral, void* vendor);
  void (*from_dds)(const void* vendor, void* neutral);
  /// Registers the XTypes TypeObject under the wire name, so endpoints
  /// announce type information (TypeObjectFactory is process-wide; idempotent).
  void (*register_type_object)();
};

const std::vector<TypeSupport>& type_supports();

}  // namespace mosaic::bridge::fastdds
