// The middleware seam: what a DDS vendor backend implements. A backend is a
// shared library (libmosaic_bridge_<vendor>.so) loaded at run time; it owns
// one DDS participant and converts between the neutral message structs
// (mosaic/msg/*.hpp) and its vendor's generated types. Nothing outside
// bridge/ sees a DDS type.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mosaic/bridge/qos.hpp"

namespace mosaic::bridge {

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
};

/// Converts a vendor sample into the neutral struct at `neutral`.
using FromVendor = void (*)(const void* vendor_sample, void* neutral);
/// Called on a vendor thread for every sample taken.
using SampleHandler = std::function<void(FromVendor convert, const void* vendor_sample)>;
/// Called when a reader or writer finds an incompatible peer: topic and policy names.
using QosIncompatibleHandler = std::function<void(const std::string& topic, const std::string& policy)>;

class WriterHandle {
 public:
  virtual ~WriterHandle() = default;
  /// Publishes the neutral message at `neutral` (type as created). False on failure.
  virtual bool write(const void* neutral) = 0;
  /// Matched readers; with ignore_local, only those of other participants.
  virtual int matched_readers() const = 0;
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
  /// Waits up to `seconds` until every reliable sample written so far is
  /// acknowledged by its matched readers; call before a process exits, or the
  /// last samples may die with the participant.
  virtual void flush(double seconds) = 0;
};

}  // namespace mosaic::bridge

/// Entry point every backend library exports. Returns nullptr and sets *error on failure.
extern "C" mosaic::bridge::Backend* mosaic_bridge_create_backend(const mosaic::bridge::TransportConfig* config,
                                                                 std::string* error);
