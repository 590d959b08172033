# walker_distributed.yaml with the plant on Fast DDS and the learners on
# Cyclone DDS: the two vendors interoperate on the wire (same numbers, tested).
#   mosaic launch walker_mixed_vendor.yaml --quick --seeds 1 --out results/walker-mixed
run:
  namespace: walker
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: walker.yaml
  qos: qos.yaml
processes:
  - name: plant
    dds: fastdds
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
