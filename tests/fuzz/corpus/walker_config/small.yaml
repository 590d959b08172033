task: walker
seeds: 1
trials: 2
plant: {leg_mass: 0.5, slope_deg: 1.0, substeps: 4}
