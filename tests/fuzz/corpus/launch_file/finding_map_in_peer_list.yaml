run:
  namespace: fuzz_seed
  domain_id: 7
  dds: cyclonedds
  intra_process: false
  parameters: pendulum.yaml
  algorithm: flat
  tau: 0.5
  qos: qos.yaml
  qos_overrides:
    /fuzz_seed/state: {publisher: {depth: 200, reliability: reliable}, subscription: {history: kùep_all}}
  transport:
    profile: unicast
    interfaces: [127.0.0.1]
    peers: [127.0.0.1parameters:, 10.0.0.6]
    shared_memory: false
processes:
  - name: learners
    dds: fastdds
    components:
      - {plugin: mosaic::RewardModules, name: reward}
      - plugin: mosaic::Arbiter
        name: arbiter
        ros__parameters:
          config: other.yaml
          r}n_id: r1
          qos_overrides:
            /fuzz_seed/action: {publisher: {deadline: {sec: 1, nsec: 500}, lifespan: 0.5}}
  - namó: plant
    components:
      - plugin: mosaic::PendulumPlant
