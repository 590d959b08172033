#include "lockstep.hpp"

#include <algorithm>
#include <cstdio>

namespace mosaic {

bridge::Qos lockstep_qos() { return *bridge::qos_profile("lockstep"); }

bridge::Qos trial_summary_qos() { return *bridge::qos_profile("lockstep_log"); }

std::pair<int, int> pipeline_seeds(int first_seed, int seeds, int j, int pipelines) {
  const int base = seeds / pipelines, extra = seeds % pipelines;
  const int count = base + (j < extra ? 1 : 0);
  const int first = first_seed + j * base + std::min(j, extra);
  return {first, count};
}

namespace {

// The reasons of the input checks below, built only for a message that does
// not fit: cold, so that they lie outside the control step's code.
[[gnu::cold]] std::string why_state_misfits(const msg::State& s, const std::string& run_id, int n, int m) {
  // The first misfit, in this order.
  if (s.run_id != run_id) return "run_id '" + s.run_id + "' is not this run's ('" + run_id + "')";
  std::string why = size_or_why(s.x, static_cast<size_t>(n), "x");
  if (why.empty()) why = finite_or_why(s.x, "x");
  if (why.empty() && !s.trial_start) {
    why = size_or_why(s.x_prev, static_cast<size_t>(n), "x_prev");
    if (why.empty()) why = size_or_why(s.u_prev, static_cast<size_t>(m), "u_prev");
    if (why.empty()) why = finite_or_why(s.x_prev, "x_prev");
    if (why.empty()) why = finite_or_why(s.u_prev, "u_prev");
    if (why.empty() && !std::isfinite(s.r_prev)) why = "r_prev is not finite";
  }
  return why;
}

[[gnu::cold]] std::string why_responsibility_misfits(const msg::Responsibility& r, const std::string& run_id, size_t modules) {
  if (r.run_id != run_id) return "another run's";
  const std::string why = size_or_why(r.responsibility, modules, "responsibility");
  return why.empty() ? finite_or_why(r.responsibility, "responsibility") : why;
}

[[gnu::cold]] std::string why_action_misfits(const msg::Action& a, const std::string& run_id, size_t action_dim) {
  if (a.run_id != run_id) return "another run's";
  const std::string why = size_or_why(a.u, action_dim, "u");
  return why.empty() ? finite_or_why(a.u, "u") : why;
}

}  // namespace

std::string state_misfit(const msg::State& s, const std::string& run_id, int n, int m) {
  const size_t nn = static_cast<size_t>(n), mm = static_cast<size_t>(m);
  if (same_text(s.run_id, run_id) && has_size(s.x, nn) && all_finite(s.x) &&
      (s.trial_start || (has_size(s.x_prev, nn) && has_size(s.u_prev, mm) && all_finite(s.x_prev) && all_finite(s.u_prev) &&
                         std::isfinite(s.r_prev))))
    return {};
  return why_state_misfits(s, run_id, n, m);
}

void observe(const msg::State& s, Observation& o) {
  o.x = as_vector(s.x);
  o.has_transition = !s.trial_start;
  o.wants_action = !s.trial_end;
  if (o.has_transition) {
    o.x_prev = as_vector(s.x_prev);
    o.u_prev = as_vector(s.u_prev);
    o.r_prev = s.r_prev;
  } else {
    o.x_prev.resize(0);
    o.u_prev.resize(0);
    o.r_prev = 0.0;
  }
}

void empty_for_next(msg::Responsibility& r) { clear_fields_except(r, r.run_id, r.layer, r.module_ids); }

int SamplePool::reusable() const {
  for (int i = 0; i < kPool; ++i) {
    const int j = (last_ + i + kPool) % kPool;  // the last one first (last_ is -1 before the first)
    if (pool_[j] && pool_[j].use_count() == 1) {
      // The other holders have let go (their releases are ordered before this fence).
      std::atomic_thread_fence(std::memory_order_acquire);
      return j;
    }
  }
  return -1;
}

HeldSteps::HeldSteps() { held_.reserve(kLockstepWindow + 1); }

void HeldSteps::put(uint64_t step, const void* m, const std::shared_ptr<const void>& owner) {
  auto it = held_.end();
  while (it != held_.begin() && std::prev(it)->step >= step) --it;  // in step order: usually the end
  if (it != held_.end() && it->step == step) {
    it->msg = m;
    it->owner = owner;
  } else {
    held_.insert(it, Held{step, m, owner});
  }
}

const void* HeldSteps::find(uint64_t step) const {
  for (const Held& h : held_)
    if (h.step == step) return h.msg;
  return nullptr;
}

void HeldSteps::drop_through(uint64_t step) {
  auto it = held_.begin();
  while (it != held_.end() && it->step <= step) ++it;
  held_.erase(held_.begin(), it);
}

std::string responsibility_misfit(const msg::Responsibility& r, const std::string& run_id, size_t modules) {
  if (same_text(r.run_id, run_id) && has_size(r.responsibility, modules) && all_finite(r.responsibility)) return {};
  return why_responsibility_misfits(r, run_id, modules);
}

void DropCounter::drop(const char* topic, uint64_t step, const std::string& why) {
  if (++count_ <= 10)
    std::fprintf(stderr, "%s: dropped %s(%llu): %s%s\n", component_.c_str(), topic, static_cast<unsigned long long>(step),
                 why.c_str(), count_ == 10 ? " (further drops counted, not logged)" : "");
}

void DropCounter::refuse(const char* topic, uint64_t step, uint64_t first, const std::string& why) {
  if (!why.empty()) drop(topic, step, why);
  else drop(topic, step, "outside the steps being worked on (" + std::to_string(first) + " onwards)");
}

std::string StepDeadline::describe(uint64_t step, const std::string& missing) const {
  char head[160];
  std::snprintf(head, sizeof head, "step %llu: %s missed the %.3g s deadline (%d in a row of at most %d, %d misses)",
                static_cast<unsigned long long>(step), missing.c_str(), seconds_, in_a_row_, limit_, misses_);
  return head;
}

std::string StepDeadline::on_tick(std::chrono::steady_clock::time_point now, uint64_t step, const std::function<std::string()>& missing,
                                  const char* who, bridge::Publisher<msg::State>& pub, const msg::State& last) {
  // A reader that has (re)joined the State topic while the plant waits (a
  // learner process restarted by restart: rejoin, framework/journal.hpp)
  // gets State(step) at once rather than at the deadline. The first look
  // only counts: the readers of the run's start are matched already.
  const int readers = pub.matched_readers();
  const bool joined = readers_ >= 0 && readers > readers_;
  readers_ = readers;
  if (joined) {
    std::fprintf(stderr, "%s: a reader of State joined while step %llu waits; publishing State(%llu) again\n", who,
                 static_cast<unsigned long long>(step), static_cast<unsigned long long>(step));
    pub.publish(last);
  }
  const Verdict v = check(now);
  if (v == Verdict::wait) return "";
  const std::string what = describe(step, missing());
  if (v == Verdict::fail) return what + "; ending the run (their publishers are gone or frozen)";
  std::fprintf(stderr, "%s: %s; publishing State(%llu) again\n", who, what.c_str(), static_cast<unsigned long long>(step));
  pub.publish(last);
  return "";
}

std::string action_misfit(const msg::Action& a, const std::string& run_id, size_t action_dim) {
  if (same_text(a.run_id, run_id) && has_size(a.u, action_dim) && all_finite(a.u)) return {};
  return why_action_misfits(a, run_id, action_dim);
}

std::string pipeline_topic(const std::string& name, int j, int pipelines) {
  return pipelines > 1 ? "p" + std::to_string(j) + "/" + name : name;
}

}  // namespace mosaic
