// Plug-ins found by name through a manifest, as rclcpp_components does with
// its resource index: the build writes build/lib/mosaic_components.manifest,
// one line per registered name:
//     component mosaic::RewardModules libmosaic_component_reward.so
//     task      pendulum              libmosaic_component_pendulum.so
// and a process loads only the libraries of the names it asks for, so a stale
// library left in the folder by an older build is never loaded. Further
// manifests (a user's own plug-ins) are read from the folders in
// MOSAIC_COMPONENT_PATH (colon-separated), before the build's own lib folder;
// a library path in a manifest is relative to the manifest's folder.
#pragma once

#include <string>
#include <vector>

namespace mosaic {

enum class PluginKind { component, task };

/// Loads the library that registers `name` (a component plug-in or a task),
/// once per process. Throws std::runtime_error naming the name, the manifests
/// read and what is known, when no manifest lists it or its library fails to load.
void load_plugin(PluginKind kind, const std::string& name);

/// Every name of `kind` the manifests list, sorted (for messages and --list).
std::vector<std::string> known_plugins(PluginKind kind);

}  // namespace mosaic
