# The pendulum experiment as components in one container process.
run:
  namespace: pendulum
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: pendulum.yaml
  qos: qos.yaml                  # QoS profiles by name; qos_overrides: per topic, ROS 2 shape
processes:
  - name: all
    components:
      - {plugin: mosaic::PendulumPlant, name: plant}
      - {plugin: mosaic::RewardModules, name: reward}
      - {plugin: mosaic::ForwardModules, name: forward}
      - {plugin: mosaic::RlModules, name: rl}
      - {plugin: mosaic::Arbiter, name: arbiter}
      - {plugin: mosaic::Recorder, name: recorder}
