# Walker 2d beside the reduced reproduction (suites/reduced.yaml): the same methods, k, seeds,
# round size (16 episodes per iteration for every method), budget (10^6 env steps per trial),
# PPO and test sets as its Hopper and Half Cheetah, as a suite of its own so that the finished
# 90-trial study and its document stay complete while these 30 trials run.
#   benchmarks/run_study.sh suites/reduced-walker.yaml reduced-walker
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
