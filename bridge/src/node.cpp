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
  bool schedule = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(w));
    if (!scheduled_) schedule = scheduled_ = true;
  }
  if (schedule) ex_->schedule(shared_from_this());
}

bool Executor::Strand::run(int max, int& ran) {
  for (int n = 0; n < max; ++n) {
    Work w;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (queue_.empty()) {
        scheduled_ = false;
        return false;
      }
      w = std::move(queue_.front());
      queue_.pop_front();
    }
    if (!failed_.load(std::memory_order_relaxed)) {
      // A throwing callback must not take the process down with an abort and
      // no word of what happened: it is recorded and reported by the owner.
      try {
        w();
      } catch (const std::exception& e) {
        fail(e.what());
      } catch (...) {
        fail("an exception that is not a std::exception");
      }
    }
    ++ran;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (queue_.empty()) {
    scheduled_ = false;
    return false;
  }
  return true;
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
  {
    std::unique_lock<std::mutex> lock(l.mutex);
    if (threads_ > 1) {  // the workers run everything; just wait
      l.cv.wait_for(lock, timeout, [&] { return stopped_.load(); });
      return 0;
    }
    l.cv.wait_for(lock, timeout, [&] { return !l.ready.empty() || stopped_; });
    batch.swap(l.ready);
  }
  int ran = 0;
  for (auto& s : batch)
    while (s->run(1 << 20, ran)) {
    }
  return ran;
}

void Executor::spin_for(std::chrono::duration<double> timeout) {
  while (spin_some(timeout) > 0) {
  }
}

void Executor::stop() {
  stopped_ = true;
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

int IntraProcess::Slot::add(Deliver d) {
  std::lock_guard<std::mutex> lock(mutex_);
  deliver_.emplace_back(next_id_, std::move(d));
  subscriptions_.store(static_cast<int>(deliver_.size()), std::memory_order_release);
  return next_id_++;
}

void IntraProcess::Slot::remove(int id) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = deliver_.begin(); it != deliver_.end(); ++it)
    if (it->first == id) {
      deliver_.erase(it);
      break;
    }
  subscriptions_.store(static_cast<int>(deliver_.size()), std::memory_order_release);
}

void IntraProcess::Slot::publish(const std::shared_ptr<const void>& msg) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [id, deliver] : deliver_) deliver(msg);
}

QosIncompatibleHandler Node::qos_handler() {
  std::weak_ptr<QosIncompatibleHandler> h = qos_handler_ptr_;
  return [h](const std::string& topic, const std::string& policy) {
    if (auto p = h.lock(); p && *p) (*p)(topic, policy);
  };
}

}  // namespace mosaic::bridge
