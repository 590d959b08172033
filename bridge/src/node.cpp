#include "mosaic/bridge/node.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <filesystem>

namespace mosaic::bridge {

namespace {

std::string from_env(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::string(v) : std::string();
}

bool known_vendor(const std::string& v) { return v == "cyclonedds" || v == "fastdds"; }

std::filesystem::path executable_dir() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return std::filesystem::current_path();
  buf[n] = '\0';
  return std::filesystem::path(buf).parent_path();
}

}  // namespace

std::string select_vendor(const std::string& flag) {
  if (!flag.empty()) {
    if (!known_vendor(flag)) throw BridgeError("--dds: unknown vendor '" + flag + "' (expected fastdds or cyclonedds)");
    return flag;
  }
  const std::string env = from_env("MOSAIC_DDS_VENDOR");
  if (!env.empty()) {
    if (!known_vendor(env))
      throw BridgeError("MOSAIC_DDS_VENDOR: unknown vendor '" + env + "' (expected fastdds or cyclonedds)");
    return env;
  }
  const std::string rmw = from_env("RMW_IMPLEMENTATION");
  if (rmw == "rmw_fastrtps_cpp" || rmw == "rmw_fastrtps_dynamic_cpp") return "fastdds";
  if (rmw == "rmw_cyclonedds_cpp") return "cyclonedds";
  if (!rmw.empty())
    throw BridgeError("RMW_IMPLEMENTATION: '" + rmw + "' has no mosaic backend (use rmw_fastrtps_cpp or rmw_cyclonedds_cpp)");
  return "cyclonedds";
}

std::shared_ptr<Backend> load_backend(const std::string& vendor, const TransportConfig& config) {
  if (!known_vendor(vendor)) throw BridgeError("unknown DDS vendor '" + vendor + "' (expected fastdds or cyclonedds)");
  const std::string file = "libmosaic_bridge_" + vendor + ".so";
  std::vector<std::filesystem::path> candidates;
  if (const std::string dir = from_env("MOSAIC_BRIDGE_PATH"); !dir.empty()) candidates.push_back(std::filesystem::path(dir) / file);
  candidates.push_back(executable_dir() / ".." / "lib" / file);
  std::string errors;
  for (const auto& path : candidates) {
    if (!std::filesystem::exists(path)) {
      errors += " " + path.string() + " (missing)";
      continue;
    }
    // RTLD_LOCAL: the two vendors' symbols never meet.
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      errors += std::string(" ") + ::dlerror();
      continue;
    }
    auto create = reinterpret_cast<decltype(&mosaic_bridge_create_backend)>(::dlsym(handle, "mosaic_bridge_create_backend"));
    if (!create) throw BridgeError(path.string() + ": not a mosaic bridge backend (no mosaic_bridge_create_backend)");
    std::string error;
    Backend* b = create(&config, &error);
    if (!b) throw BridgeError(vendor + ": " + error);
    // The library stays loaded for the life of the process: its threads may
    // still be winding down when the backend object is destroyed.
    return std::shared_ptr<Backend>(b);
  }
  throw BridgeError("the " + vendor + " backend is not available:" + errors +
                    " (was it left out of the build? see MOSAIC_WITH_" + (vendor == "fastdds" ? "FASTDDS" : "CYCLONEDDS") + ")");
}

std::string ros_topic(const std::string& ns, const std::string& name) {
  std::string n = ns;
  while (!n.empty() && n.front() == '/') n.erase(n.begin());
  while (!n.empty() && n.back() == '/') n.pop_back();
  return n.empty() ? "rt/" + name : "rt/" + n + "/" + name;
}

Executor::Executor(int threads) : threads_(threads < 1 ? 1 : threads) {
  for (int i = 0; i < threads_; ++i) lanes_.push_back(std::make_unique<Lane>());
  default_ = make_strand(0);
  if (threads_ > 1)
    for (int i = 0; i < threads_; ++i) workers_.emplace_back([this, i] { worker(i); });
}

