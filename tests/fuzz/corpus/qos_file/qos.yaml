# QoS profiles, by name. Components ask for a profile by name; a launch file
# that names this file (run.qos: qos.yaml) may redefine any of them or add new
# ones (base: another profile, then the policies that differ). These values
# are the built-in ones (a unit test keeps this file and the code equal).
# Policies: reliability reliable|best_effort, durability volatile|transient_local,
# history keep_last|keep_all, depth, deadline and lifespan [s or {sec, nsec}; 0
# infinite], liveliness automatic|manual_by_topic, liveliness_lease_duration.
qos_profiles:
  # ROS 2 presets, rmw's settings (rmw/qos_profiles.h).
  default:          {reliability: reliable, durability: volatile, history: keep_last, depth: 10}
  sensor_data:      {reliability: best_effort, durability: volatile, history: keep_last, depth: 5}
  system_default:   {reliability: reliable, durability: volatile, history: keep_last, depth: 1}
  parameters:       {reliability: reliable, durability: volatile, history: keep_last, depth: 1000}
  services_default: {reliability: reliable, durability: volatile, history: keep_last, depth: 10}
  # Ours.
  control:          {reliability: reliable, durability: volatile, history: keep_last, depth: 100, deadline: 5.0}
  telemetry:        {reliability: best_effort, durability: volatile, history: keep_last, depth: 10}
  latched:          {reliability: reliable, durability: transient_local, history: keep_last, depth: 1}
  # The pendulum run: every lock-step topic, and trial_summary.
  lockstep:         {base: control, history: keep_all, deadline: 0}
  lockstep_log:     {base: lockstep, durability: transient_local, history: keep_last, depth: 1000}

# Per-topic changes in ROS 2's qos_overrides shape, e.g.
# qos_overrides:
#   /pendulum/trial_summary:
#     subscription: {durability: volatile}
