// eProsima Fast DDS 2.9 backend of the bridge.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>

#include "fastdds_types.hpp"
#include "mosaic/bridge/backend.hpp"

namespace mosaic::bridge::fastdds {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

const TypeSupport* find_type(const std::string& name) {
  for (const auto& t : type_supports())
    if (name == t.name) return &t;
  return nullptr;
}

std::string policy_name(dds::QosPolicyId_t id) {
  switch (id) {
    case dds::RELIABILITY_QOS_POLICY_ID: return "RELIABILITY";
    case dds::DURABILITY_QOS_POLICY_ID: return "DURABILITY";
    case dds::DEADLINE_QOS_POLICY_ID: return "DEADLINE";
    case dds::HISTORY_QOS_POLICY_ID: return "HISTORY";
    case dds::LIVELINESS_QOS_POLICY_ID: return "LIVELINESS";
    case dds::OWNERSHIP_QOS_POLICY_ID: return "OWNERSHIP";
    case dds::LATENCYBUDGET_QOS_POLICY_ID: return "LATENCY_BUDGET";
    case dds::DESTINATIONORDER_QOS_POLICY_ID: return "DESTINATION_ORDER";
    case dds::PRESENTATION_QOS_POLICY_ID: return "PRESENTATION";
    case dds::DATAREPRESENTATION_QOS_POLICY_ID: return "DATA_REPRESENTATION";
    case dds::TYPECONSISTENCYENFORCEMENT_QOS_POLICY_ID: return "TYPE_CONSISTENCY";
    default: return "policy " + std::to_string(static_cast<int>(id));
  }
}

eprosima::fastrtps::Duration_t seconds(double s) {
  return s > 0.0 ? eprosima::fastrtps::Duration_t(s) : eprosima::fastrtps::c_TimeInfinite;
}

/// Maps the neutral QoS; every field, the same way the Cyclone backend does.
template <class EntityQos>
void apply(const Qos& q, EntityQos& e) {
  e.reliability().kind = q.reliability == Qos::Reliability::reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  // Outlives a vanished reader's lease (see kMaxBlockingSeconds).
  e.reliability().max_blocking_time = seconds(kMaxBlockingSeconds);
  e.durability().kind = q.durability == Qos::Durability::transient_local ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  e.history().kind = q.history == Qos::History::keep_all ? dds::KEEP_ALL_HISTORY_QOS : dds::KEEP_LAST_HISTORY_QOS;
  e.history().depth = q.depth;
  if (q.history == Qos::History::keep_all) {
    // Fast DDS bounds keep-all at 5000 samples by default and then blocks the
    // writer; unacknowledged samples are few with a 50 ms heartbeat, but a
    // starved reader must not stall the writer.
    e.resource_limits().max_samples = 1000000;
    e.resource_limits().max_samples_per_instance = 1000000;
  }
  e.deadline().period = seconds(q.deadline_seconds);
  e.lifespan().duration = seconds(q.lifespan_seconds);
  e.liveliness().kind = q.liveliness == Qos::Liveliness::manual_by_topic ? dds::MANUAL_BY_TOPIC_LIVELINESS_QOS
                                                                          : dds::AUTOMATIC_LIVELINESS_QOS;
  e.liveliness().lease_duration = seconds(q.liveliness_lease_seconds);
  if (q.liveliness_lease_seconds > 0.0)  // assert well within the lease (Fast DDS's default period is infinite-ish)
    e.liveliness().announcement_period = seconds(q.liveliness_lease_seconds / 3.0);
}

/// MOSAIC_FASTDDS_TYPE_INFORMATION=1: announce XTypes type information (see require()).
bool type_information_enabled() {
  const char* v = std::getenv("MOSAIC_FASTDDS_TYPE_INFORMATION");
  return v && std::string(v) == "1";
}

/// True when the instance handle (a GUID) belongs to participant `prefix`.
bool same_participant(const eprosima::fastrtps::rtps::InstanceHandle_t& h, const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) {
  return eprosima::fastrtps::rtps::iHandle2GUID(h).guidPrefix == prefix;
}

class WriterListener final : public dds::DataWriterListener {
 public:
  WriterListener(std::string topic, QosIncompatibleHandler h, eprosima::fastrtps::rtps::GuidPrefix_t own)
      : topic_(std::move(topic)), h_(std::move(h)), own_(own) {}
  void on_offered_incompatible_qos(dds::DataWriter*, const dds::OfferedIncompatibleQosStatus& st) override {
    if (h_) h_(topic_, policy_name(st.last_policy_id));
  }
  /// Fast DDS 2.9 cannot list matched readers (get_matched_subscriptions is
  /// unsupported), so remote ones are counted from the match events.
  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& st) override {
    if (same_participant(st.last_subscription_handle, own_)) return;
    remote_.fetch_add(st.current_count_change, std::memory_order_acq_rel);
  }
  /// Read on every in-process publish (Publisher::write_to_dds): an atomic, not a lock.
  const std::atomic<int>& remote() const { return remote_; }

