// Cyclone DDS side of wire.hpp: the bytes are normalised against the
// generated descriptor's ops (what the reader's serdata does on arrival:
// byte order, bounds of every length), then read into the C struct and
// converted by the backend's from_dds (cyclone_types.hpp).
#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "cyclone_types.hpp"
#include "wire.hpp"

namespace mosaic::bridge::wire {

namespace cy = mosaic::bridge::cyclone;

std::vector<std::string> cyclonedds_type_names() {
  std::vector<std::string> out;
  for (const auto& t : cy::type_supports()) out.emplace_back(t.name);
  return out;
}

namespace {

constexpr uint32_t kXcdr1 = 1, kXcdr2 = 2;  // Cyclone's CDR_ENC_VERSION_1 and _2 (ddsi/q_protocol.h)

const cy::TypeSupport& support(size_t type) {
  const auto& all = cy::type_supports();
  if (type >= all.size()) throw std::out_of_range("cyclonedds: no message type " + std::to_string(type));
  return all[type];
}

bool xcdr2_enabled() {
  static const bool on = std::getenv("MOSAIC_FUZZ_XCDR2") != nullptr;
  return on;
}

/// The encapsulation identifiers of a final type (RTPS 10.5, XTypes 7.6.3.1.2):
/// plain CDR (XCDR1) and CDR2 (XCDR2), either byte order. Others are refused,
/// as a reader of a final type refuses them.
bool encapsulation(const uint8_t* h, uint32_t& xcdr, bool& little) {
  if (h[0] != 0) return false;
  switch (h[1]) {
    case 0x00: xcdr = kXcdr1; little = false; return true;
    case 0x01: xcdr = kXcdr1; little = true; return true;
    // XCDR2 hits a known defect of Debian's Cyclone DDS 0.10.2, fixed upstream
    // after that release (cyclonedds#1559, "Fix in cdrstream check_align for
    // XCDR2"): for a 64-bit member near the end, normalize checks for 4 bytes
    // and dds_stream_read then reads 8, up to 4 bytes past the sample
    // (found by this target in a CI run: tests/fuzz/upstream/). Our code
    // cannot reach into libddsc's receive path, so CI fuzzes the XCDR1 our
    // writers send and skips XCDR2; MOSAIC_FUZZ_XCDR2=1 fuzzes it too (by
    // hand, where the finding is expected). README "Tests", Fuzzing.
    case 0x06: xcdr = kXcdr2; little = false; return xcdr2_enabled();
    case 0x07: xcdr = kXcdr2; little = true; return xcdr2_enabled();
    default: return false;
  }
}

struct FreeDeleter {
  void operator()(void* p) const { std::free(p); }
};

}  // namespace

bool cyclonedds_decode(size_t type, const uint8_t* data, size_t size, void* neutral) {
  const cy::TypeSupport& t = support(type);
  if (size < 4 || size > UINT32_MAX) return false;
  uint32_t xcdr = 0;
  bool little = false;
  if (!encapsulation(data, xcdr, little)) return false;
  const uint32_t pad = data[3] & 0x3u;  // the options' padding bytes at the end
  const uint32_t body = static_cast<uint32_t>(size - 4);
  if (body < pad) return false;
  // The body in a buffer of its own exact size, 8-aligned as the serdata keeps
  // it: a read past its end is the sanitizer's to see.
  std::unique_ptr<char, FreeDeleter> buf(static_cast<char*>(std::malloc(body ? body : 1)));
  if (body) std::memcpy(buf.get(), data + 4, body);
  const bool bswap = little != (DDSRT_ENDIAN == DDSRT_LITTLE_ENDIAN);
  uint32_t off = 0;
  if (!dds_stream_normalize_data(buf.get(), &off, body - pad, bswap, xcdr, t.descriptor->m_ops)) return false;
  std::unique_ptr<void, FreeDeleter> sample(std::calloc(1, t.size));
  dds_istream_t is;
  dds_istream_init(&is, body - pad, buf.get(), xcdr);
  dds_stream_read(&is, static_cast<char*>(sample.get()), t.descriptor->m_ops);
  dds_istream_fini(&is);
  t.from_dds(sample.get(), neutral);
  dds_stream_free_sample(sample.get(), t.descriptor->m_ops);
  return true;
}

std::vector<uint8_t> cyclonedds_encode(size_t type, const void* neutral) {
  const cy::TypeSupport& t = support(type);
  std::unique_ptr<void, FreeDeleter> sample(std::calloc(1, t.size));
  std::vector<const char*> strings;
  t.to_dds(neutral, sample.get(), strings);
  dds_ostream_t os;
  dds_ostream_init(&os, 0, kXcdr1);
  dds_stream_write_with_byte_order(&os, static_cast<const char*>(sample.get()), t.descriptor->m_ops, DDSRT_BOSEL_LE);
  std::vector<uint8_t> out = {0x00, 0x01, 0x00, 0x00};  // CDR_LE, no padding
  out.insert(out.end(), os.m_buffer, os.m_buffer + os.m_index);
  dds_ostream_fini(&os);
  return out;
}

}  // namespace mosaic::bridge::wire
