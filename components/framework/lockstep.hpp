// What every lock-step component shares, whatever the task: the topic names
// of one control step, their QoS, the fields every message of step k copies
// from State(k), the pipelines' namespaces and seed shares, and the
// translation between message sequences and Eigen vectors.
#pragma once

#include <Eigen/Dense>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "mosaic/bridge/node.hpp"
#include "mosaic/bridge/qos.hpp"
#include "mosaic/core/control_step.hpp"
#include "mosaic/msg/Action.hpp"
#include "mosaic/msg/Responsibility.hpp"
#include "mosaic/msg/State.hpp"
#include "mosaic/topics.hpp"  // topics::state etc., generated from idl/topics.yaml

namespace mosaic {

/// a == b, compared in place, eight bytes at a time. Every message of a
/// step is checked against the run id, and its publisher's layer name and
/// module ids are compared before they are set (assign_if_changed): short
/// texts, for which std::string's == is a call of the C library's memcmp
/// (1.9% of the single-process container's step, README "Speed and memory").
inline bool same_text(const std::string& a, const std::string& b) {
  const size_t n = a.size();
  if (n != b.size()) return false;
  const char *p = a.data(), *q = b.data();
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    uint64_t x, y;
    std::memcpy(&x, p + i, 8);  // one unaligned load each
    std::memcpy(&y, q + i, 8);
    if (x != y) return false;
  }
  for (; i < n; ++i)
    if (p[i] != q[i]) return false;
  return true;
}
inline bool same_texts(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!same_text(a[i], b[i])) return false;
  return true;
}

/// field = value, unless it holds that already (see empty_for_next).
inline void assign_if_changed(std::string& field, const std::string& value) {
  if (!same_text(field, value)) field = value;
}
inline void assign_if_changed(std::vector<std::string>& field, const std::vector<std::string>& value) {
  if (!same_texts(field, value)) field = value;
}

/// The fields every message of step k carries, copied from State(k) (the
/// run id only when it differs: a pooled sample keeps it, see empty_for_next).
template <class M>
void stamp(M& m, const msg::State& s) {
  assign_if_changed(m.run_id, s.run_id);
  m.step = s.step;
  m.sim_time = s.sim_time;
}

/// The lock-step topics: profile "lockstep" (reliable, volatile, keep-all, no deadline; a QoS file may redefine it).
bridge::Qos lockstep_qos();
/// trial_summary: profile "lockstep_log" (reliable, transient-local, keep-last 1000: late joiners get the last 1000 trials).
bridge::Qos trial_summary_qos();

/// Pipeline j's share [first, first + count) of `seeds` seeds from `first_seed` over J pipelines.
std::pair<int, int> pipeline_seeds(int first_seed, int seeds, int j, int pipelines);

/// The topic `name` of pipeline j as seen from the run's namespace ("p<j>/name"), or `name` without pipelines.
std::string pipeline_topic(const std::string& name, int j, int pipelines);

inline Eigen::Map<const Eigen::VectorXd> as_vector(const std::vector<double>& v) {
  return {v.data(), static_cast<Eigen::Index>(v.size())};
}
inline std::vector<double> to_std(const Eigen::Ref<const Eigen::VectorXd>& v) { return {v.data(), v.data() + v.size()}; }
/// out = v, in out's storage (no allocation once it has the capacity).
/// Element by element: a pooled sample's sequences come empty with their
/// capacity kept (empty_for_next), so each push_back is a store, where
/// vector::assign is an out-of-line call (about 40 instructions for the two
/// numbers of a pendulum state; callgrind, README "Speed and memory").
inline void assign(std::vector<double>& out, const Eigen::Ref<const Eigen::VectorXd>& v) {
  out.clear();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
}

/// Empties every field of m but the `kept` ones (fields of m): numbers 0,
/// strings and sequences empty but keeping their capacity, so the message
/// can be filled again without allocating (Replayable::next).
template <class V>
void clear_field(V& v) {
  if constexpr (std::is_arithmetic_v<V>) v = V{};
  else v.clear();
}
template <class M, class... Kept>
void clear_fields_except(M& m, const Kept&... kept) {
  for_each_field(m, [&](const char*, auto& v) {
    const void* f = &v;
    if (((f != static_cast<const void*>(&kept)) && ...)) clear_field(v);
  });
}

/// What Replayable::next() does to a pooled sample before it is filled
/// again: every field emptied (clear_fields_except), except that every
/// message keeps its run_id, a Responsibility its layer and module_ids and a
/// State its sub_environment. Their publishers
/// send the same ones every step and set them with assign_if_changed
/// (stamp for the run id), so a step neither copies nor rebuilds the
/// strings (the three Responsibility messages of a step: 336 of the
/// container's 40 447 instructions a step, callgrind). A fresh sample has
/// them empty, so a publisher must always set them.
template <class M>
void empty_for_next(M& m) {
  clear_fields_except(m, m.run_id);
}
void empty_for_next(msg::Responsibility& r);
inline void empty_for_next(msg::State& s) { clear_fields_except(s, s.run_id, s.sub_environment); }

