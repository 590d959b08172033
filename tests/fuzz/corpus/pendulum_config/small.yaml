task: pendulum
seeds: 2
schedule: {part1_blocks: 4, part2_blocks: 2, part3_blocks: 2, trials_per_block: 10}
reward_modules: {count: 4}
