# A record of the first edition (suites/reduced-first.yaml): Walker 2d beside it, as a suite
# of its own, with the same methods, k, seeds, round size (16 episodes per iteration for every
# method), budget (10^6 env steps per trial), PPO and test sets as its Hopper and Half Cheetah.
# 24 of its 30 trials ran (results/reference/reduced-walker/, `robench report` reports them);
# its UOR trials are method version 0 (the first edition's `batch` advantage rule), which
# today's code would retrain. The second edition, suites/reduced.yaml, includes Walker 2d.
name: reduced-walker
tasks: [walker2d]
methods:
  dr-u: {episodes_per_round: 16}
  dr-g: {episodes_per_round: 16}
  epopt: {episodes_per_round: 16, epsilon: 0.1, warmup_fraction: 0.3}
  mrpo: {episodes_per_round: 16}
  db-uor: {k: [0, 1, 21], blocks: 16}
  df-uor: {k: [0, 1, 21], n1: 16, n2: 1, correlation: 0.99}
seeds: [2, 4, 6]
budget:
  env_steps: 1000000
ppo:
  defaults:
    steps_per_iteration: 0       # one plan per iteration
evaluation:
  test_sets: [in-range, out-of-range]
  test_size: 100
  deterministic: false
  grid_cells: 10
  grid_per_cell: 1