/// Input checks for messages from other processes: each returns "" when the
/// message fits the run, else why not (a component drops it and counts it).
/// How far ahead of the step a component is working on a message may be; a
/// lock-step peer is never more than one step ahead, so anything beyond this
/// is not this run's, and holding it would let input grow memory without bound.
inline constexpr uint64_t kLockstepWindow = 64;
///
/// Each check first asks the cheap question (sizes, finite values, the run
/// id) and builds the reason only for a message that does not fit: a control
/// step checks about a dozen messages, and the strings of the reasons, built
/// and dropped for every message, cost more than the rest of the checks.
/// True when every value is finite.
inline bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}
/// True when v has `size` entries (or may be empty and is).
inline bool has_size(const std::vector<double>& v, size_t size, bool may_be_empty = false) {
  return v.size() == size || (may_be_empty && v.empty());
}
/// "" when every value is finite.
inline std::string finite_or_why(const std::vector<double>& v, const char* field) {
  if (all_finite(v)) return {};
  return std::string(field) + " is not finite";
}
/// "" when v has `size` entries (or may be empty and is).
inline std::string size_or_why(const std::vector<double>& v, size_t size, const char* field, bool may_be_empty = false) {
  if (has_size(v, size, may_be_empty)) return {};
  return std::string(field) + " has " + std::to_string(v.size()) + " entries, expected " + std::to_string(size);
}
/// A State of this run for a learner of an n-state, m-action task.
std::string state_misfit(const msg::State& s, const std::string& run_id, int n, int m);
/// An Action of this run with `action_dim` finite values.
std::string action_misfit(const msg::Action& a, const std::string& run_id, size_t action_dim);
/// A Responsibility of this run over `modules` modules, every value finite.
std::string responsibility_misfit(const msg::Responsibility& r, const std::string& run_id, size_t modules);
/// Messages a component dropped, with the first few reasons logged to stderr.
class DropCounter {
 public:
  explicit DropCounter(std::string component) : component_(std::move(component)) {}
  void drop(const char* topic, uint64_t step, const std::string& why);
  /// True when the message fits (`why` empty) and its step lies in
  /// [first, first + kLockstepWindow): the steps being worked on; else drops it.
  bool admit(const char* topic, uint64_t step, uint64_t first, const std::string& why) {
    if (why.empty() && step >= first && step - first < kLockstepWindow) return true;
    refuse(topic, step, first, why);
    return false;
  }
  uint64_t count() const { return count_; }
  std::string status() const { return count_ ? "dropped " + std::to_string(count_) + " messages that did not fit the run" : ""; }

 private:
  void refuse(const char* topic, uint64_t step, uint64_t first, const std::string& why);
  std::string component_;
  uint64_t count_ = 0;
};

/// Recovery of a stalled step (README "Faults"). DDS discards what is sent to
/// or from a participant whose lease has expired (a process stopped for longer
/// than the lease: 10 s on Cyclone, 20 s on Fast DDS), and rediscovery does not
/// bring it back (the lock-step topics are volatile). So a plant whose inputs
/// for step k miss their deadline publishes State(k) again instead of stepping
/// on (StepDeadline), and every learner that has seen State(k) before answers
/// by publishing its last messages again (Replayable::replay): those of step k,
/// or of step k-1 when it has not taken k yet, which is what a peer stuck
/// before k waits for (the rl component learns step k-1 with lambda_c(k-1)
/// before it takes k). A learner that had lost State(k) takes it. Receivers
/// drop what they have already used; each resend moves every stuck learner on
/// by at least one message, so the step completes and a run that recovers
/// writes the bytes of one that never stalled.
/// A publisher a rejoin's replay silences (framework/journal.hpp): while
/// muted it keeps its last message as if published, and sends nothing.
class Mutable {
 public:
  void set_muted(bool muted) { muted_ = muted; }

 protected:
  bool muted_ = false;
};

/// Replayable's pool of samples, whatever their type: which one a step may
/// fill again. Out of line (lockstep.cpp), so the plug-ins share one copy of
/// the code: a control step runs through every component's plumbing, and
/// the step's code is what the first-level instruction cache has to hold
/// (README "Speed and memory").
class SamplePool : public Mutable {
 protected:
  static constexpr int kPool = 4;
  /// The slot of a sample no subscriber holds any more, the last message's
  /// first, or -1 when all are held. Its holders' releases are ordered
  /// before the caller's next access (an acquire fence).
  int reusable() const;
  /// The slot a new sample goes in: the one after the last (its old sample stays with its holders).
  int fresh_slot() const { return last_ < 0 ? 0 : (last_ + 1) % kPool; }

