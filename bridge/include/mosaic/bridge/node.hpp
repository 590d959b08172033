// The neutral pub/sub API components use: a Node on a backend, typed
// Publisher<T> and Subscription<T>, and a single-threaded executor that runs
// subscription callbacks. T is a neutral message struct (mosaic/msg/*.hpp).
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <typeindex>
#include <utility>
#include <vector>
#include <string>

#include "mosaic/bridge/backend.hpp"

namespace mosaic::bridge {

struct BridgeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The vendor to use, highest first: `flag` (from --dds), MOSAIC_DDS_VENDOR,
/// RMW_IMPLEMENTATION (rmw_fastrtps_cpp, rmw_cyclonedds_cpp), else cyclonedds.
/// Throws BridgeError naming the bad value and its source.
std::string select_vendor(const std::string& flag = "");

/// Loads libmosaic_bridge_<vendor>.so (from MOSAIC_BRIDGE_PATH, else the
/// executable's ../lib) and creates its participant. Throws BridgeError.
std::shared_ptr<Backend> load_backend(const std::string& vendor, const TransportConfig& config);

/// ROS 2 topic name mangling: "rt/<namespace>/<name>" (namespace may be empty).
std::string ros_topic(const std::string& ns, const std::string& name);

/// Runs callbacks posted from vendor threads on the thread that spins.
class Executor {
 public:
  void post(std::function<void()> work);
  /// Runs posted work until `timeout` passes with nothing to do, or `until` is true.
  void spin_for(std::chrono::duration<double> timeout);
  /// Runs everything posted so far; waits up to `timeout` for the first item.
  int spin_some(std::chrono::duration<double> timeout);
  void stop();

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  bool stopped_ = false;
};

/// In-process delivery, as rclcpp's intra-process manager does: a sample
/// published in this process reaches this process's subscriptions of the
/// same topic as a shared, immutable object, without serialisation; DDS
/// carries it only when a reader in another participant is matched.
class IntraProcess {
 public:
  using Deliver = std::function<void(const std::shared_ptr<const void>&)>;
  static IntraProcess& instance();
  int add(const std::string& topic, std::type_index type, Deliver deliver);
  /// A publisher of this process (no delivery function): counted by count_publishers.
  int add_publisher(const std::string& topic, std::type_index type);
  void remove(int id);
  int count(const std::string& topic, std::type_index type) const;
  int count_publishers(const std::string& topic, std::type_index type) const;
  void publish(const std::string& topic, std::type_index type, const std::shared_ptr<const void>& msg) const;

 private:
  struct Entry {
    int id;
    std::string topic;
    std::type_index type;
    Deliver deliver;  // empty for a publisher
  };
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
  int next_id_ = 1;
};

template <class T>
class Publisher {
 public:
  /// durable: a transient-local topic; every sample goes into the DDS
  /// writer's history for late joiners, even with no remote reader yet.
  Publisher(std::unique_ptr<WriterHandle> w, std::string topic, bool intra_process, bool durable = false)
      : writer_(std::move(w)), topic_(std::move(topic)), intra_(intra_process), durable_(durable) {
    if (intra_) intra_id_ = IntraProcess::instance().add_publisher(topic_, typeid(T));
  }
  ~Publisher() {
    if (intra_id_) IntraProcess::instance().remove(intra_id_);
  }
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;
  void publish(const T& msg) {
    if (intra_) {
      auto& ipm = IntraProcess::instance();
      if (ipm.count(topic_, typeid(T)) > 0) ipm.publish(topic_, typeid(T), std::make_shared<const T>(msg));
      if (!durable_ && writer_->matched_readers() == 0) return;  // no reader outside this participant
    }
    if (!writer_->write(&msg)) throw BridgeError("publishing on " + topic_ + " failed");
  }
  /// Readers in other participants, plus this process's subscriptions when
  /// delivering in-process.
  int matched_readers() const {
    return writer_->matched_readers() + (intra_ ? IntraProcess::instance().count(topic_, typeid(T)) : 0);
  }
  /// Waits until at least n readers are matched, so no sample is lost to discovery.
  bool wait_for_readers(int n, std::chrono::duration<double> timeout) const {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (matched_readers() < n) {
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }
  const std::string& topic() const { return topic_; }

 private:
  std::unique_ptr<WriterHandle> writer_;
  std::string topic_;
  bool intra_;
  bool durable_;
  int intra_id_ = 0;
};

template <class T>
class Subscription {
 public:
  explicit Subscription(std::string topic) : topic_(std::move(topic)) {}
  ~Subscription() {
    if (intra_id_) IntraProcess::instance().remove(intra_id_);
  }
  void attach(std::unique_ptr<ReaderHandle> r) { reader_ = std::move(r); }
  void attach_intra_process(int id) { intra_id_ = id; }
  /// Writers in other participants, plus this process's publishers when
  /// delivering in-process.
  int matched_writers() const {
    return reader_->matched_writers() + (intra_id_ ? IntraProcess::instance().count_publishers(topic_, typeid(T)) : 0);
  }
  const std::string& topic() const { return topic_; }

