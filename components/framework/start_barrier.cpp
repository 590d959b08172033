#include "start_barrier.hpp"

#include <algorithm>
#include <utility>

namespace mosaic {

namespace {

/// Latched: a process that matches late still gets every earlier Ready. Not a
/// named profile, so a launch file's qos: cannot make it volatile. Depth: one
/// Ready per process on the one (keyless) instance.
bridge::Qos barrier_qos(size_t processes) {
  bridge::Qos q;
  q.reliability = bridge::Qos::Reliability::reliable;
  q.durability = bridge::Qos::Durability::transient_local;
  q.history = bridge::Qos::History::keep_last;
  q.depth = static_cast<int>(std::max<size_t>(processes, 1));
  return q;
}

}  // namespace

StartBarrier::StartBarrier(std::shared_ptr<bridge::Backend> backend, const std::string& ns, std::string process,
                           std::vector<std::string> processes, std::shared_ptr<bridge::Executor> executor)
    : process_(std::move(process)), processes_(std::move(processes)),
      node_(std::move(backend), ns, "start_barrier_" + process_, std::move(executor), /*intra_process=*/false) {
  const bridge::Qos q = barrier_qos(processes_.size());
  // Ready is an Action whose run_id is the process's name: the smallest
  // message with a string, so no new type on the wire.
  sub_ = node_.create_subscription<msg::Action>("start_barrier", q, [this](const msg::Action& a) {
    std::lock_guard<std::mutex> lock(mutex_);
    ready_.insert(a.run_id);
  });
  pub_ = node_.create_publisher<msg::Action>("start_barrier", q);
}

void StartBarrier::announce() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ready_.insert(process_);
  }
  msg::Action ready;
  ready.run_id = process_;
  pub_->publish(ready);
}

std::vector<std::string> StartBarrier::missing() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> out;
  for (const auto& p : processes_)
    if (!ready_.count(p)) out.push_back(p);
  return out;
}

}  // namespace mosaic
