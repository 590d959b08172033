// Fast DDS side of wire.hpp: the generated TypeSupport (fastdds_types.hpp)
// deserialises the payload as a DataReader does, then from_dds converts it.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>
#include <memory>
#include <stdexcept>

#include "fastdds_types.hpp"
#include "wire.hpp"

namespace mosaic::bridge::wire {

namespace fd = mosaic::bridge::fastdds;

std::vector<std::string> fastdds_type_names() {
  std::vector<std::string> out;
  for (const auto& t : fd::type_supports()) out.emplace_back(t.name);
  return out;
}

namespace {

/// One vendor object per type, kept (the decoders run many times per second).
struct Slot {
  Slot(const fd::TypeSupport& ts) : t(&ts), type(ts.make_type()), object(ts.create()) {}
  Slot(const Slot&) = delete;
  ~Slot() { t->destroy(object); }
  const fd::TypeSupport* t;
  eprosima::fastdds::dds::TypeSupport type;
  void* object;
};

Slot& slot(size_t type) {
  static std::vector<std::unique_ptr<Slot>> slots = [] {
    std::vector<std::unique_ptr<Slot>> s;
    for (const auto& t : fd::type_supports()) s.push_back(std::make_unique<Slot>(t));
    return s;
  }();
  if (type >= slots.size()) throw std::out_of_range("fastdds: no message type " + std::to_string(type));
  return *slots[type];
}

}  // namespace

bool fastdds_decode(size_t type, const uint8_t* data, size_t size, void* neutral) {
  Slot& s = slot(type);
  // A fresh object per sample, as a reader's sample pool would hand out after a
  // return_loan: nothing of the previous sample may leak into this one.
  s.t->destroy(s.object);
  s.object = s.t->create();
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(size));
  if (size) std::memcpy(payload.data, data, size);
  payload.length = static_cast<uint32_t>(size);
  if (!s.type->deserialize(&payload, s.object)) return false;
  s.t->from_dds(s.object, neutral);
  return true;
}

std::vector<uint8_t> fastdds_encode(size_t type, const void* neutral) {
  Slot& s = slot(type);
  s.t->to_dds(neutral, s.object);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(s.type->getSerializedSizeProvider(s.object)());
  if (!s.type->serialize(s.object, &payload)) throw std::runtime_error(std::string("fastdds: cannot serialise a ") + s.t->name);
  return {payload.data, payload.data + payload.length};
}

}  // namespace mosaic::bridge::wire
