# Pendulum swing-up with multiple goals and dynamics (Section 3 of the paper).
# Every constant the experiment uses is here; values are the paper's where it
# gives one, and the choices it leaves open are marked "(ours)" with a reason.
# Units: angles [rad] unless named _deg, time [s], torque [N m].
task: pendulum
algorithm: mosaic-mr        # mosaic-mr | flat | mmrl (Section 3.3); --algorithm overrides
seeds: 10                   # Section 3.2: 10 simulation runs; --seeds overrides
first_seed: 0

plant:                      # Eq 32 and the Figure 2 caption
  mass: 1.0                 # m [kg]
  length: 1.0               # l [m]
  friction: 0.1             # mu
  gravity: 9.81             # g [m/s^2]
  torque_limit: 10.0        # |T| <= 10 N m
  noise_std: 0.1            # N(0, 0.1^2) on theta_ddot, drawn once per step and held
  dt: 0.05                  # RK4 step = control step = Euler step of learning
  wind: 5.0                 # w of F_wind [N]; F_nowind has 0

task_params:                # Eqs 30-31 and Section 3.2
  goal_angle_deg: 45        # R_l: theta_0 = -45 deg, R_r: +45 deg
  action_cost: 0.001        # S(u) = 1/2 0.001 T^2
  trial_seconds: 10
  over_rotation_speed: 9.42477796076938   # |theta_dot| > 3 pi ends the trial
  over_rotation_penalty: 1.0              # (ours, Doya 2000) reward -1 for 1 s
  over_rotation_penalty_seconds: 1.0
  initial_theta_range: 3.14159265358979   # theta(0) ~ U[-pi, pi]
  initial_theta_dot_range: 6.28318530717959   # theta_dot(0) ~ U[-2 pi, 2 pi]

schedule:                   # Figure 2c and footnote 2: blocks of 100 trials
  part1_blocks: 40          # purple, cyan, blue, green in turn
  part2_blocks: 20          # purple, cyan
  part3_blocks: 20          # blue, green
  trials_per_block: 100

quick_schedule:             # --quick: the same three parts, short
  part1_blocks: 4
  part2_blocks: 2
  part3_blocks: 2
  trials_per_block: 10

pretraining:                # Section 3.1: random actions before RL (ours: amounts)
  trials: 1000              # random-action trials, each in a random sub-environment
  trial_seconds: 1.0        # short trials from uniform starts cover the state space
  em_iterations: 20         # batch EM (Eqs 7-9)
  restarts: 3               # EM starts; the highest log evidence is kept

quick_pretraining:
  trials: 200
  trial_seconds: 1.0
  em_iterations: 10
  restarts: 2

reward_modules:             # Eqs 1-10, 33: four quadratic modules
  count: 4
  variance: 0.05            # sigma_r^2 (ours; chosen by the runs in README "Choosing the free parameters")
  alpha: 0.001              # alpha_r (ours): memory of about 0.15 s, so r_hat follows theta
  min_spatial_variance: 0.01
  ridge: 1.0e-6
  online_learning_rate: 0.0 # Eq 10 eta during RL; 0 keeps the pretrained modules

forward_modules:            # Eqs 11-16, 34: four linear modules
  count: 4
  variance: 4.0             # sigma_f^2 (ours): the size of a linear piece's error on sin(theta)
  alpha: 0.001              # alpha_f (ours): short memory so modules hand over as theta moves
  min_spatial_variance: 0.01
  ridge: 1.0e-6
  online_learning_rate: 0.001  # (ours) Eq 10 during RL, see README "Assumptions"

rl_modules:                 # Eqs 17-28, Section 3.2
  count: 4                  # modules A-D
  tau: 1.0                  # --tau overrides
  learning_rate: 0.5        # eta_c (ours)
  initial_weight_std: 0.01  # (ours) small random weights break the symmetry of A-D
  ngnet:                    # Doya 2000: normalized Gaussian network on a grid
    theta_centres: 15       # periodic theta
    theta_dot_centres: 15
    theta_dot_max: 9.42477796076938   # theta_dot centres span [-3 pi, 3 pi]

arbiter:                    # Eqs 17, 19, 23, 24, 29
  variance: 0.15            # sigma_c^2 (Section 3.2)
  alpha: 0.9                # alpha_c (Section 3.2)
  selection_frequency_prior: true
  frequency_pseudo_count: 1.0
  reset_each_trial: true    # Eq 24's sum starts at the trial's t = 0
