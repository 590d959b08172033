# The walker of Section 4 in four processes talking DDS on loopback, laid out
# as the pendulum's: plant | reward + forward | rl | arbiter + recorder (the
# run's files), the same generic components (the task comes from walker.yaml's
# `task: walker`). Same numbers as the library runner (tested, both vendors).
#   mosaic launch walker_distributed.yaml --quick --seeds 1 --out results/walker-dist
run:
  namespace: walker
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: walker.yaml
  qos: qos.yaml
processes:
  - name: plant
    components:
      - {plugin: mosaic::WalkerPlant, name: plant}
  - name: models
    components:
      - {plugin: mosaic::RewardModules, name: reward}
      - {plugin: mosaic::ForwardModules, name: forward}
  - name: rl
    components:
      - {plugin: mosaic::RlModules, name: rl}
  - name: arbiter
    components:
      - {plugin: mosaic::Arbiter, name: arbiter}
      - {plugin: mosaic::WalkerRecorder, name: recorder}
