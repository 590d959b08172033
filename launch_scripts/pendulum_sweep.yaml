# A seed sweep spread over processes: one container per pipeline (the plant,
# reward, forward, rl and arbiter of that pipeline's share of the seeds,
# talking in-process) and one recorder that gathers every seed into the
# library runner's files. On one machine:
#   mosaic launch pendulum_sweep.yaml --pipelines 4 --seeds 10 --out results/sweep
# On several hosts: pendulum_sweep_hosts.yaml (the same processes over a network).
run:
  namespace: sweep
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: pendulum.yaml
  qos: qos.yaml
  pipelines: 2                   # --pipelines wins
processes:
  - name: recorder
    components:
      - {plugin: mosaic::Recorder, name: recorder}
  - name: seeds
    per_pipeline: true           # seeds_p0 .. seeds_p<J-1>, one container each
    components:
      - {plugin: mosaic::PendulumPlant, name: plant}
      - {plugin: mosaic::RewardModules, name: reward}
      - {plugin: mosaic::ForwardModules, name: forward}
      - {plugin: mosaic::RlModules, name: rl}
      - {plugin: mosaic::Arbiter, name: arbiter}
