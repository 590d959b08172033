# The walker with MOSAIC-MR as one component (mosaic::WalkerAgent: the
# core's MosaicMrLearner, the same control step the split components run)
# beside the plant and the walker recorder, for comparing the two forms.
# Same numbers (tested).
#   mosaic launch walker_agent.yaml --quick --seeds 1 --out results/walker-agent
run:
  namespace: walker
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: walker.yaml
  qos: qos.yaml
processes:
  - name: all
    components:
      - plugin: mosaic::WalkerPlant
        name: plant
        ros__parameters: {state_readers: 1}   # the agent alone reads the state
      - {plugin: mosaic::WalkerAgent, name: agent}
      - {plugin: mosaic::WalkerRecorder, name: recorder}
