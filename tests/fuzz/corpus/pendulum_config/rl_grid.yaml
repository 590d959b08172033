task: pendulum
rl_modules:
  count: 4
  ngnet: {theta_centres: 15, theta_dot_centres: 15}
