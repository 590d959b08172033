# The paper's reference numbers (Sugimoto, Haruno, Doya, Kawato, Section 3):
# the one copy. mosaic_pendulum prints them beside ours in its comparison
# tables (C++: mosaic/paper_numbers.hpp, generated from this file at build
# time by bridge/codegen/mosaic_tables.py); `mosaic analysis plot` writes them
# into report.md (Python: mosaic_analysis.paper, which ships this file).

# Section 3.3, Figures 4b, 6a and 6b: the maximum cumulative reward per trial
# in each sub-environment, mean and standard deviation over `runs` runs, at
# the time constant tau [s].
comparison:
  tau: 1
  runs: 10
  algorithms:
    mosaic-mr: {purple: [8.49, 0.34], cyan: [8.47, 0.23], blue: [6.92, 0.47], green: [7.11, 0.42]}
    flat: {purple: [5.13, 0.29], cyan: [6.57, 0.66], blue: [3.73, 0.19], green: [4.01, 0.28]}
    mmrl: {purple: [5.72, 0.78], cyan: [6.4, 1.11], blue: [4.73, 1.46], green: [5.03, 1.55]}

# Section 3.4: MOSAIC-MR's learning speed e2 of the fit cumulative reward =
# e1 (1 - exp(-e2 block)) + e3 over the first part, per sub-environment, for
# the long and the short time constant tau [s].
learning_speed:
  - tau: 1
    e2: {purple: 0.12, cyan: 0.13, blue: 0.0077, green: 0.0087}
  - tau: 0.5
    e2: {purple: 0.65, cyan: 0.57, blue: 0.031, green: 0.02}
