// The neutral pub/sub API components use: a Node on a backend, typed
// Publisher<T> and Subscription<T>, and a single-threaded executor that runs
// subscription callbacks. T is a neutral message struct (mosaic/msg/*.hpp).
#pragma once

#include <atomic>
#include <chrono>
#include <map>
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

/// A subscription's callback as the executor sees it: called with the message
/// (shared and immutable: the publisher's own sample in this process).
class Delivery {
 public:
  virtual ~Delivery() = default;
  virtual void deliver(const std::shared_ptr<const void>& msg) const = 0;
};

namespace detail {
/// A first-in first-out queue in one ring of slots (a power of two of them)
/// that grows, doubling, when full and never shrinks: once it has held the
/// deepest queue of a run, pushing and popping allocate nothing (a
/// std::deque allocates and frees a block every few items: about once every
/// two lock-step control steps for a strand's queue).
template <class T>
class FifoRing {
 public:
  bool empty() const { return size_ == 0; }
  const T& front() const { return slots_[head_]; }
  void push_back(T&& v) {
    if (size_ == slots_.size()) grow();
    slots_[(head_ + size_) & (slots_.size() - 1)] = std::move(v);
    ++size_;
  }
  /// Moves the oldest item out (not empty()).
  T pop_front() {
    T v = std::move(slots_[head_]);
    slots_[head_] = T{};  // lets go of what the item held
    head_ = (head_ + 1) & (slots_.size() - 1);
    --size_;
    return v;
  }

 private:
  [[gnu::noinline]] void grow() {
    std::vector<T> bigger(slots_.empty() ? 8 : 2 * slots_.size());
    for (size_t i = 0; i < size_; ++i) bigger[i] = std::move(slots_[(head_ + i) & (slots_.size() - 1)]);
    slots_.swap(bigger);
    head_ = 0;
  }
  std::vector<T> slots_;
  size_t head_ = 0, size_ = 0;
};
}  // namespace detail

/// Runs subscription callbacks (posted from vendor threads) on executor
/// threads. Every node has its own strand: its callbacks run one at a time,
/// in arrival order (rclcpp's one mutually exclusive callback group per node).
///   threads == 1: everything runs on the thread calling spin_some (rclcpp's
///                 SingleThreadedExecutor; the default).
///   threads > 1:  that many worker threads run different strands at once
///                 (MultiThreadedExecutor); spin_some only waits. A strand
///                 lives on one lane (worker thread): strands that hand
///                 messages to each other (one pipeline) share a lane and
///                 never wait for a thread to wake up; independent pipelines
///                 on different lanes run in parallel.
/// A message published in this process by a callback running on a strand's
/// own lane is delivered in place (Strand::deliver): the subscriber's callback
/// runs at once, inside the publish, when its strand is idle; else it is
/// queued. So a lock-step step in one process passes references from
/// component to component and takes one queue hop (where the chain comes back
/// to a strand that is still busy), and the guarantees stay: one callback of
/// a strand at a time, in arrival order, on an executor thread.
class Executor {
  struct Work {
    std::shared_ptr<const Delivery> to;  // with msg; else fn
    std::shared_ptr<const void> msg;
    std::function<void()> fn;
    bool yielding = false;  // fn runs at the start of a turn of its strand (Strand::post_yielding)
    bool empty() const { return !to && !fn; }
    void operator()() const {
      if (to) to->deliver(msg);
      else fn();
    }
  };

