# The point mass as components in one process: its plant and MOSAIC-MR as the
# generic reward, forward, rl and arbiter components (the task comes from
# point_mass.yaml's `task: point_mass`). trials.csv equals mosaic_point_mass's
# byte for byte (tested).
#   build/bin/mosaic_launch tests/tasks/point_mass/point_mass_single_process.yaml --out /tmp/pm
run:
  namespace: point_mass
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: point_mass.yaml
processes:
  - name: all
    components:
      - {plugin: mosaic::PointMassPlant, name: plant}
      - {plugin: mosaic::RewardModules, name: reward}
      - {plugin: mosaic::ForwardModules, name: forward}
      - {plugin: mosaic::RlModules, name: rl}
      - {plugin: mosaic::Arbiter, name: arbiter}
