// QoS as a plain value, mapped the same way by every backend.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mosaic::bridge {

/// How long a reliable write may block for room in its writer's history [s]:
/// longer than either vendor's participant lease (Cyclone 10 s, Fast DDS 20 s),
/// so a reader that vanished unannounced delays a run instead of failing it.
inline constexpr int kMaxBlockingSeconds = 30;

struct Qos {
  enum class Reliability { reliable, best_effort };
  enum class Durability { volatile_, transient_local };
  enum class History { keep_last, keep_all };
  enum class Liveliness { automatic, manual_by_topic };
  Reliability reliability = Reliability::reliable;
  Durability durability = Durability::volatile_;
  History history = History::keep_last;
  int depth = 10;                  // keep_last depth
  double deadline_seconds = 0.0;   // 0: infinite
  double lifespan_seconds = 0.0;   // 0: infinite
  Liveliness liveliness = Liveliness::automatic;
  double liveliness_lease_seconds = 0.0;  // 0: infinite

  bool operator==(const Qos&) const = default;
};

/// A named profile: the ROS 2 presets with rmw's settings (default,
/// sensor_data, system_default, parameters, services_default), ours
/// (control, telemetry, latched, and lockstep / lockstep_log for the
/// pendulum run's topics), and any a QoS YAML file added or redefined
/// (set_qos_profile). Empty when the name is unknown.
std::optional<Qos> qos_profile(const std::string& name);
std::vector<std::string> qos_profile_names();
/// Adds or redefines a profile for this process (from a QoS YAML file). Not
/// thread-safe against concurrent qos_profile(): call before components start.
void set_qos_profile(const std::string& name, const Qos& qos);
/// The built-in value of a profile, ignoring set_qos_profile (tests, docs).
std::optional<Qos> builtin_qos_profile(const std::string& name);

/// Per-topic changes in ROS 2's `qos_overrides` shape: each policy that is
/// set replaces the one the code asked for.
struct QosOverride {
  std::optional<Qos::Reliability> reliability;
  std::optional<Qos::Durability> durability;
  std::optional<Qos::History> history;
  std::optional<int> depth;
  std::optional<double> deadline_seconds, lifespan_seconds;
  std::optional<Qos::Liveliness> liveliness;
  std::optional<double> liveliness_lease_seconds;
  Qos apply(Qos q) const;
  /// Takes every policy `other` sets (other wins).
  void merge(const QosOverride& other);

 private:
  /// Calls f(&QosOverride::policy, &Qos::policy) for every policy: the one list of them.
  template <class F>
  static void for_each_policy(F&& f) {
    f(&QosOverride::reliability, &Qos::reliability);
    f(&QosOverride::durability, &Qos::durability);
    f(&QosOverride::history, &Qos::history);
    f(&QosOverride::depth, &Qos::depth);
    f(&QosOverride::deadline_seconds, &Qos::deadline_seconds);
    f(&QosOverride::lifespan_seconds, &Qos::lifespan_seconds);
    f(&QosOverride::liveliness, &Qos::liveliness);
    f(&QosOverride::liveliness_lease_seconds, &Qos::liveliness_lease_seconds);
  }
};

/// qos_overrides: fully qualified ROS topic name ("/pendulum/state") ->
/// the override for its publishers and for its subscriptions.
struct QosOverrides {
  struct Entry {
    std::optional<QosOverride> publisher, subscription;
  };
  std::map<std::string, Entry> topics;
  Qos for_publisher(const std::string& ros_name, const Qos& q) const;
  Qos for_subscription(const std::string& ros_name, const Qos& q) const;
  /// Adds other's entries; a policy set in both takes other's value.
  void merge(const QosOverrides& other);
};

/// The policies on which a writer with `offered` cannot serve a reader that
/// `requested` (DDS request/offer rules); empty when compatible.
std::vector<std::string> incompatible_policies(const Qos& offered, const Qos& requested);

}  // namespace mosaic::bridge
