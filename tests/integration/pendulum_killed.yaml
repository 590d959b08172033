# Distributed run for the kill test: a short Action deadline so the plant
# reports misses within the launcher's grace second.
run:
  namespace: killed
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: ../../launch_scripts/pendulum.yaml
processes:
  - name: plant
    components:
      - plugin: mosaic::PendulumPlant
        name: plant
        ros__parameters: {action_deadline: 0.2}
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
