# The walker of Section 4 in two processes talking DDS on loopback: the
# walker plant (and the run's files) in one, MOSAIC-MR's walker agent in the
# other. Same numbers as the library runner (tested).
#   mosaic launch walker_distributed.yaml --quick --seeds 1 --out results/walker-dist
run:
  namespace: walker
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: walker.yaml
  qos: qos.yaml
processes:
  - name: plant
    components:
      - {plugin: mosaic::WalkerPlant, name: plant}
  - name: agent
    components:
      - {plugin: mosaic::WalkerAgent, name: agent}
