# The point mass on a line (tests/tasks/point_mass): two target rewards x two
# frictions, MOSAIC-MR through the generic components. Units: [m], [m/s],
# [N], [s]. The Python plant (python_plant.py) reads the plant, task_params
# and schedule blocks of this file too (flat YAML: numbers and [lists]).
task: point_mass
seeds: 2
first_seed: 0

plant:
  mass: 1.0                 # m [kg]
  frictions: [2.0, 6.0]     # mu_1, mu_2 [N s/m]: the two dynamics
  force_limit: 4.0          # |u| <= 4 N
  dt: 0.05                  # Euler step = control step [s]

task_params:
  targets: [-0.5, 0.5]      # p*_1, p*_2 [m]: the two reward functions
  action_cost: 0.1          # c of 1/2 c u^2
  trial_seconds: 4.0
  initial_position_range: 1.5   # p(0) in [-1.5, 1.5) m
  initial_velocity_range: 0.5   # v(0) in [-0.5, 0.5) m/s

schedule:                   # block b runs sub-environment (b - 1) mod 4
  blocks: 16
  trials_per_block: 10

pretraining:                # random forces in random sub-environments
  trials: 200
  trial_seconds: 2.0
  em_iterations: 20
  restarts: 3

reward_modules:             # quadratic in p, spatial prior on p
  count: 2
  variance: 0.01
  alpha: 0.1

forward_modules:            # linear in (p, v, u)
  count: 2
  variance: 0.01
  alpha: 0.1

rl_modules:
  count: 4
  tau: 1.0
  learning_rate: 0.5
  initial_weight_std: 0.01
  ngnet:
    position_centres: 9
    position_min: -2.0
    position_max: 2.0
    velocity_centres: 9
    velocity_min: -2.5
    velocity_max: 2.5

arbiter:
  variance: 0.15
  alpha: 0.9
