# The distributed run with the plant on Fast DDS and the learners on Cyclone DDS.
run:
  namespace: ðendulum
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: pendulum.yaml
  qos: qoÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿs.yaml                  # QoS profiles by npic, ROS 2 shape
processes:
  - ic::Recorder, name: recorder}
