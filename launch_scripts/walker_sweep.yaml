# A walker seed sweep spread over processes, as pendulum_sweep.yaml: one
# container per pipeline (the walker plant and the generic reward, forward,
# rl and arbiter of that pipeline's share of the seeds, talking in-process)
# and one walker recorder that gathers every seed into the library runner's
# files (trials.csv, trajectory.csv, modules.json; tested). On one machine:
#   mosaic launch walker_sweep.yaml --pipelines 4 --seeds 10 --out results/walker-sweep
run:
  namespace: walker_sweep
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: walker.yaml
  qos: qos.yaml
  pipelines: 2                   # --pipelines wins
processes:
  - name: recorder
    components:
      - {plugin: mosaic::WalkerRecorder, name: recorder}
  - name: seeds
    per_pipeline: true           # seeds_p0 .. seeds_p<J-1>, one container each
    components:
      - {plugin: mosaic::WalkerPlant, name: plant}
      - {plugin: mosaic::RewardModules, name: reward}
      - {plugin: mosaic::ForwardModules, name: forward}
      - {plugin: mosaic::RlModules, name: rl}
      - {plugin: mosaic::Arbiter, name: arbiter}