 public:
  class Strand : public std::enable_shared_from_this<Strand> {
   public:
    Strand(Executor* ex, int lane) : ex_(ex), lane_(lane) {}
    void post(std::function<void()> work) { push(Work{nullptr, nullptr, std::move(work)}); }
    /// The same, but `work` starts a turn of the strand on its lane: when the
    /// strand reaches it after other work in the same turn, it goes to the
    /// back of the lane first, so the lane's other strands with work (their
    /// messages, their ticks) run before it. For the next part of a long job
    /// that posts itself (a plant's next trial), which would otherwise keep
    /// the lane for a whole turn: 64 items on a worker, 256 in spin_some.
    void post_yielding(std::function<void()> work) { push(Work{nullptr, nullptr, std::move(work), true}); }
    /// A message for a subscription: no allocation beyond the queue's.
    void post(std::shared_ptr<const Delivery> to, std::shared_ptr<const void> msg) {
      push(Work{std::move(to), std::move(msg), {}});
    }
    /// The same, but at once on the calling thread when that thread is the one
    /// running this strand's lane and the strand is idle (nothing queued, no
    /// callback of it running, e.g. further up this thread's stack): no queue,
    /// no copy of `msg`. Else posted.
    void deliver(const std::shared_ptr<const Delivery>& to, const std::shared_ptr<const void>& msg);
    /// false: every sample is queued (the strand's callbacks always start from
    /// its lane, never inside another callback's publish).
    void set_in_place(bool on) { in_place_.store(on, std::memory_order_relaxed); }
    /// What the first callback or posted work that threw said ("" while none
    /// has). From then on the strand drops its work: the node's state may be
    /// half-updated, so its owner (the container) ends the run naming it.
    std::string failure() const {
      if (!failed_.load(std::memory_order_acquire)) return "";
      std::lock_guard<std::mutex> lock(mutex_);
      return failure_;
    }

   private:
    friend class Executor;
    void push(Work w);
    /// Runs up to `max` items; true when it still owns the strand (items may
    /// remain: the caller schedules it again).
    bool run(int max, int& ran);
    /// Gives up ownership; true when work arrived meanwhile and it owns the strand again.
    bool release();
    /// Runs f unless the strand has failed; what f throws fails the strand.
    template <class F>
    void guarded(F&& f);
    void fail(const std::string& what);
    Executor* ex_;
    int lane_;
    mutable std::mutex mutex_;  // queue_ and failure_
    detail::FifoRing<Work> queue_;
    // Ownership: true while the strand is on its lane's ready list, running,
    // or delivering in place; whoever sets it runs the strand. queued_ counts
    // queue_ (pushers add before they try to own, owners check it after they
    // let go, both sequentially consistent: no item is left unscheduled).
    std::atomic<bool> owned_{false};
    std::atomic<size_t> queued_{0};
    std::atomic<bool> failed_{false};
    std::atomic<bool> in_place_{true};
    std::string failure_;
  };

  explicit Executor(int threads = 1);
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;
  int threads() const { return threads_; }
  /// A strand on lane `lane` modulo threads(); -1: the next lane in turn.
  std::shared_ptr<Strand> make_strand(int lane = -1);
  /// Onto the executor's own strand (work that belongs to no node).
  void post(std::function<void()> work) { default_->post(std::move(work)); }
  /// Runs what is ready (waiting up to `timeout` for the first item) and
  /// returns how many callbacks ran; with worker threads it only waits.
  int spin_some(std::chrono::duration<double> timeout);
  /// Runs posted work until `timeout` passes with nothing to do.
  void spin_for(std::chrono::duration<double> timeout);
  /// Ends spin_some waits and the worker threads (after the callback each is in).
  void stop();
  /// stop(), then waits for the worker threads: after it no callback runs, so
  /// the components may be destroyed.
  void shutdown();

 private:
  struct Lane {
    std::mutex mutex;
    std::condition_variable cv;
    std::deque<std::shared_ptr<Strand>> ready;
    // The thread running the lane's strands (its worker, or spin_some's caller
    // while it spins): the thread that may deliver to them in place.
    std::atomic<std::thread::id> runner{};
  };
  /// True on the thread running `lane` now.
  bool runs_here(int lane) const { return lanes_[lane]->runner.load(std::memory_order_relaxed) == std::this_thread::get_id(); }
  void schedule(std::shared_ptr<Strand> s);
  void worker(int lane);
  int threads_;
  std::vector<std::unique_ptr<Lane>> lanes_;
  std::atomic<bool> stopped_{false};
  std::mutex stop_mutex_;  // spin_some's wait with worker threads
  std::condition_variable stop_cv_;
  std::atomic<int> next_lane_{0};
  std::vector<std::thread> workers_;
  std::shared_ptr<Strand> default_;
};

