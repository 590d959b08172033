#include "mosaic/bridge/qos.hpp"

#include <map>

namespace mosaic::bridge {

namespace {
using R = Qos::Reliability;
using D = Qos::Durability;
using H = Qos::History;
using L = Qos::Liveliness;

const std::map<std::string, Qos>& builtin_profiles() {
  // ROS presets as rmw defines them (rmw/qos_profiles.h); "system_default"
  // leaves everything to the vendor in ROS, here it is the DDS default
  // (reliable writer side, keep-last 1 is the DDS default depth).
  static const std::map<std::string, Qos> p = {
      {"default", {R::reliable, D::volatile_, H::keep_last, 10, 0.0, 0.0, L::automatic, 0.0}},
      {"sensor_data", {R::best_effort, D::volatile_, H::keep_last, 5, 0.0, 0.0, L::automatic, 0.0}},
      {"system_default", {R::reliable, D::volatile_, H::keep_last, 1, 0.0, 0.0, L::automatic, 0.0}},
      {"parameters", {R::reliable, D::volatile_, H::keep_last, 1000, 0.0, 0.0, L::automatic, 0.0}},
      {"services_default", {R::reliable, D::volatile_, H::keep_last, 10, 0.0, 0.0, L::automatic, 0.0}},
      // Ours. control: the lock-step topics; every sample matters, and a
      // deadline makes a silent peer visible. telemetry: watchers may drop.
      // latched: late joiners get the last value (module reports, run info).
      {"control", {R::reliable, D::volatile_, H::keep_last, 100, 5.0, 0.0, L::automatic, 0.0}},
      {"telemetry", {R::best_effort, D::volatile_, H::keep_last, 10, 0.0, 0.0, L::automatic, 0.0}},
      {"latched", {R::reliable, D::transient_local, H::keep_last, 1, 0.0, 0.0, L::automatic, 0.0}},
      // The pendulum run's lock-step topics: control, but keep-all (a writer
      // must never drop a sample a reader has not acknowledged yet: with
      // keep-last, a reader that lost a sample on the wire and acknowledges
      // late could find it overwritten and the run would stall) and no
      // deadline (the plant enforces its own). lockstep_log: trial_summary,
      // reliable and transient-local, so a late subscriber gets the last 1000
      // trials; keep-last, because a transient-local keep-all writer keeps
      // every sample for the life of the run (about 31 MB per seed of a full
      // run on Cyclone: peak RSS 45 MB against 15 MB with it volatile, one
      // seed). One trial takes 20-200 control steps, so a reader would have
      // to lag 1000 trials behind to lose one.
      {"lockstep", {R::reliable, D::volatile_, H::keep_all, 100, 0.0, 0.0, L::automatic, 0.0}},
      {"lockstep_log", {R::reliable, D::transient_local, H::keep_last, 1000, 0.0, 0.0, L::automatic, 0.0}},
  };
  return p;
}

std::map<std::string, Qos>& profiles() {
  static std::map<std::string, Qos> p = builtin_profiles();
  return p;
}
}  // namespace

std::optional<Qos> qos_profile(const std::string& name) {
  const auto it = profiles().find(name);
  if (it == profiles().end()) return std::nullopt;
  return it->second;
}

std::optional<Qos> builtin_qos_profile(const std::string& name) {
  const auto it = builtin_profiles().find(name);
  if (it == builtin_profiles().end()) return std::nullopt;
  return it->second;
}

void set_qos_profile(const std::string& name, const Qos& qos) { profiles()[name] = qos; }

std::vector<std::string> qos_profile_names() {
  std::vector<std::string> n;
  for (const auto& [k, v] : profiles()) n.push_back(k);
  return n;
}

Qos QosOverride::apply(Qos q) const {
  for_each_policy([&](auto mine, auto field) {
    if (this->*mine) q.*field = *(this->*mine);
  });
  return q;
}

void QosOverride::merge(const QosOverride& other) {
  for_each_policy([&](auto mine, auto) {
    if (other.*mine) this->*mine = other.*mine;
  });
}

Qos QosOverrides::for_publisher(const std::string& ros_name, const Qos& q) const {
  const auto it = topics.find(ros_name);
  return it != topics.end() && it->second.publisher ? it->second.publisher->apply(q) : q;
}

Qos QosOverrides::for_subscription(const std::string& ros_name, const Qos& q) const {
  const auto it = topics.find(ros_name);
  return it != topics.end() && it->second.subscription ? it->second.subscription->apply(q) : q;
}

void QosOverrides::merge(const QosOverrides& other) {
  const auto combine = [](std::optional<QosOverride>& mine, const std::optional<QosOverride>& theirs) {
    if (!theirs) return;
    if (!mine) mine = QosOverride{};
    mine->merge(*theirs);
  };
  for (const auto& [topic, e] : other.topics) {
    combine(topics[topic].publisher, e.publisher);
    combine(topics[topic].subscription, e.subscription);
  }
}

std::vector<std::string> incompatible_policies(const Qos& offered, const Qos& requested) {
  std::vector<std::string> out;
  if (offered.reliability == R::best_effort && requested.reliability == R::reliable) out.push_back("RELIABILITY");
  if (offered.durability == D::volatile_ && requested.durability == D::transient_local) out.push_back("DURABILITY");
  const double od = offered.deadline_seconds, rd = requested.deadline_seconds;
  if (rd > 0.0 && (od == 0.0 || od > rd)) out.push_back("DEADLINE");
  // Liveliness: the offered kind at least the requested (automatic <
  // manual_by_topic), the offered lease no longer than the requested.
  const double ol = offered.liveliness_lease_seconds, rl = requested.liveliness_lease_seconds;
  if (static_cast<int>(offered.liveliness) < static_cast<int>(requested.liveliness) || (rl > 0.0 && (ol == 0.0 || ol > rl)))
    out.push_back("LIVELINESS");
  return out;
}

}  // namespace mosaic::bridge