Executor::~Executor() { shutdown(); }

void Executor::shutdown() {
  stop();
  for (auto& t : workers_)
    if (t.joinable()) t.join();
}

std::shared_ptr<Executor::Strand> Executor::make_strand(int lane) {
  if (lane < 0) lane = next_lane_.fetch_add(1);
  return std::make_shared<Strand>(this, lane % threads_);
}

void Executor::Strand::push(Work w) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(w));
    queued_.fetch_add(1, std::memory_order_seq_cst);
  }
  if (!owned_.exchange(true, std::memory_order_seq_cst)) ex_->schedule(shared_from_this());
}

bool Executor::Strand::release() {
  owned_.store(false, std::memory_order_seq_cst);
  // A pusher that found the strand owned left its item for the owner: take it back.
  return queued_.load(std::memory_order_seq_cst) != 0 && !owned_.exchange(true, std::memory_order_seq_cst);
}

template <class F>
void Executor::Strand::guarded(F&& f) {
  if (failed_.load(std::memory_order_relaxed)) return;
  // A throwing callback must not take the process down with an abort and
  // no word of what happened: it is recorded and reported by the owner.
  try {
    f();
  } catch (const std::exception& e) {
    fail(e.what());
  } catch (...) {
    fail("an exception that is not a std::exception");
  }
}

void Executor::Strand::deliver(const std::shared_ptr<const Delivery>& to, const std::shared_ptr<const void>& msg) {
  // Idle (not owned) means nothing is queued that this message would overtake.
  if (in_place_.load(std::memory_order_relaxed) && ex_->runs_here(lane_) && !owned_.load(std::memory_order_relaxed) &&
      !owned_.exchange(true, std::memory_order_acquire)) {
    guarded([&] { to->deliver(msg); });
    if (release()) ex_->schedule(shared_from_this());  // what arrived meanwhile runs from the lane
    return;
  }
  post(to, msg);
}

bool Executor::Strand::run(int max, int& ran) {
  for (int n = 0; n < max;) {
    Work w;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!queue_.empty()) {
        // Yielding work waits for the next turn: still owned, the caller schedules the strand at the lane's back.
        if (n > 0 && queue_.front().yielding) return true;
        w = queue_.pop_front();
        queued_.fetch_sub(1, std::memory_order_seq_cst);
      }
    }
    if (w.empty()) {
      if (release()) continue;
      return false;
    }
    guarded(w);
    ++ran;
    ++n;
  }
  if (queued_.load(std::memory_order_seq_cst) != 0) return true;
  return release();
}

void Executor::Strand::fail(const std::string& what) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (failed_.load(std::memory_order_relaxed)) return;
  failure_ = what;
  failed_.store(true, std::memory_order_release);
}

void Executor::schedule(std::shared_ptr<Strand> s) {
  Lane& l = *lanes_[s->lane_];
  {
    std::lock_guard<std::mutex> lock(l.mutex);
    l.ready.push_back(std::move(s));
  }
  l.cv.notify_one();
}

void Executor::worker(int lane) {
  Lane& l = *lanes_[lane];
  l.runner.store(std::this_thread::get_id(), std::memory_order_relaxed);
  for (;;) {
    std::shared_ptr<Strand> s;
    {
      std::unique_lock<std::mutex> lock(l.mutex);
      l.cv.wait(lock, [&] { return !l.ready.empty() || stopped_; });
      if (stopped_) return;
      s = std::move(l.ready.front());
      l.ready.pop_front();
    }
    int ran = 0;
    if (s->run(64, ran)) schedule(std::move(s));  // let the lane's other strands in between
  }
}

