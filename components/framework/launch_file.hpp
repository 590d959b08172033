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
//     restart_limit: 3           # restarts of the run a failing `restart: on-failure` process may
//                                #   cause; of each `restart: rejoin` process, its restarts
//     security: creds            # DDS Security credentials (launch_scripts/make_security), relative
//                                #   to this file; --security wins; absent: no security
//     pipelines: 3               # copies of the run, each on its share of the seeds (default 1);
//                                #   --pipelines wins
//     qos_overrides:             # ROS 2 shape, for every component (qos_config.hpp)
//       /pendulum/state: {publisher: {depth: 200}}
//     transport:                 # or just the profile name: loopback | unicast | lan
//       profile: unicast         # loopback (default): 127.0.0.1 only; unicast: the
//       interfaces: [10.0.0.5]   #   interfaces and peers below, no multicast; of the
//       peers: [10.0.0.6]        #   interfaces, each host uses those it has (one file
//                                #   for every host); lan: the vendors' multicast defaults
//       shared_memory: false     # Fast DDS shared-memory transport beside UDP
//   processes:
//     - name: learners
//       dds: fastdds             # optional, per process
//       restart: on-failure      # never (default) | on-failure: when it fails, mosaic_launch
//                                #   restarts the whole run from its last checkpoint (--resume OUT)
//                                #   | rejoin: only this process is restarted, and its learners
//                                #   rejoin the waiting run from their checkpoints and input
//                                #   journals (framework/journal.hpp; needs --out, no plant)
//       per_pipeline: true       # one container per pipeline (<name>_p0 .. <name>_p<J-1>):
//                                #   mosaic_launch starts J of them, by hand give each
//                                #   --pipeline j (or j-k for several); default false: one
//                                #   container runs every pipeline of its components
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
  bool rejoin = false;              // restart: rejoin
  bool per_pipeline = false;        // per_pipeline: one container per pipeline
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
  int pipelines = 1;                  // run.pipelines (--pipelines wins)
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

/// The unicast profile on several hosts from one file: keeps those of
/// tc.interfaces that are addresses of this host (127.0.0.1 counts when the
/// loopback interface is up). "" or why not (none of them is this host's).
std::string keep_local_interfaces(bridge::TransportConfig& tc);

/// The start barrier's name of each process of a run of J pipelines: a
/// per_pipeline process is <name>_p0 .. <name>_p<J-1>, any other its name.
std::vector<std::string> barrier_names(const LaunchFile& lf, int pipelines);
/// qos_overrides keys name ROS topics in the launch file's namespace
/// (/<run.namespace>/state); a run in another one (--ns, or mosaic_launch's
/// own) applies them to the same topics there: /<from>/x becomes /<to>/x.
void move_overrides_namespace(bridge::QosOverrides& overrides, const std::string& from, const std::string& to);
/// The barrier name of pipeline j of a per_pipeline process.
std::string pipeline_process_name(const std::string& process, int j);

}  // namespace mosaic
