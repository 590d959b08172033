# The walker of Section 4 as components in one process: the walker plant
# (which also writes the run's files: the strides are plant-internal) and
# MOSAIC-MR's walker agent. trials.csv and trajectory.csv equal the library
# runner's (`mosaic run walker`) byte for byte (tested).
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
      - {plugin: mosaic::WalkerAgent, name: agent}