 private:
  std::string topic_;
  QosIncompatibleHandler h_;
  eprosima::fastrtps::rtps::GuidPrefix_t own_;
  std::atomic<int> remote_{0};
};

class ReaderListener final : public dds::DataReaderListener {
 public:
  ReaderListener(std::string topic, const TypeSupport* t, SampleHandler s, QosIncompatibleHandler h, bool ignore_local,
                 eprosima::fastrtps::rtps::GuidPrefix_t own)
      : topic_(std::move(topic)), type_(t), sample_(std::move(s)), h_(std::move(h)), data_(t->create()),
        ignore_local_(ignore_local), own_(own) {}
  ~ReaderListener() override { type_->destroy(data_); }
  void on_data_available(dds::DataReader* reader) override {
    std::lock_guard<std::mutex> lock(mutex_);
    dds::SampleInfo info;
    while (reader->take_next_sample(data_, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data && !(ignore_local_ && same_participant(info.publication_handle, own_))) sample_(type_->from_dds, data_);
  }
  void on_requested_incompatible_qos(dds::DataReader*, const dds::RequestedIncompatibleQosStatus& st) override {
    if (h_) h_(topic_, policy_name(st.last_policy_id));
  }

 private:
  std::string topic_;
  const TypeSupport* type_;
  SampleHandler sample_;
  QosIncompatibleHandler h_;
  void* data_;
  bool ignore_local_;
  eprosima::fastrtps::rtps::GuidPrefix_t own_;
  std::mutex mutex_;
};

/// The type support of a serialised reader: deserialize() keeps the payload
/// as it arrived (encapsulation header first) in a std::vector<uint8_t>.
class SerializedType final : public dds::TopicDataType {
 public:
  explicit SerializedType(const char* wire_name) {
    setName(wire_name);
    m_typeSize = 64 * 1024;  // the largest payload buffered without reallocation; larger ones grow
    m_isGetKeyDefined = false;
  }
  bool serialize(void*, eprosima::fastrtps::rtps::SerializedPayload_t*) override { return false; }  // read-only
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    auto* bytes = static_cast<std::vector<std::uint8_t>*>(data);
    bytes->assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<uint32_t()> getSerializedSizeProvider(void*) override {
    return [] { return 0u; };
  }
  void* createData() override { return new std::vector<std::uint8_t>(); }
  void deleteData(void* data) override { delete static_cast<std::vector<std::uint8_t>*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

class SerializedListener final : public dds::DataReaderListener {
 public:
  SerializedListener(std::string topic, SerializedHandler s, QosIncompatibleHandler h)
      : topic_(std::move(topic)), sample_(std::move(s)), h_(std::move(h)) {}
  void on_data_available(dds::DataReader* reader) override {
    std::lock_guard<std::mutex> lock(mutex_);
    dds::SampleInfo info;
    while (reader->take_next_sample(&bytes_, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) sample_(bytes_.data(), bytes_.size());
  }
  void on_requested_incompatible_qos(dds::DataReader*, const dds::RequestedIncompatibleQosStatus& st) override {
    if (h_) h_(topic_, policy_name(st.last_policy_id));
  }

 private:
  std::string topic_;
  SerializedHandler sample_;
  QosIncompatibleHandler h_;
  std::vector<std::uint8_t> bytes_;
  std::mutex mutex_;
};

class FastWriter final : public WriterHandle {
 public:
  FastWriter(dds::Publisher* pub, dds::DataWriter* w, const TypeSupport* t, std::unique_ptr<WriterListener> l, bool ignore_local)
      : pub_(pub), writer_(w), type_(t), listener_(std::move(l)), data_(t->create()), ignore_local_(ignore_local) {}
  ~FastWriter() override {
    pub_->delete_datawriter(writer_);
    type_->destroy(data_);
  }
  bool write(const void* neutral) override {
    std::lock_guard<std::mutex> lock(mutex_);
    type_->to_dds(neutral, data_);
    return writer_->write(data_);
  }
  int matched_readers() const override {
    if (ignore_local_) return listener_->remote().load(std::memory_order_acquire);
    dds::PublicationMatchedStatus st;
    writer_->get_publication_matched_status(st);
    return st.current_count;
  }
  const std::atomic<int>& remote_readers() const override { return listener_->remote(); }

 private:
  dds::Publisher* pub_;
  dds::DataWriter* writer_;
  const TypeSupport* type_;
  std::unique_ptr<WriterListener> listener_;
  void* data_;
  bool ignore_local_;
  std::mutex mutex_;
};

class FastReader final : public ReaderHandle {
 public:
  FastReader(dds::Subscriber* sub, dds::DataReader* r, std::unique_ptr<dds::DataReaderListener> l)
      : sub_(sub), reader_(r), listener_(std::move(l)) {}
  ~FastReader() override {
    reader_->set_listener(nullptr);
    sub_->delete_datareader(reader_);
  }
  int matched_writers() const override {
    dds::SubscriptionMatchedStatus st;
    reader_->get_subscription_matched_status(st);
    return st.current_count;
  }

 private:
  dds::Subscriber* sub_;
  dds::DataReader* reader_;
  std::unique_ptr<dds::DataReaderListener> listener_;
};

class FastBackend final : public Backend {
 public:
  explicit FastBackend(dds::DomainParticipant* p) : participant_(p) {
    publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  }
  void flush(double seconds) override {
    publisher_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(seconds));
  }
  ~FastBackend() override {
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  std::string vendor() const override { return "fastdds"; }
  std::vector<std::string> types() const override {
    std::vector<std::string> t;
    for (const auto& s : type_supports()) t.push_back(s.name);
    return t;
  }

  std::unique_ptr<WriterHandle> create_writer(const std::string& topic, const std::string& type, const Qos& q,
                                              QosIncompatibleHandler on_incompatible, bool ignore_local) override {
    const TypeSupport* ts = require(type);
    dds::Topic* t = topic_for(topic, ts);
    dds::DataWriterQos wq = publisher_->get_default_datawriter_qos();
    apply(q, wq);
    // Heartbeat every 50 ms (Fast DDS's default is 3 s): a sample lost when a
    // starved process's receive buffer overflows is repaired at the next
    // heartbeat, and lock-step waits for every sample.
    wq.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0.05);
    auto listener = std::make_unique<WriterListener>(topic, std::move(on_incompatible), participant_->guid().guidPrefix);
    dds::DataWriter* w = publisher_->create_datawriter(t, wq, listener.get(), dds::StatusMask::all());
    if (!w) throw std::runtime_error("fastdds: cannot create a writer on " + topic);
    return std::make_unique<FastWriter>(publisher_, w, ts, std::move(listener), ignore_local);
  }

  std::unique_ptr<ReaderHandle> create_reader(const std::string& topic, const std::string& type, const Qos& q,
                                              SampleHandler on_sample, QosIncompatibleHandler on_incompatible,
                                              bool ignore_local) override {
    const TypeSupport* ts = require(type);
    dds::Topic* t = topic_for(topic, ts);
    dds::DataReaderQos rq = subscriber_->get_default_datareader_qos();
    apply(q, rq);
    auto listener = std::make_unique<ReaderListener>(topic, ts, std::move(on_sample), std::move(on_incompatible), ignore_local,
                                                     participant_->guid().guidPrefix);
    dds::DataReader* r = subscriber_->create_datareader(t, rq, listener.get(), dds::StatusMask::all());
    if (!r) throw std::runtime_error("fastdds: cannot create a reader on " + topic);
    return std::make_unique<FastReader>(subscriber_, r, std::move(listener));
  }

  std::unique_ptr<ReaderHandle> create_serialized_reader(const std::string& topic, const std::string& type, const Qos& q,
                                                         SerializedHandler on_sample,
                                                         QosIncompatibleHandler on_incompatible) override {
    const TypeSupport* ts = find_type(type);
    if (!ts) throw std::runtime_error("fastdds: unknown message type '" + type + "'");
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (registered_.count(ts->name))
        throw std::runtime_error(std::string("fastdds: a serialised reader of ") + ts->ros_type +
                                 " needs a participant without typed endpoints of that type");
      if (!registered_.count(serialized_key(ts))) {
        dds::TypeSupport support(new SerializedType(ts->ros_type));
        if (support.register_type(participant_) != ReturnCode_t::RETCODE_OK)
          throw std::runtime_error(std::string("fastdds: cannot register type ") + ts->ros_type);
        registered_[serialized_key(ts)] = support;
      }
    }
    dds::Topic* t = topic_for(topic, ts);
    dds::DataReaderQos rq = subscriber_->get_default_datareader_qos();
    apply(q, rq);
    auto listener = std::make_unique<SerializedListener>(topic, std::move(on_sample), std::move(on_incompatible));
    dds::DataReader* r = subscriber_->create_datareader(t, rq, listener.get(), dds::StatusMask::all());
    if (!r) throw std::runtime_error("fastdds: cannot create a reader on " + topic);
    return std::make_unique<FastReader>(subscriber_, r, std::move(listener));
  }

 private:
  const TypeSupport* require(const std::string& type) {
    const TypeSupport* ts = find_type(type);
    if (!ts) throw std::runtime_error("fastdds: unknown message type '" + type + "'");
    std::lock_guard<std::mutex> lock(mutex_);
    if (registered_.count(serialized_key(ts)))
      throw std::runtime_error(std::string("fastdds: ") + ts->ros_type + " is taken by a serialised reader in this participant");
    if (!registered_.count(ts->name)) {
      dds::TypeSupport support = ts->make_type();
      // XTypes type information in discovery is opt-in: Cyclone DDS (0.10 and
      // the 11.x of the cyclonedds Python tool) rejects the PID_TYPE_INFORMATION
      // that Fast DDS 2.9 sends as invalid and then ignores the whole endpoint,
      // so a mixed-vendor run would never match. rmw_fastrtps_cpp leaves it off
      // for the same reason. MOSAIC_FASTDDS_TYPE_INFORMATION=1 turns it on for
      // Fast-DDS-only deployments (type lookup is served either way).
      const bool type_information = type_information_enabled();
      if (type_information) ts->register_type_object();
      support->auto_fill_type_information(type_information);
      support->auto_fill_type_object(false);
      if (support.register_type(participant_) != ReturnCode_t::RETCODE_OK)
        throw std::runtime_error(std::string("fastdds: cannot register type ") + ts->ros_type);
      registered_[ts->name] = support;
    }
    return ts;
  }
  /// Where a serialised reader's type support is registered (one per type name).
  static std::string serialized_key(const TypeSupport* ts) { return std::string("serialized:") + ts->name; }

  /// The topic `name` of type ts (registered, typed or serialised, under its wire name).
  dds::Topic* topic_for(const std::string& name, const TypeSupport* ts) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    dds::Topic* t = participant_->create_topic(name, ts->ros_type, dds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error("fastdds: cannot create topic " + name);
    topics_[name] = t;
    return t;
  }

  dds::DomainParticipant* participant_;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, dds::TypeSupport> registered_;
  std::map<std::string, dds::Topic*> topics_;
  std::mutex mutex_;
};

/// The shipped loopback profile: one UDPv4 transport allowed only on the
/// listed interfaces, unicast locators there (port 0: Fast DDS assigns the
/// well-known ports), no multicast, and initial peers at the metatraffic
/// unicast ports of participants 0..29 (7410 + 250 d + 2 i, the same formula
/// Cyclone uses), so Fast DDS and Cyclone participants find each other.
void loopback_qos(const TransportConfig& c, dds::DomainParticipantQos& q) {
  q.transport().use_builtin_transports = false;
  // Shared memory first, as in Fast DDS's builtin set: transports pick a
  // reader's locators in the order they were registered.
  if (c.shared_memory)
    q.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  for (const auto& i : c.interfaces) udp->interfaceWhiteList.emplace_back(i);
  q.transport().user_transports.push_back(udp);
  auto& b = q.wire_protocol().builtin;
  // Announce every second and expire after 5 s (defaults 3 s and 20 s): on
  // loopback a participant that died without saying goodbye (or whose
  // goodbye was lost) is noticed within seconds, by peers and by tools.
  b.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(5, 0);
  b.discovery_config.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(1, 0);
  b.metatrafficMulticastLocatorList.clear();
  b.metatrafficUnicastLocatorList.clear();
  b.initialPeersList.clear();
  q.wire_protocol().default_multicast_locator_list.clear();
  q.wire_protocol().default_unicast_locator_list.clear();
  for (const auto& i : c.interfaces) {
    Locator_t l;
    IPLocator::setIPv4(l, i);
    l.port = 0;
    b.metatrafficUnicastLocatorList.push_back(l);
    // With shared memory the user-data list stays empty: Fast DDS then fills
    // it from every transport, UDP on the allowed interfaces only and a
    // shared-memory locator carrying this host's id. Listing only the UDP
    // locators here left the shared-memory transport registered but unused
    // (a sweep sent as many UDP datagrams with it as without). Discovery
    // stays on UDP (the list above), so Cyclone peers and tools still match;
    // a same-host Fast DDS reader is then written to through shared memory.
    if (!c.shared_memory) q.wire_protocol().default_unicast_locator_list.push_back(l);
  }
  for (const auto& p : c.peers)
    for (int idx = 0; idx < 30; ++idx) {
      Locator_t l;
      IPLocator::setIPv4(l, p);
      l.port = static_cast<uint32_t>(7410 + 250 * c.domain_id + 2 * idx);
      b.initialPeersList.push_back(l);
    }
}

/// DDS Security with Fast DDS's builtin plugins (built into Debian's
/// libfastrtps 2.9): participant properties, the credentials as file:// URIs.
void security_qos(const SecurityConfig& s, dds::DomainParticipantQos& q) {
  if (!s.enabled()) return;
  auto& p = q.properties().properties();
  const auto file = [](const std::string& path) { return "file://" + path; };
  p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file(s.identity_ca));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(s.identity_certificate));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file(s.private_key));
  p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file(s.permissions_ca));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file(s.governance));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file(s.permissions));
  p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

