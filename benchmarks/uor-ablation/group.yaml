# The UOR advantage-rule ablation, arm "group": DB-UOR and DF-UOR at k = 1 and 21 on
# Hopper, Half Cheetah and Reacher, seeds 2, 4 and 6, with the reduced study's settings
# (suites/reduced.yaml) and one change, ppo.advantage_norm: group. The arm "batch" (the rule the
# reduced study ran with) is that study's own UOR trials at k = 1 and 21, which this file would
# plan under exactly their ids without the advantage_norm line.
#   benchmarks/run_uor_ablation.sh          runs both arms in the background, committing the store
#   python benchmarks/uor_ablation.py       writes benchmarks/results/uor_ablation.{md,csv}
name: uor-ablation-group
tasks: [hopper, half-cheetah, reacher]
methods:
  db-uor: {k: [1, 21], blocks: 16}
  df-uor: {k: [1, 21], n1: 16, n2: 1, correlation: 0.99}
seeds: [2, 4, 6]
budget:
  env_steps: 1000000
ppo:
  defaults:
    steps_per_iteration: 0       # one plan per iteration
    advantage_norm: group
  tasks:
    reacher:
      actor_lr: 0.0005
      critic_lr: 0.0006
      n_minibatches: 10
evaluation:
  test_sets: [in-range, out-of-range]
  test_size: 100
  deterministic: false
  grid_cells: 10
  grid_per_cell: 1
overrides:
  - {task: reacher, budget: {iterations: 1000}}
  - {task: reacher, method: db-uor, config: {blocks: 100}}
  - {task: reacher, method: df-uor, config: {n1: 100}}
