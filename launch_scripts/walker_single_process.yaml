# The walker of Section 4 as components in one process: the walker plant
# (which also writes the run's files: the strides are plant-internal) and
# MOSAIC-MR as the same generic reward, forward, rl and arbiter components
# the pendulum uses (the task comes from walker.yaml's `task: walker`).
# trials.csv, trajectory.csv and modules.json equal the library runner's
# (`mosaic run walker`) byte for byte (tested).
#   mosaic launch walker_single_process.yaml --quick --seeds 2 --out results/walker-components
run:
  namespace: walker
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: walker.yaml
  qos: qos.yaml
processes:
  - name: all
    components:
      - {plugin: mosaic::WalkerPlant, name: plant}
      - {plugin: mosaic::RewardModules, name: reward}
      - {plugin: mosaic::ForwardModules, name: forward}
      - {plugin: mosaic::RlModules, name: rl}
      - {plugin: mosaic::Arbiter, name: arbiter}