  std::shared_ptr<const void> pool_[kPool];  // owns the samples (type-erased: what the in-process subscribers share)
  int last_ = -1;
};

template <class M>
class Replayable : public SamplePool {
 public:
  Replayable() = default;
  explicit Replayable(std::shared_ptr<bridge::Publisher<M>> publisher) : pub_(std::move(publisher)) {}
  /// Publishes m and keeps it as the last message (one per publisher: only the
  /// step being waited for is ever asked again). Kept by sharing the sample
  /// the in-process subscribers get, so the control step copies nothing more.
  void publish(M&& m) {
    next() = std::move(m);
    publish_next();
  }
  /// The message to fill for publish_next(), from a small pool of samples:
  /// one that no subscriber holds any more (the last message's own storage
  /// first), emptied by empty_for_next, else a new one. In one process
  /// a subscriber lets go of step k's sample by step k + 1 or k + 2 (the
  /// step it takes, or the queue hop that delivered it), so two samples take
  /// turns and a lock-step step allocates nothing for its messages. The last
  /// message is gone once this is called: fill and publish it in the same callback.
  M& next() {
    int pick = reusable();
    if (pick >= 0) [[likely]] {
      empty_for_next(*msgs_[pick]);
    } else {
      pick = fresh_slot();
      auto fresh = std::make_shared<M>();
      msgs_[pick] = fresh.get();
      pool_[pick] = std::move(fresh);
    }
    last_ = pick;
    return *msgs_[pick];
  }
  /// Publishes what next() returned and keeps it as the last message.
  void publish_next() {
    if (!muted_) pub_->publish_shared(*msgs_[last_], pool_[last_]);
  }
  /// Publishes the last message again (if there was one).
  void replay() {
    if (last_ >= 0) publish_next();
  }
  /// The last message published (null before the first).
  const M* last() const { return last_ >= 0 ? msgs_[last_] : nullptr; }
  const std::shared_ptr<bridge::Publisher<M>>& publisher() const { return pub_; }

 private:
  std::shared_ptr<bridge::Publisher<M>> pub_;
  M* msgs_[kPool] = {};  // *msgs_[i] is owned by pool_[i]
};

/// StepInbox's storage, whatever the message type: out of line
/// (lockstep.cpp), one copy of the code for every inbox of every plug-in
/// (see SamplePool).
class HeldSteps {
 public:
  HeldSteps();
  bool empty() const { return held_.empty(); }
  /// The earliest step held (not empty()).
  uint64_t first_step() const { return held_.front().step; }
  /// Lets go of every message of a step up to and including `step`.
  void drop_through(uint64_t step);

 protected:
  void put(uint64_t step, const void* m, const std::shared_ptr<const void>& owner);
  const void* find(uint64_t step) const;
  const void* first() const { return held_.front().msg; }

 private:
  struct Held {
    uint64_t step;
    const void* msg;
    std::shared_ptr<const void> owner;
  };
  std::vector<Held> held_;
};

/// The messages of one topic that a component holds until it takes their
/// step, by step, each kept by sharing the published sample (no copy). The
/// storage is allocated once: the admission window (kLockstepWindow steps,
/// DropCounter::admit) bounds how many steps are ever held.
template <class M>
class StepInbox : public HeldSteps {
 public:
  /// Holds m, of step `step` (one of the same step replaces it); `owner`
  /// keeps m alive (bridge::KeepingCallback).
  void put(uint64_t step, const M& m, const std::shared_ptr<const void>& owner) { HeldSteps::put(step, &m, owner); }
  /// The message of `step`, or null.
  const M* find(uint64_t step) const { return static_cast<const M*>(HeldSteps::find(step)); }
  /// The earliest step's message (not empty()).
  const M& first() const { return *static_cast<const M*>(HeldSteps::first()); }
};

/// The order of States a learner that takes each one as it comes accepts:
/// the next step, or the one it has just taken once more (the plant's resend:
/// answer with Replayable::replay); any other is dropped.
class StateSequence {
 public:
  enum class Arrival { next, again, other };
  Arrival arrive(uint64_t step) {
    if (started_ && step == last_) return Arrival::again;
    if (started_ && step != last_ + 1) return Arrival::other;
    started_ = true;
    last_ = step;
    return Arrival::next;
  }
  /// A resumed run: `last` was the last step taken before the cut.
  void resume(uint64_t last) {
    started_ = true;
    last_ = last;
  }
  /// Why a State was dropped (Arrival::other).
  std::string why_not() const { return "not the next step (" + std::to_string(last_ + 1) + ")"; }

