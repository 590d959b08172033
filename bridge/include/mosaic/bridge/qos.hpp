// QoS as a plain value, mapped the same way by every backend.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace mosaic::bridge {

struct Qos {
  enum class Reliability { reliable, best_effort };
  enum class Durability { volatile_, transient_local };
  enum class History { keep_last, keep_all };
  Reliability reliability = Reliability::reliable;
  Durability durability = Durability::volatile_;
  History history = History::keep_last;
  int depth = 10;                  // keep_last depth
  double deadline_seconds = 0.0;   // 0: infinite
  double lifespan_seconds = 0.0;   // 0: infinite

  bool operator==(const Qos&) const = default;
};

/// A ROS 2 preset or one of ours, by name: default, sensor_data,
/// system_default, parameters, services_default (rmw's settings), control,
/// telemetry, latched. Empty when the name is unknown.
std::optional<Qos> qos_profile(const std::string& name);
std::vector<std::string> qos_profile_names();

/// The policies on which a writer with `offered` cannot serve a reader that
/// `requested` (DDS request/offer rules); empty when compatible.
std::vector<std::string> incompatible_policies(const Qos& offered, const Qos& requested);

}  // namespace mosaic::bridge
