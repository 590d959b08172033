# The distributed run with the plant on Fast DDS and the learners on Cyclone DDS.
run:
  namespace: pendulum
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: pendulum.yaml
  qos: qos.yaml                  # QoS profiles by name; qos_overrides: per topic, ROS 2 shape
processes:
  - name: plant
    dds: fastdds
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