template <class T>
class TypedDelivery final : public Delivery {
 public:
  explicit TypedDelivery(std::function<void(const T&)> f) : f_(std::move(f)) {}
  void deliver(const std::shared_ptr<const void>& msg) const override { f_(*static_cast<const T*>(msg.get())); }

 private:
  std::function<void(const T&)> f_;
};

/// A callback that may keep the sample: it gets the sample and its owner
/// (copy `owner` to keep the sample alive; no copy of the sample is needed).
template <class T>
using KeepingCallback = std::function<void(const T& msg, const std::shared_ptr<const void>& owner)>;

template <class T>
class SharedDelivery final : public Delivery {
 public:
  explicit SharedDelivery(KeepingCallback<T> f) : f_(std::move(f)) {}
  void deliver(const std::shared_ptr<const void>& msg) const override { f_(*static_cast<const T*>(msg.get()), msg); }

 private:
  KeepingCallback<T> f_;
};

/// In-process delivery, as rclcpp's intra-process manager does: a sample
/// published in this process reaches this process's subscriptions of the
/// same topic as a shared, immutable object, without serialisation; DDS
/// carries it only when a reader in another participant is matched. Each
/// (topic, type) is one Slot, looked up once when a publisher or subscription
/// is made; publishing then touches only its slot. A sample reaches each
/// subscription through its node's strand (Executor::Strand::deliver: in
/// place when the publisher runs on the subscriber's lane, else queued).
/// Subscriptions and their nodes are destroyed only when nothing publishes on
/// their topics any more (the container shuts its executor down first): their
/// callbacks hold the components.
class IntraProcess {
 public:
  class Slot {
   public:
    /// `to` null: a subscription that is matched but takes no sample (Node::create_matching_subscription).
    int add(const std::shared_ptr<Executor::Strand>& strand, std::shared_ptr<const Delivery> to);
    void remove(int id);
    void publish(const std::shared_ptr<const void>& msg) const;
    int subscriptions() const { return subscriptions_.load(std::memory_order_acquire); }
    /// The subscriptions that take samples.
    int delivering() const { return delivering_.load(std::memory_order_acquire); }
    int publishers() const { return publishers_.load(std::memory_order_acquire); }
    void add_publisher(int delta) { publishers_.fetch_add(delta, std::memory_order_acq_rel); }

   private:
    struct Entry {
      int id;
      std::weak_ptr<Executor::Strand> alive;  // expires with the subscriber's node
      Executor::Strand* strand;
      std::shared_ptr<const Delivery> to;
    };
    // Publishing reads the current list without a lock; add and remove (under
    // mutex_) install a new list and keep the old ones, which a publish on
    // another thread may still be reading. So the lists grow with the
    // subscriptions made on the topic, never with the samples published.
    /// Makes `next` the current list (under mutex_), keeping the old ones.
    void install(std::unique_ptr<const std::vector<Entry>> next);
    mutable std::mutex mutex_;
    std::atomic<const std::vector<Entry>*> entries_{nullptr};
    std::vector<std::unique_ptr<const std::vector<Entry>>> lists_;
    int next_id_ = 1;
    std::atomic<int> subscriptions_{0}, delivering_{0}, publishers_{0};
  };
  static IntraProcess& instance();
  std::shared_ptr<Slot> slot(const std::string& topic, std::type_index type);

 private:
  std::mutex mutex_;
  std::map<std::pair<std::string, std::type_index>, std::shared_ptr<Slot>> slots_;
};

