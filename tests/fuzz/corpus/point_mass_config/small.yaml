task: point_mass
seeds: 1
plant: {mass: 1.0}
