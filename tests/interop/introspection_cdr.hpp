// A CDR reader driven by rosidl's C++ introspection type support: how an rmw
// implementation without generated code (rmw_cyclonedds_cpp, rmw_fastrtps_dynamic_cpp)
// turns a sample off the wire into a ROS 2 message. The wire-compatibility tests
// decode what our backends publish with it into mosaic_msgs' generated structs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include <rosidl_typesupport_introspection_cpp/message_introspection.hpp>

namespace mosaic::interop {

struct CdrError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Decodes one serialised sample (the 4-byte encapsulation header, then the
/// payload) into `message`, an initialised C++ message of the type `members`
/// describes. Reads plain CDR (XCDR1, 8-byte alignment) and plain XCDR2
/// (4-byte alignment), either byte order. Throws CdrError naming the field on
/// a truncated or malformed sample, or when bytes other than padding are left.
void decode_cdr(const std::uint8_t* data, std::size_t size,
                const rosidl_typesupport_introspection_cpp::MessageMembers& members, void* message);

}  // namespace mosaic::interop