int Executor::spin_some(std::chrono::duration<double> timeout) {
  Lane& l = *lanes_[0];
  std::deque<std::shared_ptr<Strand>> batch;
  if (threads_ > 1) {  // the workers run everything; just wait
    // On a condition of its own: on lane 0's, a notify meant for its worker could wake this thread instead.
    std::unique_lock<std::mutex> lock(stop_mutex_);
    stop_cv_.wait_for(lock, timeout, [&] { return stopped_.load(); });
    return 0;
  }
  {
    std::unique_lock<std::mutex> lock(l.mutex);
    l.cv.wait_for(lock, timeout, [&] { return !l.ready.empty() || stopped_; });
    batch.swap(l.ready);
  }
  // This thread runs lane 0 while it spins (in-place deliveries to its
  // strands); a strand with more work than a batch goes to the back of the
  // lane, so a strand that work keeps coming back to (a lock-step plant) does
  // not keep the caller from its ticks.
  l.runner.store(std::this_thread::get_id(), std::memory_order_relaxed);
  int ran = 0;
  for (auto& s : batch)
    if (s->run(256, ran)) schedule(std::move(s));
  l.runner.store(std::thread::id(), std::memory_order_relaxed);
  return ran;
}

void Executor::spin_for(std::chrono::duration<double> timeout) {
  while (spin_some(timeout) > 0) {
  }
}

void Executor::stop() {
  stopped_ = true;
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    stop_cv_.notify_all();
  }
  for (auto& l : lanes_) {
    std::lock_guard<std::mutex> lock(l->mutex);  // no waiter misses the flag
    l->cv.notify_all();
  }
}

Node::Node(std::shared_ptr<Backend> backend, std::string ns, std::string name, std::shared_ptr<Executor> executor,
           bool intra_process, int lane)
    : backend_(std::move(backend)), ns_(std::move(ns)), name_(std::move(name)),
      executor_(executor ? std::move(executor) : std::make_shared<Executor>()), strand_(executor_->make_strand(lane)),
      intra_(intra_process) {}

IntraProcess& IntraProcess::instance() {
  static IntraProcess ipm;
  return ipm;
}

std::shared_ptr<IntraProcess::Slot> IntraProcess::slot(const std::string& topic, std::type_index type) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& s = slots_[{topic, type}];
  if (!s) s = std::make_shared<Slot>();
  return s;
}

int IntraProcess::Slot::add(const std::shared_ptr<Executor::Strand>& strand, std::shared_ptr<const Delivery> to) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::vector<Entry>* now = entries_.load(std::memory_order_relaxed);
  auto next = std::make_unique<std::vector<Entry>>(now ? *now : std::vector<Entry>{});
  next->push_back(Entry{next_id_, strand, strand.get(), std::move(to)});
  install(std::move(next));
  return next_id_++;
}

void IntraProcess::Slot::remove(int id) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::vector<Entry>* now = entries_.load(std::memory_order_relaxed);
  if (!now) return;
  auto next = std::make_unique<std::vector<Entry>>();
  for (const Entry& e : *now)
    if (e.id != id) next->push_back(e);
  install(std::move(next));
}

void IntraProcess::Slot::install(std::unique_ptr<const std::vector<Entry>> next) {
  entries_.store(next.get(), std::memory_order_release);
  subscriptions_.store(static_cast<int>(next->size()), std::memory_order_release);
  int delivering = 0;
  for (const Entry& e : *next) delivering += e.to != nullptr;
  delivering_.store(delivering, std::memory_order_release);
  lists_.push_back(std::move(next));
}

void IntraProcess::Slot::publish(const std::shared_ptr<const void>& msg) const {
  const std::vector<Entry>* entries = entries_.load(std::memory_order_acquire);
  if (!entries) return;
  for (const Entry& e : *entries)
    if (e.to && !e.alive.expired()) e.strand->deliver(e.to, msg);
}

QosIncompatibleHandler Node::qos_handler() {
  std::weak_ptr<QosIncompatibleHandler> h = qos_handler_ptr_;
  return [h](const std::string& topic, const std::string& policy) {
    if (auto p = h.lock(); p && *p) (*p)(topic, policy);
  };
}

}  // namespace mosaic::bridge
