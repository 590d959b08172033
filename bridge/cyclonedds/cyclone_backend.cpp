// Eclipse Cyclone DDS 0.10 backend of the bridge.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>

#include "cyclone_types.hpp"
#include "mosaic/bridge/backend.hpp"

namespace mosaic::bridge::cyclone {
namespace {

const TypeSupport* find_type(const std::string& name) {
  for (const auto& t : type_supports())
    if (name == t.name) return &t;
  return nullptr;
}

std::string policy_name(dds_qos_policy_id_t id) {
  switch (id) {
    case DDS_RELIABILITY_QOS_POLICY_ID: return "RELIABILITY";
    case DDS_DURABILITY_QOS_POLICY_ID: return "DURABILITY";
    case DDS_DEADLINE_QOS_POLICY_ID: return "DEADLINE";
    case DDS_HISTORY_QOS_POLICY_ID: return "HISTORY";
    case DDS_LIVELINESS_QOS_POLICY_ID: return "LIVELINESS";
    case DDS_LIFESPAN_QOS_POLICY_ID: return "LIFESPAN";
    case DDS_OWNERSHIP_QOS_POLICY_ID: return "OWNERSHIP";
    case DDS_LATENCYBUDGET_QOS_POLICY_ID: return "LATENCY_BUDGET";
    case DDS_DESTINATIONORDER_QOS_POLICY_ID: return "DESTINATION_ORDER";
    case DDS_PRESENTATION_QOS_POLICY_ID: return "PRESENTATION";
    case DDS_DATA_REPRESENTATION_QOS_POLICY_ID: return "DATA_REPRESENTATION";
    case DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID: return "TYPE_CONSISTENCY";
    default: return "policy " + std::to_string(static_cast<int>(id));
  }
}

dds_duration_t seconds(double s) { return s > 0.0 ? static_cast<dds_duration_t>(s * 1e9) : DDS_INFINITY; }

/// Maps the neutral QoS; every field, the same way the Fast DDS backend does.
dds_qos_t* make_qos(const Qos& q) {
  dds_qos_t* qos = dds_create_qos();
  // max_blocking_time: how long a write may wait for room in the writer's
  // history. A reader that vanished without saying so (its process killed or
  // stopped) holds unacknowledged samples until its participant's lease
  // expires (10 s Cyclone, 20 s Fast DDS); at the 100 ms default the write
  // failed meanwhile and ended a healthy run (found with a second run that was
  // refused in the same namespace, issue 14). Longer than both leases: a dead
  // reader costs a pause, not the run.
  dds_qset_reliability(qos, q.reliability == Qos::Reliability::reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       DDS_SECS(kMaxBlockingSeconds));
  dds_qset_durability(qos, q.durability == Qos::Durability::transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  const dds_history_kind_t history = q.history == Qos::History::keep_all ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST;
  dds_qset_history(qos, history, q.depth);
  // What a transient-local writer keeps for late joiners is the durability
  // service's history, which Cyclone defaults to keep-last 1; Fast DDS keeps
  // the writer's history. Make it the history, as rmw_cyclonedds_cpp does.
  if (q.durability == Qos::Durability::transient_local)
    dds_qset_durability_service(qos, 0, history, q.depth, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  dds_qset_deadline(qos, seconds(q.deadline_seconds));
  dds_qset_lifespan(qos, seconds(q.lifespan_seconds));
  dds_qset_liveliness(qos, q.liveliness == Qos::Liveliness::manual_by_topic ? DDS_LIVELINESS_MANUAL_BY_TOPIC : DDS_LIVELINESS_AUTOMATIC,
                      seconds(q.liveliness_lease_seconds));
  return qos;
}

std::string loopback_config(const TransportConfig& c) {
  std::string xml = "<CycloneDDS><Domain id=\"any\"><General><Interfaces>";
  for (const auto& i : c.interfaces) xml += "<NetworkInterface address=\"" + i + "\"/>";
  xml += "</Interfaces><AllowMulticast>false</AllowMulticast></General>";
  // SPDPInterval 1 s: a participant that starts after our first announcements
  // still finds us within a second (the default is 30 s).
  xml += "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
         "<SPDPInterval>1s</SPDPInterval><Peers>";
  for (const auto& p : c.peers) xml += "<Peer address=\"" + p + "\"/>";
  xml += "</Peers></Discovery>";
  // Cap the heartbeat interval: Cyclone backs it off to 8 s towards a reader
  // that does not acknowledge the way it expects (seen with Fast DDS 2.9
  // readers), so a lost sample could wait seconds for its repair and miss the
  // plant's deadline. On loopback 50 ms costs nothing.
  // GenerateKeyhash: key hashes in the samples of keyed topics, discovery's
  // included. Without them Fast DDS 2.9 cannot tell which endpoint a
  // disposal from Cyclone is about (it logs "Ignoring Serialized Payload for
  // too large key-only data (28)" and "Received change with no Key") and keeps
  // a deleted Cyclone reader or writer matched until the Cyclone
  // participant's lease (10 s) runs out: the 10 s that DdsPair
  // fastdds_to_cyclonedds took. Our own topics have no keys, so their samples
  // do not change.
  xml += "<Internal><HeartbeatInterval min=\"5ms\" minsched=\"20ms\" max=\"50ms\">20ms</HeartbeatInterval>"
         "<GenerateKeyhash>true</GenerateKeyhash></Internal>";
  xml += "</Domain></CycloneDDS>";
  return xml;
}

/// The participant QoS of DDS Security (nullptr when it is off): Cyclone's
/// builtin plugins by library name (Debian's libddsc finds them in its own
/// plugin folder) and the credentials as file: URIs (dds_security_api_defs.h
/// names the properties).
dds_qos_t* security_qos(const SecurityConfig& s) {
  if (!s.enabled()) return nullptr;
  dds_qos_t* q = dds_create_qos();
  const auto file = [](const std::string& path) { return "file:" + path; };
  dds_qset_prop(q, "dds.sec.auth.library.path", "dds_security_auth");
  dds_qset_prop(q, "dds.sec.auth.library.init", "init_authentication");
  dds_qset_prop(q, "dds.sec.auth.library.finalize", "finalize_authentication");
  dds_qset_prop(q, "dds.sec.auth.identity_ca", file(s.identity_ca).c_str());
  dds_qset_prop(q, "dds.sec.auth.identity_certificate", file(s.identity_certificate).c_str());
  dds_qset_prop(q, "dds.sec.auth.private_key", file(s.private_key).c_str());
  dds_qset_prop(q, "dds.sec.access.library.path", "dds_security_ac");
  dds_qset_prop(q, "dds.sec.access.library.init", "init_access_control");
  dds_qset_prop(q, "dds.sec.access.library.finalize", "finalize_access_control");
  dds_qset_prop(q, "dds.sec.access.permissions_ca", file(s.permissions_ca).c_str());
  dds_qset_prop(q, "dds.sec.access.governance", file(s.governance).c_str());
  dds_qset_prop(q, "dds.sec.access.permissions", file(s.permissions).c_str());
  dds_qset_prop(q, "dds.sec.crypto.library.path", "dds_security_crypto");
  dds_qset_prop(q, "dds.sec.crypto.library.init", "init_crypto");
  dds_qset_prop(q, "dds.sec.crypto.library.finalize", "finalize_crypto");
  return q;
}

struct Callbacks {
  std::string topic;
  QosIncompatibleHandler incompatible;
  SampleHandler sample;
  const TypeSupport* type = nullptr;
  SerializedHandler serialized;
  std::vector<std::uint8_t> buffer;  // reused by on_serialized_available
  std::atomic<int> matched{0};       // a writer's matched readers, kept by on_publication_matched
};

void on_publication_matched(dds_entity_t, const dds_publication_matched_status_t st, void* arg) {
  static_cast<Callbacks*>(arg)->matched.store(static_cast<int>(st.current_count), std::memory_order_release);
}

void on_offered_incompatible(dds_entity_t, const dds_offered_incompatible_qos_status_t st, void* arg) {
  auto* cb = static_cast<Callbacks*>(arg);
  if (cb->incompatible) cb->incompatible(cb->topic, policy_name(static_cast<dds_qos_policy_id_t>(st.last_policy_id)));
}

void on_requested_incompatible(dds_entity_t, const dds_requested_incompatible_qos_status_t st, void* arg) {
  auto* cb = static_cast<Callbacks*>(arg);
  if (cb->incompatible) cb->incompatible(cb->topic, policy_name(static_cast<dds_qos_policy_id_t>(st.last_policy_id)));
}

void on_data_available(dds_entity_t reader, void* arg) {
  auto* cb = static_cast<Callbacks*>(arg);
  void* samples[32];
  dds_sample_info_t infos[32];
  for (;;) {
    samples[0] = nullptr;  // loan
    const dds_return_t n = dds_take(reader, samples, infos, 32, 32);
    if (n <= 0) break;
    for (dds_return_t i = 0; i < n; ++i)
      if (infos[i].valid_data) cb->sample(cb->type->from_dds, samples[i]);
    dds_return_loan(reader, samples, n);
  }
}

void on_serialized_available(dds_entity_t reader, void* arg) {
  auto* cb = static_cast<Callbacks*>(arg);
  for (;;) {
    ddsi_serdata* sd = nullptr;
    dds_sample_info_t info;
    if (dds_takecdr(reader, &sd, 1, &info, DDS_ANY_STATE) <= 0) break;
    if (info.valid_data) {
      const uint32_t size = ddsi_serdata_size(sd);  // includes the encapsulation header
      cb->buffer.resize(size);
      ddsi_serdata_to_ser(sd, 0, size, cb->buffer.data());
      cb->serialized(cb->buffer.data(), size);
    }
    ddsi_serdata_unref(sd);
  }
}

class CycloneWriter final : public WriterHandle {
 public:
  CycloneWriter(dds_entity_t w, const TypeSupport* t, std::unique_ptr<Callbacks> cb)
      : writer_(w), type_(t), cb_(std::move(cb)), buffer_((t->size + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t)) {}
  ~CycloneWriter() override { dds_delete(writer_); }
  bool write(const void* neutral) override {
    std::lock_guard<std::mutex> lock(mutex_);
    strings_.clear();
    type_->to_dds(neutral, buffer_.data(), strings_);
    return dds_write(writer_, buffer_.data()) == DDS_RETCODE_OK;
  }
  /// From the listener: publish() asks on every sample, and a status call
  /// takes the entity's lock each time.
  int matched_readers() const override { return cb_->matched.load(std::memory_order_acquire); }
  /// With ignore_local (DDS_IGNORELOCAL_PARTICIPANT) the listener's count is of other participants' readers.
  const std::atomic<int>& remote_readers() const override { return cb_->matched; }

 private:
  dds_entity_t writer_;
  const TypeSupport* type_;
  std::unique_ptr<Callbacks> cb_;
  std::vector<std::max_align_t> buffer_;
  std::vector<const char*> strings_;
  std::mutex mutex_;
};

class CycloneReader final : public ReaderHandle {
 public:
  CycloneReader(dds_entity_t r, std::unique_ptr<Callbacks> cb) : reader_(r), cb_(std::move(cb)) {}
  ~CycloneReader() override { dds_delete(reader_); }  // waits for a running listener
  int matched_writers() const override {
    dds_subscription_matched_status_t st{};
    dds_get_subscription_matched_status(reader_, &st);
    return static_cast<int>(st.current_count);
  }

 private:
  dds_entity_t reader_;
  std::unique_ptr<Callbacks> cb_;
};

/// The loopback domains this process made (dds_create_domain), by id, with
/// the number of backends on each. The last backend of a domain deletes it
/// right after its participant. Why: Cyclone's own threads send a deleted
/// participant's goodbyes (the disposals of its readers and writers) after
/// dds_delete() returns. mosaic_dds_probe sub exiting right after that, with
/// the domain still alive, left its Fast DDS writer waiting 10 s, for the
/// participant's lease (no disposal and no last acknowledgement arrived), in
/// 2 of 4 runs; pausing 100 ms before exiting, or deleting the domain (an
/// orderly shutdown), made it 0 of 6 each.
struct Domains {
  std::mutex mutex;
  std::map<int, std::pair<dds_entity_t, int>> made;  // id -> (domain, backends)
};
Domains& domains() {
  static Domains* d = new Domains;  // never destroyed: backends may outlive static destruction
  return *d;
}

class CycloneBackend final : public Backend {
 public:
  /// domain_id: the loopback domain this backend counts on (-1: none).
  CycloneBackend(dds_entity_t participant, int domain_id) : participant_(participant), domain_id_(domain_id) {}
  ~CycloneBackend() override {
    dds_delete(participant_);
    if (domain_id_ < 0) return;
    Domains& d = domains();
    std::lock_guard<std::mutex> lock(d.mutex);
    auto it = d.made.find(domain_id_);
    if (it != d.made.end() && --it->second.second == 0) {
      dds_delete(it->second.first);
      d.made.erase(it);
    }
  }
  std::string vendor() const override { return "cyclonedds"; }
  std::vector<std::string> types() const override {
    std::vector<std::string> t;
    for (const auto& s : type_supports()) t.push_back(s.name);
    return t;
  }

  std::unique_ptr<WriterHandle> create_writer(const std::string& topic, const std::string& type, const Qos& q,
                                              QosIncompatibleHandler on_incompatible, bool ignore_local) override {
    const TypeSupport* ts = require(type);
    auto cb = std::unique_ptr<Callbacks>(new Callbacks{topic, std::move(on_incompatible), {}, ts, {}, {}, {0}});
    dds_listener_t* l = dds_create_listener(cb.get());
    dds_lset_offered_incompatible_qos(l, on_offered_incompatible);
    dds_lset_publication_matched(l, on_publication_matched);
    dds_qos_t* qos = make_qos(q);
    if (ignore_local) dds_qset_ignorelocal(qos, DDS_IGNORELOCAL_PARTICIPANT);
    const dds_entity_t w = dds_create_writer(publisher(), topic_for(topic, ts), qos, l);
    dds_delete_qos(qos);
    dds_delete_listener(l);
    if (w < 0) throw std::runtime_error("cyclonedds: cannot create a writer on " + topic + ": " + dds_strretcode(w));
    return std::make_unique<CycloneWriter>(w, ts, std::move(cb));
  }

  void flush(double seconds) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (publisher_ > 0) dds_wait_for_acks(publisher_, static_cast<dds_duration_t>(seconds * 1e9));  // every writer under it
  }

  std::unique_ptr<ReaderHandle> create_reader(const std::string& topic, const std::string& type, const Qos& q,
                                              SampleHandler on_sample, QosIncompatibleHandler on_incompatible,
                                              bool ignore_local) override {
    const TypeSupport* ts = require(type);
    return make_reader(std::unique_ptr<Callbacks>(new Callbacks{topic, std::move(on_incompatible), std::move(on_sample), ts, {}, {}, {0}}),
                       q, on_data_available, ignore_local);
  }

  std::unique_ptr<ReaderHandle> create_serialized_reader(const std::string& topic, const std::string& type, const Qos& q,
                                                         SerializedHandler on_sample,
                                                         QosIncompatibleHandler on_incompatible) override {
    const TypeSupport* ts = require(type);
    return make_reader(std::unique_ptr<Callbacks>(new Callbacks{topic, std::move(on_incompatible), {}, ts, std::move(on_sample), {}, {0}}),
                       q, on_serialized_available, false);
  }

 private:
  /// A reader whose listener hands data to `on_data` with `cb` (which it keeps).
  std::unique_ptr<ReaderHandle> make_reader(std::unique_ptr<Callbacks> cb, const Qos& q, dds_on_data_available_fn on_data,
                                            bool ignore_local) {
    dds_listener_t* l = dds_create_listener(cb.get());
    dds_lset_requested_incompatible_qos(l, on_requested_incompatible);
    dds_lset_data_available(l, on_data);
    dds_qos_t* qos = make_qos(q);
    if (ignore_local) dds_qset_ignorelocal(qos, DDS_IGNORELOCAL_PARTICIPANT);
    const dds_entity_t r = dds_create_reader(participant_, topic_for(cb->topic, cb->type), qos, l);
    dds_delete_qos(qos);
    dds_delete_listener(l);
    if (r < 0) throw std::runtime_error("cyclonedds: cannot create a reader on " + cb->topic + ": " + dds_strretcode(r));
    return std::make_unique<CycloneReader>(r, std::move(cb));
  }

  const TypeSupport* require(const std::string& type) const {
    const TypeSupport* ts = find_type(type);
    if (!ts) throw std::runtime_error("cyclonedds: unknown message type '" + type + "'");
    return ts;
  }
  dds_entity_t topic_for(const std::string& name, const TypeSupport* ts) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    const dds_entity_t t = dds_create_topic(participant_, ts->descriptor, name.c_str(), nullptr, nullptr);
    if (t < 0) throw std::runtime_error("cyclonedds: cannot create topic " + name + ": " + dds_strretcode(t));
    topics_[name] = t;
    return t;
  }

  dds_entity_t publisher() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (publisher_ <= 0) publisher_ = dds_create_publisher(participant_, nullptr, nullptr);
    return publisher_;
  }

