# The pendulum experiment over three hosts without multicast: the plant on
# one, the learners (reward, forward, rl, arbiter) on the second, the
# recorder on the third; every host starts its container from this one file
# (each uses the listed interface it has, and finds the others by unicast):
#   host 10.201.0.1:  mosaic_container --launch pendulum_three_hosts.yaml --process plant
#   host 10.201.0.2:  mosaic_container --launch pendulum_three_hosts.yaml --process learners
#   host 10.201.0.3:  mosaic_container --launch pendulum_three_hosts.yaml --process recorder --out results/hosts
# with the same --seeds / --quick / --ns on each. Put your hosts' addresses below.
# launch_scripts/netns_hosts makes such a network of namespaces on one machine
# (tests/integration/netns/hosts_test.cpp runs this file there).
run:
  namespace: pendulum
  domain_id: 0
  dds: cyclonedds
  transport:
    profile: unicast
    interfaces: [10.201.0.1, 10.201.0.2, 10.201.0.3]
    peers: [10.201.0.1, 10.201.0.2, 10.201.0.3]
  parameters: pendulum.yaml
  qos: qos.yaml
processes:
  - name: plant
    components:
      - {plugin: mosaic::PendulumPlant, name: plant}
  - name: learners
    components:
      - {plugin: mosaic::RewardModules, name: reward}
      - {plugin: mosaic::ForwardModules, name: forward}
      - {plugin: mosaic::RlModules, name: rl}
      - {plugin: mosaic::Arbiter, name: arbiter}
  - name: recorder
    components:
      - {plugin: mosaic::Recorder, name: recorder}