 private:
  std::unique_ptr<ReaderHandle> reader_;
  std::string topic_;
  int intra_id_ = 0;
};

class Node {
 public:
  /// intra_process: deliver to this process's subscriptions without DDS
  /// (the default); false sends every sample through the vendor.
  Node(std::shared_ptr<Backend> backend, std::string ns, std::string name, std::shared_ptr<Executor> executor = nullptr,
       bool intra_process = true);

  const std::string& name() const { return name_; }
  const std::string& ns() const { return ns_; }
  Backend& backend() { return *backend_; }
  Executor& executor() { return *executor_; }
  std::shared_ptr<Executor> executor_ptr() { return executor_; }

  /// Per-topic QoS changes (ROS 2 qos_overrides, keyed by "/ns/topic"),
  /// applied to every publisher and subscription this node creates from now.
  void set_qos_overrides(QosOverrides o) { overrides_ = std::move(o); }
  /// The QoS a publisher / subscription of `topic` gets for the asked `qos`.
  Qos publisher_qos(const std::string& topic, const Qos& qos) const { return overrides_.for_publisher(ros_name(topic), qos); }
  Qos subscription_qos(const std::string& topic, const Qos& qos) const { return overrides_.for_subscription(ros_name(topic), qos); }
  /// "/ns/topic", the name ROS 2 tools show (and qos_overrides use).
  std::string ros_name(const std::string& topic) const { return ros_topic(ns_, topic).substr(2); }

  /// Called with (topic, policy) when a peer's QoS is incompatible.
  void on_qos_incompatible(QosIncompatibleHandler h) { *qos_handler_ptr_ = std::move(h); }

  template <class T>
  std::shared_ptr<Publisher<T>> create_publisher(const std::string& topic, const Qos& asked) {
    const std::string wire = ros_topic(ns_, topic);
    const Qos qos = publisher_qos(topic, asked);
    return std::make_shared<Publisher<T>>(backend_->create_writer(wire, T::kName, qos, qos_handler(), intra_), wire, intra_,
                                          qos.durability == Qos::Durability::transient_local);
  }

  /// `callback` runs on the executor's thread, never on a vendor thread.
  template <class T>
  std::shared_ptr<Subscription<T>> create_subscription(const std::string& topic, const Qos& asked,
                                                       std::function<void(const T&)> callback) {
    const std::string wire = ros_topic(ns_, topic);
    const Qos qos = subscription_qos(topic, asked);
    auto sub = std::make_shared<Subscription<T>>(wire);
    std::weak_ptr<Executor> ex = executor_;
    auto handler = [ex, callback](FromVendor convert, const void* sample) {
      auto msg = std::make_shared<T>();
      convert(sample, msg.get());
      if (auto e = ex.lock()) e->post([callback, msg] { callback(*msg); });
    };
    sub->attach(backend_->create_reader(wire, T::kName, qos, handler, qos_handler(), intra_));
    if (intra_) {
      sub->attach_intra_process(IntraProcess::instance().add(wire, typeid(T), [ex, callback](const std::shared_ptr<const void>& m) {
        auto msg = std::static_pointer_cast<const T>(m);
        if (auto e = ex.lock()) e->post([callback, msg] { callback(*msg); });
      }));
    }
    return sub;
  }

 private:
  QosIncompatibleHandler qos_handler();

  std::shared_ptr<Backend> backend_;
  std::string ns_, name_;
  std::shared_ptr<Executor> executor_;
  bool intra_ = true;
  QosOverrides overrides_;
  std::shared_ptr<QosIncompatibleHandler> qos_handler_ptr_ = std::make_shared<QosIncompatibleHandler>();
};

}  // namespace mosaic::bridge
