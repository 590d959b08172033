# The walker of Section 4 as components in one process: the walker plant
# (which publishes each finished trial with its strides: they are
# plant-internal), MOSAIC-MR as the same generic reward, forward, rl and
# arbiter components the pendulum uses (the task comes from walker.yaml's
# `task: walker`), and the walker recorder, which writes the run's files.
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
      - {plugin: mosaic::WalkerRecorder, name: recorder}