/// Participant index for the loopback profile. Cyclone's automatic indices
/// start at 0 and bind the wildcard address, Fast DDS binds 127.0.0.1: if both
/// took the same index at the same moment, unicast discovery to that port
/// would reach only one of them. Fast DDS participants therefore take indices
/// from 15 up, each held by a lock file for the life of the process, so
/// concurrent starts on one host never pick the same one. Returns -1 if none is free.
int claim_participant_index(int domain) {
  for (int idx = 15; idx < 30; ++idx) {
    const std::string path = "/tmp/mosaic-fastdds-d" + std::to_string(domain) + "-p" + std::to_string(idx) + ".lock";
    const int fd = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return idx;  // fd stays open: the lock lives with the process
    ::close(fd);
  }
  return -1;
}

}  // namespace
}  // namespace mosaic::bridge::fastdds

extern "C" mosaic::bridge::Backend* mosaic_bridge_create_backend(const mosaic::bridge::TransportConfig* config,
                                                                 std::string* error) {
  namespace fdds = eprosima::fastdds::dds;
  using mosaic::bridge::fastdds::FastBackend;
  using mosaic::bridge::fastdds::loopback_qos;
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos q = factory->get_default_participant_qos();
  const bool vendor_file = config->honour_vendor_environment && std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  if (!vendor_file) {
    if (config->unicast()) {
      loopback_qos(*config, q);
      const int idx = mosaic::bridge::fastdds::claim_participant_index(config->domain_id);
      if (idx < 0) {
        *error = "no free participant index in 15..29 on domain " + std::to_string(config->domain_id);
        return nullptr;
      }
      q.wire_protocol().participant_id = idx;
    } else if (config->profile != "lan") {
      *error = "unknown transport profile '" + config->profile + "' (expected loopback, unicast or lan)";
      return nullptr;
    }
  }
  q.name("mosaic");
  mosaic::bridge::fastdds::security_qos(config->security, q);
  // Answer XTypes type lookup requests, so a dynamic tool can learn the type
  // of a live topic from its TypeIdentifier (see README, "Watching a run").
  q.wire_protocol().builtin.typelookup_config.use_server = true;
  fdds::DomainParticipant* p = factory->create_participant(config->domain_id, q);
  if (!p) {
    *error = "cannot create a participant on domain " + std::to_string(config->domain_id) +
             (config->security.enabled() ? " (DDS Security on: a credential was refused; Fast DDS logs which with its error log on)" : "");
    return nullptr;
  }
  return new FastBackend(p);
}
