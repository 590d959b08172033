// The middleware seam: what a DDS vendor backend implements. A backend is a
// shared library (libmosaic_bridge_<vendor>.so) loaded at run time; it owns
// one DDS participant and converts between the neutral message structs
// (mosaic/msg/*.hpp) and its vendor's generated types. Nothing outside
// bridge/ sees a DDS type.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mosaic/bridge/qos.hpp"

namespace mosaic::bridge {

/// DDS Security of one participant with the vendors' builtin plugins
/// (authentication PKI-DH, access control Permissions, crypto AES-GCM-GMAC):
/// absolute paths of the PEM files and the S/MIME-signed documents (made by
/// launch_scripts/make_security; see bridge/include/mosaic/bridge/security.hpp).
/// Off when identity_certificate is empty: the participant is exactly as without it.
struct SecurityConfig {
  std::string identity_ca, identity_certificate, private_key;
  std::string permissions_ca, governance, permissions;
  bool enabled() const { return !identity_certificate.empty(); }
};

/// Discovery and transport of one participant (from the launch YAML).
struct TransportConfig {
  int domain_id = 0;
  /// "loopback": unicast on 127.0.0.1 only, no multicast (every test and
  /// example); "lan": the vendor's multicast discovery on every interface.
  std::string profile = "loopback";
  std::vector<std::string> interfaces = {"127.0.0.1"};
  std::vector<std::string> peers = {"127.0.0.1"};
  bool shared_memory = false;
  /// Use the vendor's own file (CYCLONEDDS_URI / FASTRTPS_DEFAULT_PROFILES_FILE)
  /// instead of the settings above when that variable is set.
  bool honour_vendor_environment = true;
  /// Authentication, access control and encryption (off by default).
  SecurityConfig security;
  /// loopback and unicast: discovery by unicast to `peers` on `interfaces` only.
  bool unicast() const { return profile == "loopback" || profile == "unicast"; }
};

/// Converts a vendor sample into the neutral struct at `neutral`.
using FromVendor = void (*)(const void* vendor_sample, void* neutral);
/// Called on a vendor thread for every sample taken.
using SampleHandler = std::function<void(FromVendor convert, const void* vendor_sample)>;
/// Called on a vendor thread with one sample exactly as it travelled on the
/// wire: the 4-byte CDR encapsulation header, then the serialised payload.
using SerializedHandler = std::function<void(const std::uint8_t* cdr, std::size_t size)>;
/// Called when a reader or writer finds an incompatible peer: topic and policy names.
using QosIncompatibleHandler = std::function<void(const std::string& topic, const std::string& policy)>;

class WriterHandle {
 public:
  virtual ~WriterHandle() = default;
  /// Publishes the neutral message at `neutral` (type as created). False on failure.
  virtual bool write(const void* neutral) = 0;
  /// Matched readers; with ignore_local, only those of other participants.
  virtual int matched_readers() const = 0;
  /// The same for an ignore_local writer, as the count the vendor's match
  /// listener keeps, for the life of the handle: a Publisher that delivers
  /// in-process reads it on every publish to choose between in-process
  /// delivery alone and DDS too, so it is a plain atomic load rather than a
  /// call (README "Speed and memory").
  virtual const std::atomic<int>& remote_readers() const = 0;
};

class ReaderHandle {
 public:
  virtual ~ReaderHandle() = default;
  virtual int matched_writers() const = 0;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string vendor() const = 0;
  /// Message types this backend can carry (the neutral names, e.g. "State").
  virtual std::vector<std::string> types() const = 0;
  /// dds_topic: the wire name, e.g. "rt/run1/state"; type: a neutral name.
  /// ignore_local: this participant's own readers and writers are not
  /// matched (or their samples are dropped): the Node delivers those
  /// in-process, without serialising.
  virtual std::unique_ptr<WriterHandle> create_writer(const std::string& dds_topic, const std::string& type,
                                                      const Qos& qos, QosIncompatibleHandler on_incompatible,
                                                      bool ignore_local) = 0;
  virtual std::unique_ptr<ReaderHandle> create_reader(const std::string& dds_topic, const std::string& type,
                                                      const Qos& qos, SampleHandler on_sample,
                                                      QosIncompatibleHandler on_incompatible, bool ignore_local) = 0;
  /// A reader that hands over samples undecoded (Cyclone `dds_takecdr`, a Fast
  /// DDS SerializedPayload), as rclcpp's generic subscription and rosbag do.
  /// `type` names the neutral type whose wire name and type information the
  /// reader announces. Fast DDS registers one type support per name in a
  /// participant: use a participant without typed endpoints of that type.
  virtual std::unique_ptr<ReaderHandle> create_serialized_reader(const std::string& dds_topic, const std::string& type,
                                                                 const Qos& qos, SerializedHandler on_sample,
                                                                 QosIncompatibleHandler on_incompatible) = 0;
  /// Waits up to `seconds` until every reliable sample written so far is
  /// acknowledged by its matched readers; call before a process exits, or the
  /// last samples may die with the participant.
  virtual void flush(double seconds) = 0;
};

}  // namespace mosaic::bridge

/// Entry point every backend library exports. Returns nullptr and sets *error on failure.
extern "C" mosaic::bridge::Backend* mosaic_bridge_create_backend(const mosaic::bridge::TransportConfig* config,
                                                                 std::string* error);
