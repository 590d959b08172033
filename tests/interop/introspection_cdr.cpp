#include "introspection_cdr.hpp"

#include <rosidl_typesupport_introspection_cpp/field_types.hpp>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

namespace mosaic::interop {
namespace {

namespace rti = rosidl_typesupport_introspection_cpp;

class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {
    if (size < 4) throw CdrError("CDR: " + std::to_string(size) + " bytes, shorter than the encapsulation header");
    // Encapsulation identifiers (XTypes 1.3, 7.6.3.1.2): 0x0000/0x0001 CDR
    // BE/LE (XCDR1), 0x0006/0x0007 plain CDR2 BE/LE. Our types are final, so
    // no delimited or parameter-list forms appear.
    if (data[0] != 0) throw CdrError("CDR: unknown encapsulation " + std::to_string(data[0]));
    switch (data[1]) {
      case 0x00: big_endian_ = true; max_align_ = 8; break;
      case 0x01: big_endian_ = false; max_align_ = 8; break;
      case 0x06: big_endian_ = true; max_align_ = 4; break;
      case 0x07: big_endian_ = false; max_align_ = 4; break;
      default: throw CdrError("CDR: unsupported encapsulation 0x00" + std::to_string(data[1]));
    }
    pos_ = 4;
  }

  template <class T>
  T scalar(const char* field) {
    align(std::min<std::size_t>(sizeof(T), max_align_));
    need(sizeof(T), field);
    std::uint8_t b[sizeof(T)];
    std::memcpy(b, data_ + pos_, sizeof(T));
    if (big_endian_) std::reverse(b, b + sizeof(T));  // this host is little-endian (x86-64)
    pos_ += sizeof(T);
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }

  std::string string(const char* field) {
    const auto n = scalar<std::uint32_t>(field);  // length including the terminating NUL
    if (n == 0) throw CdrError(std::string("CDR: string ") + field + " has length 0 (no terminator)");
    need(n, field);
    if (data_[pos_ + n - 1] != 0) throw CdrError(std::string("CDR: string ") + field + " is not NUL-terminated");
    std::string s(reinterpret_cast<const char*>(data_ + pos_), n - 1);
    pos_ += n;
    return s;
  }

  /// Only padding (fewer than max_align bytes) may follow the last field.
  void finish() const {
    if (size_ - pos_ >= max_align_)
      throw CdrError("CDR: " + std::to_string(size_ - pos_) + " bytes left after the last field");
  }

 private:
  void align(std::size_t a) {
    const std::size_t rel = pos_ - 4;  // alignment counts from the end of the header
    pos_ += (a - rel % a) % a;
  }
  void need(std::size_t n, const char* field) const {
    if (pos_ + n > size_)
      throw CdrError("CDR: sample truncated at byte " + std::to_string(pos_) + " reading " + field);
  }

  const std::uint8_t* data_;
  std::size_t size_, pos_ = 0;
  bool big_endian_ = false;
  std::size_t max_align_ = 8;
};

/// Reads one value of `m`'s element type into `out` (a C++ field or element).
void read_value(Reader& r, const rti::MessageMember& m, void* out);

void read_members(Reader& r, const rti::MessageMembers& members, void* message) {
  for (std::uint32_t i = 0; i < members.member_count_; ++i) {
    const rti::MessageMember& m = members.members_[i];
    void* field = static_cast<std::uint8_t*>(message) + m.offset_;
    if (!m.is_array_) {
      read_value(r, m, field);
      continue;
    }
    const bool fixed = m.array_size_ > 0 && !m.is_upper_bound_;
    const std::size_t n = fixed ? m.array_size_ : r.scalar<std::uint32_t>(m.name_);
    if (!fixed) {
      if (m.is_upper_bound_ && n > m.array_size_)
        throw CdrError(std::string("CDR: sequence ") + m.name_ + " longer than its bound");
      m.resize_function(field, n);
    }
    for (std::size_t k = 0; k < n; ++k) {
      if (m.type_id_ == rti::ROS_TYPE_BOOLEAN) {  // std::vector<bool> has no element pointers
        const bool b = r.scalar<std::uint8_t>(m.name_) != 0;
        m.assign_function(field, k, &b);
      } else {
        read_value(r, m, m.get_function(field, k));
      }
    }
  }
}

void read_value(Reader& r, const rti::MessageMember& m, void* out) {
  switch (m.type_id_) {
    case rti::ROS_TYPE_FLOAT: *static_cast<float*>(out) = r.scalar<float>(m.name_); break;
    case rti::ROS_TYPE_DOUBLE: *static_cast<double*>(out) = r.scalar<double>(m.name_); break;
    case rti::ROS_TYPE_BOOLEAN: *static_cast<bool*>(out) = r.scalar<std::uint8_t>(m.name_) != 0; break;
    case rti::ROS_TYPE_CHAR:
    case rti::ROS_TYPE_OCTET:
    case rti::ROS_TYPE_UINT8: *static_cast<std::uint8_t*>(out) = r.scalar<std::uint8_t>(m.name_); break;
    case rti::ROS_TYPE_INT8: *static_cast<std::int8_t*>(out) = r.scalar<std::int8_t>(m.name_); break;
    case rti::ROS_TYPE_UINT16: *static_cast<std::uint16_t*>(out) = r.scalar<std::uint16_t>(m.name_); break;
    case rti::ROS_TYPE_INT16: *static_cast<std::int16_t*>(out) = r.scalar<std::int16_t>(m.name_); break;
    case rti::ROS_TYPE_UINT32: *static_cast<std::uint32_t*>(out) = r.scalar<std::uint32_t>(m.name_); break;
    case rti::ROS_TYPE_INT32: *static_cast<std::int32_t*>(out) = r.scalar<std::int32_t>(m.name_); break;
    case rti::ROS_TYPE_UINT64: *static_cast<std::uint64_t*>(out) = r.scalar<std::uint64_t>(m.name_); break;
    case rti::ROS_TYPE_INT64: *static_cast<std::int64_t*>(out) = r.scalar<std::int64_t>(m.name_); break;
    case rti::ROS_TYPE_STRING: *static_cast<std::string*>(out) = r.string(m.name_); break;
    case rti::ROS_TYPE_MESSAGE:
      read_members(r, *static_cast<const rti::MessageMembers*>(m.members_->data), out);
      break;
    default:
      throw CdrError(std::string("CDR: field ") + m.name_ + " has a type this reader does not handle (id " +
                     std::to_string(m.type_id_) + ")");
  }
}

}  // namespace

void decode_cdr(const std::uint8_t* data, std::size_t size, const rti::MessageMembers& members, void* message) {
  Reader r(data, size);
  read_members(r, members, message);
  r.finish();
}

}  // namespace mosaic::interop
