# The learners alone, for a plant outside this code (python_plant.py, a robot
# driver, a simulator): the generic reward, forward, rl and arbiter components
# in one process; the plant joins the same domain and namespace over DDS.
#   build/bin/mosaic_container --launch tests/tasks/point_mass/point_mass_learners.yaml --process learners --domain 7 &
#   build/venv/bin/python tests/tasks/point_mass/python_plant.py --config tests/tasks/point_mass/point_mass.yaml --domain 7 --out /tmp/pm-py
run:
  namespace: point_mass
  domain_id: 0
  dds: cyclonedds
  transport: loopback
  parameters: point_mass.yaml
processes:
  - name: learners
    components:
      - {plugin: mosaic::RewardModules, name: reward}
      - {plugin: mosaic::ForwardModules, name: forward}
      - {plugin: mosaic::RlModules, name: rl}
      - {plugin: mosaic::Arbiter, name: arbiter}
