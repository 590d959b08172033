# The point mass in four processes talking DDS on loopback, laid out as the
# pendulum's and the walker's: plant | reward + forward | rl | arbiter.
# trials.csv equals mosaic_point_mass's byte for byte (tested, both vendors).
#   build/bin/mosaic_launch tests/tasks/point_mass/point_mass_distributed.yaml --dds fastdds --out /tmp/pm
run:
  namespace: point_mass
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: point_mass.yaml
processes:
  - name: plant
    components:
      - {plugin: mosaic::PointMassPlant, name: plant}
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