 private:
  bool started_ = false;
  uint64_t last_ = 0;
};

/// A plant's wait for the inputs of the step it published: after `seconds` it
/// counts a miss and publishes the state again (see Replayable); after
/// `limit` misses in a row the run has failed, and the plant ends it naming
/// the inputs it lacks. Simulated time does not advance while it waits (a
/// plant on a robot would hold a safe action, zero torque, meanwhile).
class StepDeadline {
 public:
  enum class Verdict { wait, resend, fail };
  StepDeadline(double seconds = 5.0, int limit = 12) : seconds_(seconds), limit_(limit) {}
  void set(double seconds, int limit) {
    seconds_ = seconds;
    limit_ = limit;
  }
  /// A new step is waited for from `now`.
  void begin(std::chrono::steady_clock::time_point now) {
    started_ = now;
    pending_start_ = false;
    in_a_row_ = 0;
  }
  /// A new step is waited for from the next check (the plant's next tick, at
  /// most a tick period later: the container ticks every millisecond while it
  /// runs, so this reads no clock on the control step).
  void begin() {
    pending_start_ = true;
    in_a_row_ = 0;
  }
  Verdict check(std::chrono::steady_clock::time_point now) {
    if (pending_start_) {
      started_ = now;
      pending_start_ = false;
    }
    if (now <= started_ + std::chrono::duration<double>(seconds_)) return Verdict::wait;
    ++misses_;
    started_ = now;
    return ++in_a_row_ >= limit_ ? Verdict::fail : Verdict::resend;
  }
  int misses() const { return misses_; }
  /// A resumed run's count so far (checkpoints).
  void set_misses(int misses) { misses_ = misses; }
  int in_a_row() const { return in_a_row_; }
  double seconds() const { return seconds_; }
  int limit() const { return limit_; }
  /// "step 17: action missed the 5 s deadline (3 in a row of at most 12, 7 misses)" for the plant's log.
  std::string describe(uint64_t step, const std::string& missing) const;
  /// A plant's tick while it waits for step `step`: after a miss, logs it as
  /// `who` and publishes `last` (State(step)) again, or, at the limit, returns
  /// why the run has failed (else ""). `missing` names the inputs not there.
  /// A new reader of `pub` (a rejoined learner) gets `last` at once.
  std::string on_tick(std::chrono::steady_clock::time_point now, uint64_t step, const std::function<std::string()>& missing,
                      const char* who, bridge::Publisher<msg::State>& pub, const msg::State& last);

 private:
  double seconds_;
  int limit_;
  std::chrono::steady_clock::time_point started_{};
  bool pending_start_ = false;
  int misses_ = 0, in_a_row_ = 0;
  int readers_ = -1;  // the State writer's matched readers at the last tick (-1: not looked yet)
};

/// A plant's check that each step has one answer. It takes the first Action(k)
/// that fits; a second Action(k) with other values (a replay is equal) means a
/// participant outside the run publishes on its action topic with its run_id
/// (copied from the State it sees). The plant then ends the run naming the
/// topic rather than let its numbers change silently (DDS Security, which
/// authenticates the publisher, keeps such a participant out altogether).
class AnswerCheck {
 public:
  /// "" or the conflict, for an Action that fits, given the ones held by step.
  std::string check(const msg::Action& a, const std::map<uint64_t, msg::Action>& held) const {
    const auto it = held.find(a.step);
    return check(a, it == held.end() ? nullptr : &it->second);
  }
  /// "" or the conflict, for an Action that fits, given the one held for its step (null if none).
  std::string check(const msg::Action& a, const msg::Action* held) const {
    const std::vector<double>* first = held ? &held->u : (has_ && a.step == step_ ? &u_ : nullptr);
    if (!first || *first == a.u) return "";
    return "two different Action(" + std::to_string(a.step) +
           ") with this run's id: a participant outside the run publishes on its action topic; ending the run";
  }
  /// The Action step k was taken with.
  void used(const msg::Action& a) {
    step_ = a.step;
    u_ = a.u;
    has_ = true;
  }

 private:
  uint64_t step_ = 0;
  std::vector<double> u_;
  bool has_ = false;
};

/// A learner's view of a State message (core Observation) into `o`'s storage
/// (no allocation once it has the sizes): x(k) and, after a trial's first
/// state, the transition k-1 -> k: x(k-1), u(k-1) as applied, r(k-1); without
/// a transition x_prev and u_prev are empty and r_prev 0. An action is wanted
/// except at a trial's last state. Out of line (lockstep.cpp; see SamplePool).
void observe(const msg::State& s, Observation& o);
/// The same in a new Observation.
inline Observation observation_of(const msg::State& s) {
  Observation o;
  observe(s, o);
  return o;
}

}  // namespace mosaic
