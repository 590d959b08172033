// The vendor dispatch of wire.hpp; each vendor's half is compiled only when
// its backend is (MOSAIC_WITH_CYCLONEDDS, MOSAIC_WITH_FASTDDS).
#include "wire.hpp"

#include <stdexcept>

namespace mosaic::bridge::wire {

#ifdef MOSAIC_WIRE_FASTDDS
std::vector<std::string> fastdds_type_names();
bool fastdds_decode(size_t type, const uint8_t* data, size_t size, void* neutral);
std::vector<uint8_t> fastdds_encode(size_t type, const void* neutral);
#endif
#ifdef MOSAIC_WIRE_CYCLONEDDS
std::vector<std::string> cyclonedds_type_names();
bool cyclonedds_decode(size_t type, const uint8_t* data, size_t size, void* neutral);
std::vector<uint8_t> cyclonedds_encode(size_t type, const void* neutral);
#endif

namespace {
[[noreturn]] void not_built(Vendor v) {
  throw std::runtime_error(std::string(v == Vendor::fastdds ? "fastdds" : "cyclonedds") + ": backend not built");
}
}  // namespace

std::vector<std::string> type_names(Vendor v) {
#ifdef MOSAIC_WIRE_FASTDDS
  if (v == Vendor::fastdds) return fastdds_type_names();
#endif
#ifdef MOSAIC_WIRE_CYCLONEDDS
  if (v == Vendor::cyclonedds) return cyclonedds_type_names();
#endif
  not_built(v);
}

bool decode(Vendor v, size_t type, const uint8_t* data, size_t size, void* neutral) {
#ifdef MOSAIC_WIRE_FASTDDS
  if (v == Vendor::fastdds) return fastdds_decode(type, data, size, neutral);
#endif
#ifdef MOSAIC_WIRE_CYCLONEDDS
  if (v == Vendor::cyclonedds) return cyclonedds_decode(type, data, size, neutral);
#endif
  not_built(v);
}

std::vector<uint8_t> encode(Vendor v, size_t type, const void* neutral) {
#ifdef MOSAIC_WIRE_FASTDDS
  if (v == Vendor::fastdds) return fastdds_encode(type, neutral);
#endif
#ifdef MOSAIC_WIRE_CYCLONEDDS
  if (v == Vendor::cyclonedds) return cyclonedds_encode(type, neutral);
#endif
  not_built(v);
}

}  // namespace mosaic::bridge::wire
