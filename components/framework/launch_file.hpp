// The launch YAML: which containers (processes) run which components, with
// which vendor, namespace, domain and transport.
//
//   run:
//     namespace: pendulum        # topics rt/<namespace>/...; one run per namespace
//     domain_id: 0
//     dds: cyclonedds            # default vendor; --dds overrides every process
//     transport: loopback        # loopback | lan
//     intra_process: true        # deliver in-process without serialising (default)
//     parameters: pendulum.yaml  # experiment file, relative to this file
//     algorithm: flat            # for every component (else the experiment file's); --algorithm wins
//     tau: 0.5                   # likewise; --tau wins
//     checkpoint_every: 5        # blocks between checkpoints into OUT/checkpoints (default 10, 0 none);
//                                #   --checkpoint-every wins (framework/checkpoints.hpp)
//     qos: qos.yaml              # QoS profiles (qos_config.hpp), relative to this file
//     restart_limit: 3           # restarts of the run a failing `restart: on-failure` process may cause
//     security: creds            # DDS Security credentials (launch_scripts/make_security), relative
//                                #   to this file; --security wins; absent: no security
//     qos_overrides:             # ROS 2 shape, for every component (qos_config.hpp)
//       /pendulum/state: {publisher: {depth: 200}}
//     transport:                 # or just the profile name: loopback | unicast | lan
//       profile: unicast         # loopback (default): 127.0.0.1 only; unicast: the
//       interfaces: [10.0.0.5]   #   interfaces and peers below, no multicast;
//       peers: [10.0.0.6]        #   lan: the vendors' multicast defaults
//       shared_memory: false     # Fast DDS shared-memory transport beside UDP
//   processes:
//     - name: learners
//       dds: fastdds             # optional, per process
//       restart: on-failure      # never (default) | on-failure: when it fails, mosaic_launch
//                                #   restarts the whole run from its last checkpoint (--resume OUT)
//       components:
//         - {plugin: mosaic::RewardModules, name: reward}
//         - plugin: mosaic::Arbiter
//           name: arbiter
//           ros__parameters: {config: other.yaml}   # qos_overrides: here too
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "mosaic/bridge/backend.hpp"
#include "mosaic/task/yaml_reader.hpp"
#include "qos_config.hpp"

namespace mosaic {

struct LaunchComponent {
  std::string plugin, name;
  YAML::Node parameters;  // ros__parameters, with config and run_id filled in, qos_overrides taken out
  bridge::QosOverrides qos_overrides;  // the run's, then the component's own
};

struct LaunchProcess {
  std::string name, dds;
  bool restart_on_failure = false;  // restart: on-failure
  std::vector<LaunchComponent> components;
};

struct LaunchFile {
  std::string path, ns = "mosaic", dds;
  bridge::TransportConfig transport;  // domain_id is domain_id below
  QosFile qos;                        // run.qos, profiles to install in every container
  std::string algorithm;              // run.algorithm ("" : the experiment file's)
  double tau = 0.0;                   // run.tau (0: the experiment file's)
  int checkpoint_every = -1;          // run.checkpoint_every (-1: the container's default)
  int restart_limit = 3;              // run.restart_limit: restarts of the run, at most
  int domain_id = 0;
  bool intra_process = true;
  std::string security;               // run.security, resolved ("" : off unless --security)
  std::vector<LaunchProcess> processes;
  const LaunchProcess* find(const std::string& name) const;
};

/// Throws std::runtime_error "file:line: problem" on any bad or unknown key.
LaunchFile load_launch_file(const std::string& path);

/// A component's ros__parameters with qos_overrides taken out and parsed
/// (merged over `run`); the rest stays for the component.
bridge::QosOverrides take_qos_overrides(YAML::Node& parameters, const bridge::QosOverrides& run, const std::string& file);

/// Reads `transport:` (a profile name or a map, see above) into tc. Throws YamlError.
void read_transport(YamlMap& run, bridge::TransportConfig& tc);

}  // namespace mosaic
