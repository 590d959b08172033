// Plug-in components hosted by mosaic_container (the analogue of
// rclcpp_components). A component is a class derived from Component in a
// shared library that registers it with MOSAIC_REGISTER_COMPONENT; the
// container loads libraries named libmosaic_component_*.so and creates
// components by their registered name.
#pragma once

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mosaic/bridge/node.hpp"

namespace mosaic {

/// What a plug-in receives, as rclcpp_components' NodeOptions: its instance
/// name and its parameters (framework/parameters.hpp declares and checks
/// them). The run's options (--seeds, --tau, --out, --pipelines, ...) arrive
/// as parameter overrides, never as fields here.
class FusedStep;

struct ComponentContext {
  std::string name;       // instance name from the launch file
  YAML::Node parameters;  // its ros__parameters with the container's overrides (may be empty)
  std::string source;     // where the parameters came from, for messages
  // Not an option but the process's wiring: for the reward, forward, rl and
  // arbiter components of a pipeline that the container fuses, the step they
  // share (framework/fused_step.hpp); else null.
  std::shared_ptr<FusedStep> fused = nullptr;
};

class Component {
 public:
  virtual ~Component() = default;
  /// Create publishers and subscriptions. Throws std::runtime_error with a
  /// message naming the bad parameter.
  virtual void configure(bridge::Node& node, const ComponentContext& context) = 0;
  /// Publishers whose expected readers, and subscriptions whose expected
  /// writers, are not matched yet, as "topic (m of n readers)". The container starts the run only when every
  /// component's list is empty (lock-step: no sample is lost to discovery).
  std::vector<std::string> missing_readers() const {
    std::vector<std::string> out;
    for (const auto& r : requirements_) {
      const int m = r.matched();
      if (m < r.count)
        out.push_back(r.topic + " (" + std::to_string(m) + " of " + std::to_string(r.count) + (r.writers ? " writers)" : " readers)"));
    }
    return out;
  }
  /// How many readers and writers the component declared it needs (the size
  /// missing_readers() has when none is matched).
  size_t required_peers() const { return requirements_.size(); }
  /// Called by the container between callbacks, at least every 10 ms.
  virtual void tick(std::chrono::steady_clock::time_point) {}
  /// Starts the run once every component in the process is configured and
  /// every required reader is matched.
  virtual void start() {}
  virtual bool done() const { return false; }
  /// Non-zero makes the container exit with an error naming the component.
  virtual int exit_code() const { return 0; }
  virtual std::string status() const { return ""; }
  /// True for a component that is made once per run even with --pipelines
  /// (it subscribes to every pipeline's topics, see ComponentContext).
  virtual bool aggregates_pipelines() const { return false; }
  /// True for a component that can be restarted alone and rejoin a running
  /// run (restart: rejoin; framework/journal.hpp): a learner that journals its
  /// inputs. A plant, which holds the run's clock, cannot.
  virtual bool can_rejoin() const { return false; }

 protected:
  /// Declares that `publisher` needs `readers` matched readers before the run starts.
  template <class P>
  void require_readers(const std::shared_ptr<P>& publisher, int readers) {
    requirements_.push_back({publisher->topic(), readers, false, [publisher] { return publisher->matched_readers(); }});
  }
  /// Declares that `subscription` needs `writers` matched writers, seen from
  /// the reader's side: some vendor pairings match a writer to a reader before
  /// the reader knows the writer, and the first samples would be lost.
  template <class S>
  void require_writers(const std::shared_ptr<S>& subscription, int writers = 1) {
    requirements_.push_back({subscription->topic(), writers, true, [subscription] { return subscription->matched_writers(); }});
  }

 private:
  struct Requirement {
    std::string topic;
    int count;
    bool writers;
    std::function<int()> matched;
  };
  std::vector<Requirement> requirements_;
};

using ComponentFactory = std::unique_ptr<Component> (*)();

/// The registry a component library fills when it is loaded.
std::map<std::string, ComponentFactory>& component_registry();

struct ComponentRegistrar {
  ComponentRegistrar(const char* name, ComponentFactory f) { component_registry()[name] = f; }
};

}  // namespace mosaic

#define MOSAIC_REGISTER_COMPONENT(Class, Name)                                                      \
  namespace {                                                                                       \
  std::unique_ptr<::mosaic::Component> mosaic_make_##Class() { return std::make_unique<Class>(); } \
  const ::mosaic::ComponentRegistrar mosaic_registrar_##Class(Name, &mosaic_make_##Class);          \
  }
