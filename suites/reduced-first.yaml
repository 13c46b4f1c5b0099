# The reduced reproduction, first edition (issue 15; the second edition is suites/reduced.yaml): what one two-core machine can run in a few hours, at a
# size where the policies learn. Hopper, Half Cheetah and Reacher; all six methods; DB-UOR and
# DF-UOR at k = 0, 1, 21; seeds 2, 4, 6: 3 tasks x (4 + 2 x 3) x 3 seeds = 90 trials.
#
# - Every method plans the same number of episodes per iteration on a task, so round size
#   alone orders no method (16 on Hopper and Half Cheetah: DB-UOR's 4 x 4 blocks, DF-UOR's
#   16 clusters of 1; 100 on Reacher: the paper's 10 x 10 blocks and 100 clusters).
# - Hopper and Half Cheetah: 10^6 env steps per trial (>= 62 PPO updates of 16 episodes).
# - Reacher: the paper's iteration structure, 100 fifty-step episodes per iteration for 1000
#   iterations (5 x 10^6 env steps), the paper's Reacher learning rates (Table 5: 5e-4 actor,
#   6e-4 critic) for every method, and 10 minibatches per epoch (the paper: full batch).
# - Every trial is tested on the in-range set (100 params from D, paper Table 1) and on the
#   out-of-range set (100 params from the bands just outside the ranges), actions sampled as
#   the authors' test script does.
# Its store, results/reference/reduced, is a record: its 54 UOR trials ran under method version 0
# (the `batch` advantage rule). Today's DB-UOR and DF-UOR are version 1 (`weighted`), so
# `robench run` on this file would train those 54 as new trials; `robench report --results
# results/reference/reduced` reports the record as it is.
# `robench check suites/reduced-first.yaml` prints what each method does per iteration.
name: reduced
tasks: [hopper, half-cheetah, reacher]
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
  - {task: reacher, method: dr-u, config: {episodes_per_round: 100}}
  - {task: reacher, method: dr-g, config: {episodes_per_round: 100}}
  - {task: reacher, method: epopt, config: {episodes_per_round: 100}}
  - {task: reacher, method: mrpo, config: {episodes_per_round: 100}}
  - {task: reacher, method: db-uor, config: {blocks: 100}}
  - {task: reacher, method: df-uor, config: {n1: 100}}
