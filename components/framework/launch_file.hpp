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
//   processes:
//     - name: learners
//       dds: fastdds             # optional, per process
//       components:
//         - {plugin: mosaic::RewardModules, name: reward}
//         - plugin: mosaic::Arbiter
//           name: arbiter
//           ros__parameters: {config: other.yaml}
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace mosaic {

struct LaunchComponent {
  std::string plugin, name;
  YAML::Node parameters;  // ros__parameters, with config and run_id filled in
};

struct LaunchProcess {
  std::string name, dds;
  std::vector<LaunchComponent> components;
};

struct LaunchFile {
  std::string path, ns = "mosaic", dds, transport = "loopback";
  int domain_id = 0;
  bool intra_process = true;
  std::vector<LaunchProcess> processes;
  const LaunchProcess* find(const std::string& name) const;
};

/// Throws std::runtime_error "file:line: problem" on any bad or unknown key.
LaunchFile load_launch_file(const std::string& path);

}  // namespace mosaic