template <class T>
class Publisher {
 public:
  /// durable: a transient-local topic; every sample goes into the DDS
  /// writer's history for late joiners, even with no remote reader yet.
  Publisher(std::unique_ptr<WriterHandle> w, std::string topic, bool intra_process, bool durable = false)
      : writer_(std::move(w)), topic_(std::move(topic)), durable_(durable) {
    if (intra_process) {
      slot_ = IntraProcess::instance().slot(topic_, typeid(T));
      slot_->add_publisher(1);
      remote_readers_ = &writer_->remote_readers();
    }
  }
  ~Publisher() {
    if (slot_) slot_->add_publisher(-1);
  }
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;
  void publish(const T& msg) {
    if (slot_ && slot_->delivering() > 0) slot_->publish(std::make_shared<const T>(msg));
    write_to_dds(msg);
  }
  /// The same, moving msg into the in-process copy instead of copying it.
  void publish(T&& msg) {
    write_to_dds(msg);
    if (slot_ && slot_->delivering() > 0) slot_->publish(std::make_shared<const T>(std::move(msg)));
  }
  /// The same, returning the sample as published (shared, immutable) for a
  /// caller that keeps it (lock-step replays): no copy beyond publish(T&&)'s.
  std::shared_ptr<const T> publish_kept(T&& msg) {
    auto kept = std::make_shared<const T>(std::move(msg));
    publish_shared(kept);
    return kept;
  }
  /// Publishes the caller's shared sample itself: this process's subscribers
  /// get a reference to it (no copy, no allocation). The caller must not change
  /// it while anyone else holds it (see lockstep.hpp Replayable::next).
  void publish_shared(const std::shared_ptr<const T>& msg) { publish_shared(*msg, msg); }
  /// The same with the sample's owner type-erased (owner.get() == &msg).
  void publish_shared(const T& msg, const std::shared_ptr<const void>& owner) {
    write_to_dds(msg);
    if (slot_ && slot_->delivering() > 0) slot_->publish(owner);
  }
  /// Readers in other participants, plus this process's subscriptions when
  /// delivering in-process.
  int matched_readers() const { return writer_->matched_readers() + (slot_ ? slot_->subscriptions() : 0); }
  /// Whether a sample published now would reach any reader: a subscription
  /// in this process that takes samples, or a reader in another participant.
  /// Read in place (atomics, no vendor call): a fused step asks it for each
  /// message it may skip, every step (components/framework/fused_step.hpp).
  bool has_readers() const {
    if (!slot_) return writer_->matched_readers() > 0;
    return slot_->delivering() > 0 || remote_readers_->load(std::memory_order_acquire) > 0;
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
  /// Through DDS unless every reader is in this process (in-process delivery
  /// on, no remote reader, and no history to keep for late joiners).
  void write_to_dds(const T& msg) {
    if (slot_ && !durable_ && remote_readers_->load(std::memory_order_acquire) == 0) return;
    if (!writer_->write(&msg)) throw BridgeError("publishing on " + topic_ + " failed");
  }
  std::unique_ptr<WriterHandle> writer_;
  std::string topic_;
  bool durable_;
  std::shared_ptr<IntraProcess::Slot> slot_;  // null: every sample through DDS
  const std::atomic<int>* remote_readers_ = nullptr;  // with slot_: writer_'s remote_readers()
};

template <class T>
class Subscription {
 public:
  explicit Subscription(std::string topic) : topic_(std::move(topic)) {}
  ~Subscription() {
    if (slot_) slot_->remove(intra_id_);
  }
  void attach(std::unique_ptr<ReaderHandle> r) { reader_ = std::move(r); }
  void attach_intra_process(std::shared_ptr<IntraProcess::Slot> slot, int id) {
    slot_ = std::move(slot);
    intra_id_ = id;
  }
  /// Writers in other participants, plus this process's publishers when
  /// delivering in-process.
  int matched_writers() const { return reader_->matched_writers() + (slot_ ? slot_->publishers() : 0); }
  const std::string& topic() const { return topic_; }

