// One sample's wire bytes outside a participant, through exactly the type
// support the backends register: the decoders the fuzz targets drive
// (tests/fuzz/) and the encoder of their seed corpus. Vendor-neutral: the
// callers see msg::<Type> only, so they need not live in bridge/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mosaic::bridge::wire {

enum class Vendor { fastdds, cyclonedds };

/// The neutral names of the message types ("Action", "State", ...), the same
/// list and order for both vendors (the generated tables).
std::vector<std::string> type_names(Vendor v);

/// Decodes one serialised sample (the 4-byte encapsulation header, then CDR)
/// of type type_names(v)[type] into `neutral`, a msg::<that type>, as the
/// vendor's reader does before the backend's from_dds: Fast DDS through the
/// TypeSupport's deserialize, Cyclone DDS by normalising the bytes against the
/// generated descriptor and reading them. False when the vendor rejects the
/// bytes. Any exception is a failure of the decoder (the caller reports it).
bool decode(Vendor v, size_t type, const uint8_t* data, size_t size, void* neutral);

/// The wire bytes the vendor's writer sends for `neutral` (little endian).
std::vector<uint8_t> encode(Vendor v, size_t type, const void* neutral);

}  // namespace mosaic::bridge::wire
