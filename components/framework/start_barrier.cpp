#include "start_barrier.hpp"

#include <unistd.h>

#include <algorithm>
#include <random>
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

StartBarrier::StartBarrier(std::shared_ptr<bridge::Backend> backend, const std::string& ns, std::vector<std::string> own,
                           std::vector<std::string> processes, std::shared_ptr<bridge::Executor> executor)
    : own_(std::move(own)), processes_(std::move(processes)),
      node_(std::move(backend), ns, "start_barrier_" + own_.front(), std::move(executor), /*intra_process=*/false) {
  char host[256] = "?";
  ::gethostname(host, sizeof host - 1);
  where_ = std::string("@") + host + ":" + std::to_string(::getpid());
  std::random_device rd;
  number_ = (static_cast<uint64_t>(rd()) << 32) ^ rd();
  const bridge::Qos q = barrier_qos(processes_.size());
  // Ready is an Action whose run_id is "process@host:pid" and whose step is the
  // instance's number: the smallest message with a string, so no new type on the wire.
  sub_ = node_.create_subscription<msg::Action>("start_barrier", q, [this](const msg::Action& a) {
    const auto at = a.run_id.find('@');
    heard(a.run_id.substr(0, at), a.run_id, a.step);
  });
  pub_ = node_.create_publisher<msg::Action>("start_barrier", q);
}

void StartBarrier::heard(const std::string& process, const std::string& instance, uint64_t number) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto [it, fresh] = ready_.emplace(process, std::make_pair(number, instance));
  const bool mine = std::find(own_.begin(), own_.end(), process) != own_.end();
  if (mine && number != number_ && conflict_.empty())
    conflict_ = "process '" + process + "' is already running as " + instance + " (this is " + process + where_ + ")";
  else if (!fresh && it->second.first != number && conflict_.empty())
    conflict_ = "process '" + process + "' announced by two instances, " + it->second.second + " and " + instance;
}

void StartBarrier::announce() {
  for (const auto& name : own_) {
    heard(name, name + where_, number_);
    msg::Action ready;
    ready.run_id = name + where_;
    ready.step = number_;
    pub_->publish(ready);
  }
}

std::vector<std::string> StartBarrier::missing() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> out;
  for (const auto& p : processes_)
    if (!ready_.count(p)) out.push_back(p);
  return out;
}

std::string StartBarrier::conflict() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return conflict_;
}

}  // namespace mosaic
