#include "mosaic/bridge/qos.hpp"

#include <map>

namespace mosaic::bridge {

namespace {
using R = Qos::Reliability;
using D = Qos::Durability;
using H = Qos::History;

const std::map<std::string, Qos>& profiles() {
  // ROS presets as rmw defines them (rmw/qos_profiles.h); "system_default"
  // leaves everything to the vendor in ROS, here it is the DDS default
  // (reliable writer side, keep-last 1 is the DDS default depth).
  static const std::map<std::string, Qos> p = {
      {"default", {R::reliable, D::volatile_, H::keep_last, 10, 0.0, 0.0}},
      {"sensor_data", {R::best_effort, D::volatile_, H::keep_last, 5, 0.0, 0.0}},
      {"system_default", {R::reliable, D::volatile_, H::keep_last, 1, 0.0, 0.0}},
      {"parameters", {R::reliable, D::volatile_, H::keep_last, 1000, 0.0, 0.0}},
      {"services_default", {R::reliable, D::volatile_, H::keep_last, 10, 0.0, 0.0}},
      // Ours. control: the lock-step topics; every sample matters, and a
      // deadline makes a silent peer visible. telemetry: watchers may drop.
      // latched: late joiners get the last value (module reports, run info).
      {"control", {R::reliable, D::volatile_, H::keep_last, 100, 5.0, 0.0}},
      {"telemetry", {R::best_effort, D::volatile_, H::keep_last, 10, 0.0, 0.0}},
      {"latched", {R::reliable, D::transient_local, H::keep_last, 1, 0.0, 0.0}},
  };
  return p;
}
}  // namespace

std::optional<Qos> qos_profile(const std::string& name) {
  const auto it = profiles().find(name);
  if (it == profiles().end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> qos_profile_names() {
  std::vector<std::string> n;
  for (const auto& [k, v] : profiles()) n.push_back(k);
  return n;
}

std::vector<std::string> incompatible_policies(const Qos& offered, const Qos& requested) {
  std::vector<std::string> out;
  if (offered.reliability == R::best_effort && requested.reliability == R::reliable) out.push_back("RELIABILITY");
  if (offered.durability == D::volatile_ && requested.durability == D::transient_local) out.push_back("DURABILITY");
  const double od = offered.deadline_seconds, rd = requested.deadline_seconds;
  if (rd > 0.0 && (od == 0.0 || od > rd)) out.push_back("DEADLINE");
  return out;
}

}  // namespace mosaic::bridge
