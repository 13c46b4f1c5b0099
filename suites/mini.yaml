# A reduced reproduction for one machine (two cores, about 100 minutes):
# Hopper, Half Cheetah and Reacher; all six methods; UOR at k = 0, 1, 21; three seeds.
# 3 tasks x (4 + 2 x 3) x 3 seeds = 90 trials.
name: mini
tasks: [hopper, half-cheetah, reacher]
methods:
  dr-u: {episodes_per_round: 8}
  dr-g: {episodes_per_round: 8}
  epopt: {episodes_per_round: 20, epsilon: 0.1, warmup_iterations: 5}
  mrpo: {episodes_per_round: 20}
  db-uor: {k: [0, 1, 21], blocks: 25}
  df-uor: {k: [0, 1, 21], n1: 5, n2: 4, correlation: 0.9}
seeds: [2, 4, 6]
budget:
  env_steps: 200000
ppo:
  defaults:
    steps_per_iteration: 4000
evaluation:
  test_size: 100
  grid_cells: 10
  grid_per_cell: 1
