# pendulum_sweep.yaml over a network of hosts without multicast: every host
# starts containers from this one file (each uses the listed interface it
# has, and finds the others by unicast to the peers). Three hosts, one
# pipeline each, the recorder on the first:
#   host 10.201.0.1:  mosaic_container --launch pendulum_sweep_hosts.yaml --process recorder --seeds 10 --out results/sweep &
#                     mosaic_container --launch pendulum_sweep_hosts.yaml --process seeds --pipeline 0 --seeds 10
#   host 10.201.0.2:  mosaic_container --launch pendulum_sweep_hosts.yaml --process seeds --pipeline 1 --seeds 10
#   host 10.201.0.3:  mosaic_container --launch pendulum_sweep_hosts.yaml --process seeds --pipeline 2 --seeds 10
# Every container needs the same --seeds (and --quick, --first-seed, --pipelines
# if given). Put your hosts' addresses below (and pipelines: the number of
# --pipeline shares; a host may run several, --pipeline 0-1, or several containers).
# launch_scripts/netns_hosts makes such a network of namespaces on one machine.
run:
  namespace: sweep
  domain_id: 0
  dds: cyclonedds
  transport:
    profile: unicast
    interfaces: [10.201.0.1, 10.201.0.2, 10.201.0.3]
    peers: [10.201.0.1, 10.201.0.2, 10.201.0.3]
  parameters: pendulum.yaml
  qos: qos.yaml
  pipelines: 3
processes:
  - name: recorder
    components:
      - {plugin: mosaic::Recorder, name: recorder}
  - name: seeds
    per_pipeline: true
    components:
      - {plugin: mosaic::PendulumPlant, name: plant}
      - {plugin: mosaic::RewardModules, name: reward}
      - {plugin: mosaic::ForwardModules, name: forward}
      - {plugin: mosaic::RlModules, name: rl}
      - {plugin: mosaic::Arbiter, name: arbiter}