  dds_entity_t participant_;
  int domain_id_;
  dds_entity_t publisher_ = 0;
  std::map<std::string, dds_entity_t> topics_;
  std::mutex mutex_;
};

}  // namespace
}  // namespace mosaic::bridge::cyclone

extern "C" mosaic::bridge::Backend* mosaic_bridge_create_backend(const mosaic::bridge::TransportConfig* config,
                                                                 std::string* error) {
  using namespace mosaic::bridge::cyclone;
  const bool vendor_file = config->honour_vendor_environment && std::getenv("CYCLONEDDS_URI");
  if (config->shared_memory) {
    // Cyclone's shared memory (iceoryx; Debian's build has it) carries only
    // fixed-size types and needs the iox-roudi daemon; every mosaic message
    // has sequences or strings, so it would never carry one.
    *error = "shared_memory: Cyclone DDS's shared memory (iceoryx) carries only fixed-size types and every mosaic "
             "message has sequences or strings; shared_memory works with fastdds only";
    return nullptr;
  }
  int counted_domain = -1;
  if (!vendor_file && config->unicast()) {
    Domains& ds = domains();
    std::lock_guard<std::mutex> lock(ds.mutex);
    auto it = ds.made.find(config->domain_id);
    if (it != ds.made.end()) {
      ++it->second.second;
    } else {
      const std::string xml = loopback_config(*config);
      const dds_entity_t d = dds_create_domain(static_cast<dds_domainid_t>(config->domain_id), xml.c_str());
      if (d < 0 && d != DDS_RETCODE_PRECONDITION_NOT_MET) {  // "already exists" (made outside the bridge) is fine
        *error = std::string("cannot create the loopback domain: ") + dds_strretcode(d);
        return nullptr;
      }
      if (d > 0) ds.made[config->domain_id] = {d, 1};
    }
    if (ds.made.count(config->domain_id)) counted_domain = config->domain_id;
  } else if (!vendor_file && config->profile != "lan") {
    *error = "unknown transport profile '" + config->profile + "' (expected loopback, unicast or lan)";
    return nullptr;
  }
  dds_qos_t* pqos = security_qos(config->security);
  const dds_entity_t pp = dds_create_participant(static_cast<dds_domainid_t>(config->domain_id), pqos, nullptr);
  if (pqos) dds_delete_qos(pqos);
  if (pp < 0) {
    *error = std::string("cannot create a participant: ") + dds_strretcode(pp) +
             (config->security.enabled() ? " (DDS Security on: Cyclone's log on stderr names the credential it refused)" : "");
    if (counted_domain >= 0) {
      Domains& ds = domains();
      std::lock_guard<std::mutex> lock(ds.mutex);
      auto it = ds.made.find(counted_domain);
      if (--it->second.second == 0) {
        dds_delete(it->second.first);
        ds.made.erase(it);
      }
    }
    return nullptr;
  }
  return new CycloneBackend(pp, counted_domain);
}
