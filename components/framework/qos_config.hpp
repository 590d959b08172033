// QoS from YAML: named profiles and ROS 2-shaped per-topic overrides.
//
// A QoS file (launch file `run.qos: FILE`; launch_scripts/qos.yaml lists every
// built-in profile with its values):
//   qos_profiles:
//     control: {reliability: reliable, durability: volatile, history: keep_last, depth: 100, deadline: 5.0}
//     mine:    {base: sensor_data, depth: 20}         # starts from another profile
//   qos_overrides:                                   # optional, as below
//
// qos_overrides, the shape rclcpp reads from a node's parameters (also
// accepted in a launch file's `run:` and in a component's ros__parameters):
//   qos_overrides:
//     /pendulum/state:                  # the fully qualified ROS topic name
//       publisher: {reliability: reliable, history: keep_all}
//       subscription:
//         deadline: {sec: 1, nsec: 0}   # or a number of seconds
//
// Policies: reliability (reliable | best_effort), durability (volatile |
// transient_local), history (keep_last | keep_all), depth, deadline, lifespan,
// liveliness (automatic | manual_by_topic), liveliness_lease_duration;
// durations as seconds or {sec, nsec}, 0 meaning infinite.
#pragma once

#include <map>
#include <string>

#include <yaml-cpp/yaml.h>

#include "mosaic/bridge/qos.hpp"

namespace mosaic {

struct QosFile {
  std::map<std::string, bridge::Qos> profiles;  // by name, each with its base applied
  bridge::QosOverrides overrides;
};

/// Throws std::runtime_error "file:line: problem".
QosFile load_qos_file(const std::string& path);
/// `node` is the map under a qos_overrides key; `file` names it in errors.
bridge::QosOverrides parse_qos_overrides(const YAML::Node& node, const std::string& file);
/// Makes every profile of the file known to bridge::qos_profile in this process.
void install_qos_profiles(const QosFile& f);

}  // namespace mosaic
