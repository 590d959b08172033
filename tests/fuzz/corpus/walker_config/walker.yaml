# Two-link walker of Section 4 (Figures 9-11). Every constant the experiment
# uses is here; values are the paper's where it gives one, and the choices it
# leaves open are marked "(ours)" with a reason (README "Walker").
# Units: angles in degrees where the key ends in _deg, else rad; time [s];
# torque [N m]; lengths [m]; masses [kg].
task: walker
seeds: 10
first_seed: 0
trials: 10                 # walking trials per seed, each from a random initial state

plant:
  leg_mass: 0.5            # Figure 9
  leg_length: 0.1016       # Figure 9
  com_from_hip: 0.0508     # (ours) uniform rods: centre of mass at mid-leg
  gyration_radius: 0.02933 # (ours) uniform rod: l / sqrt(12)
  hip_mass: 0.0            # (ours) Figure 9 shows only the legs
  gravity: 9.81
  slope_deg: 0.0           # (ours) level ground
  hip_damping: 0.0         # (ours) no joint friction
  torque_limit: 0.05       # (ours) |T| <= 0.05 N m, about 20% of a leg's gravity torque at 30 deg
  dt: 0.01                 # control step = Euler step of the forward modules
  substeps: 10             # RK4 steps per control step; a heel strike is located inside one
  min_step_angle_deg: 10   # (ours) scuffing rule: no strike with the legs closer than this

task_params:
  stance_goal_deg: 15      # Eqs 35-36: the stance leg at +15 deg
  swing_goal_deg: -30      # the swinging leg at -30 deg
  action_cost: 0.1         # S(u) = 1/2 0.1 T^2
  trial_seconds: 10        # (ours) 10 s, the issue's 20 steps
  fall_hip_height: 0.5     # (ours) the hip below half a leg length ends the trial
  fall_leg_angle_deg: 80   # (ours) or a leg beyond 80 deg
  initial_angle_min_deg: 8 # (ours) starts just after a left heel strike
  initial_angle_max_deg: 16
  initial_stance_rate_min: 2.5
  initial_stance_rate_max: 3.5
  initial_swing_rate_min: -1.0
  initial_swing_rate_max: 1.0

pretraining:               # "random initial state and random action" (ours: amounts)
  episodes: 400
  episode_seconds: 1.0
  action_hold: 0.05
  angle_range_deg: 35
  stance_rate_range: 3.0
  swing_rate_range: 6.0
  em_iterations: 40
  restarts: 3

quick_pretraining:
  episodes: 80
  episode_seconds: 1.0
  action_hold: 0.05
  angle_range_deg: 35
  stance_rate_range: 3.0
  swing_rate_range: 6.0
  em_iterations: 20
  restarts: 2

reward_modules:            # two quadratic modules over (theta_L, theta_R)
  count: 2
  variance: 0.01           # sigma_r^2 (ours)
  alpha: 0.001             # alpha_r (ours)
  min_spatial_variance: 0.01
  ridge: 1.0e-6
  online_learning_rate: 0.0

forward_modules:           # twenty linear modules over x and T, spatial prior on the angles
  count: 20
  variance: 100.0          # sigma_f^2 (ours) [(rad/s^2)^2]
  alpha: 0.001             # alpha_f (ours)
  min_spatial_variance: 0.001
  ridge: 1.0e-6
  online_learning_rate: 0.0

rl_modules:                # one LQR-derived module per (reward, forward) pair
  tau: 1.0                 # discount 1/tau (Eq 18)
  q_floor: 1.0e-6          # added to each reward module's Q after the PSD projection

arbiter:                   # Eqs 17, 19, 23, 24, 29
  variance: 0.15           # sigma_c^2 (Section 3.2's value)
  alpha: 0.9
  selection_frequency_prior: true
  frequency_pseudo_count: 1.0
  reset_each_trial: true
