# The pendulum experiment spread over four processes: plant | reward + forward |
# rl | arbiter + recorder. Run it with `mosaic launch`; each process may also be
# started by hand on another host with
#   mosaic_container --launch pendulum_distributed.yaml --process NAME
# (for a real network set run.transport: lan, or {profile: unicast, interfaces: [...], peers: [...]}).
run:
  namespace: pendulum
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: pendulum.yaml
  qos: qos.yaml                  # QoS profiles by name; qos_overrides: per topic, ROS 2 shape
processes:
  - name: plant
    components:
      - {plugin: mosaic::PendulumPlant, name: plant}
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
      - {plugin: mosaic::Recorder, name: recorder}