 private:
  std::unique_ptr<ReaderHandle> reader_;
  std::string topic_;
  std::shared_ptr<IntraProcess::Slot> slot_;
  int intra_id_ = 0;
};

class Node {
 public:
  /// intra_process: deliver to this process's subscriptions without DDS
  /// (the default); false sends every sample through the vendor.
  /// lane: the executor lane of this node's strand (-1: the next in turn).
  Node(std::shared_ptr<Backend> backend, std::string ns, std::string name, std::shared_ptr<Executor> executor = nullptr,
       bool intra_process = true, int lane = -1);

  const std::string& name() const { return name_; }
  const std::string& ns() const { return ns_; }
  Backend& backend() { return *backend_; }
  Executor& executor() { return *executor_; }
  std::shared_ptr<Executor> executor_ptr() { return executor_; }
  /// Runs `work` on this node's strand: never at the same time as its callbacks.
  void post(std::function<void()> work) { strand_->post(std::move(work)); }
  /// The same after the other strands of its lane with work have had a turn (Strand::post_yielding).
  void post_yielding(std::function<void()> work) { strand_->post_yielding(std::move(work)); }
  /// "" or what the first of this node's callbacks that threw said (Strand::failure).
  std::string failure() const { return strand_->failure(); }
  /// Whether samples published in this process may run this node's callbacks
  /// in place (the default; Executor::Strand::deliver). A lock-step plant
  /// turns it off: its inputs then always come through its queue, so each
  /// step takes its one queue hop there (two samples: Action and the RL
  /// responsibility) rather than wherever the chain of a step closes.
  void set_in_place_delivery(bool on) { strand_->set_in_place(on); }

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
    return subscribe<T>(topic, asked, std::make_shared<TypedDelivery<T>>(std::move(callback)));
  }
  /// The same for a callback that keeps samples: it gets each sample with its
  /// owner (in this process the publisher's own sample), so keeping one copies nothing.
  template <class T>
  std::shared_ptr<Subscription<T>> create_shared_subscription(const std::string& topic, const Qos& asked, KeepingCallback<T> callback) {
    return subscribe<T>(topic, asked, std::make_shared<SharedDelivery<T>>(std::move(callback)));
  }
  /// A reader that every writer of the topic matches and counts like any
  /// other, and that takes no sample: for a component that gets the topic's
  /// samples another way (a fused step hands them on in the same call,
  /// components/framework/fused_step.hpp) while its peers still see it read
  /// the topic (a lock-step plant waits for its learners' State readers).
  /// Samples from other participants are taken and dropped unconverted.
  template <class T>
  std::shared_ptr<Subscription<T>> create_matching_subscription(const std::string& topic, const Qos& asked) {
    return subscribe<T>(topic, asked, nullptr);
  }

 private:
  QosIncompatibleHandler qos_handler();
  template <class T>
  std::shared_ptr<Subscription<T>> subscribe(const std::string& topic, const Qos& asked, std::shared_ptr<const Delivery> to) {
    const std::string wire = ros_topic(ns_, topic);
    const Qos qos = subscription_qos(topic, asked);
    auto sub = std::make_shared<Subscription<T>>(wire);
    std::weak_ptr<Executor::Strand> strand = strand_;
    auto handler = [strand, to](FromVendor convert, const void* sample) {
      if (!to) return;  // a matching subscription: taken, dropped
      auto msg = std::make_shared<T>();
      convert(sample, msg.get());
      if (auto st = strand.lock()) st->post(to, std::move(msg));
    };
    sub->attach(backend_->create_reader(wire, T::kName, qos, handler, qos_handler(), intra_));
    if (intra_) {
      auto slot = IntraProcess::instance().slot(wire, typeid(T));
      const int id = slot->add(strand_, to);
      sub->attach_intra_process(std::move(slot), id);
    }
    return sub;
  }

  std::shared_ptr<Backend> backend_;
  std::string ns_, name_;
  std::shared_ptr<Executor> executor_;
  std::shared_ptr<Executor::Strand> strand_;
  bool intra_ = true;
  QosOverrides overrides_;
  std::shared_ptr<QosIncompatibleHandler> qos_handler_ptr_ = std::make_shared<QosIncompatibleHandler>();
};

}  // namespace mosaic::bridge
