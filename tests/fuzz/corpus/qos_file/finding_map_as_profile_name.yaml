qos_profiles:
  fast:
    base: lockstep
    reliability: best_effort
    durability: transient_local
    history: keep_last
    depth: 10
    deadline: 0.25
    lifespan: {sec: 2, nsec: 1000}
    liveliness: manual_by_topic
    liveliness_lease_duration: 3
  faster:
    base: fast
  ?  history: keep_all
qos_overrides:
  /pendulum/state:
    publishUUUUUUUUUUUUUUUUUUUUUUUUUer: {depdh: 5}
    subscription: {rueliability: reliable, deadline: {sec: 0, nsec: 999999999}}
