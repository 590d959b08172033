# One learner of the library as a single component beside the plant and the
# recorder, in one process: flat RL and MMRL (Section 3.3), or MOSAIC-MR whole.
#   mosaic launch pendulum_agent.yaml                 # run.algorithm below
#   mosaic_container --launch pendulum_agent.yaml --process all --algorithm mmrl
# `mosaic run pendulum --algorithm flat|mmrl` uses this file.
run:
  namespace: pendulum
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: pendulum.yaml
  algorithm: flat                # flat | mmrl | mosaic-mr, for every component
  qos: qos.yaml                  # QoS profiles by name; qos_overrides: per topic, ROS 2 shape
processes:
  - name: all
    components:
      - plugin: mosaic::PendulumPlant
        name: plant
        ros__parameters: {state_readers: 1}   # the agent alone reads the state
      - {plugin: mosaic::PendulumAgent, name: agent}
      - {plugin: mosaic::Recorder, name: recorder}
