# The reduced study's budget arm (issue 26): does the gap at 10^6 env steps close, stay or grow
# with budget? Half Cheetah (every episode is 1000 steps, so a budget in steps is a budget in
# iterations), DR-G and both UOR methods at k = 1 and 21, seeds 2 and 4: 5 x 2 = 10 trials of
# 8 x 10^6 env steps (500 iterations of 16 episodes), with the second edition's settings
# (suites/reduced.yaml) otherwise. The held-out curve at every 1/16 of the budget (5 x 10^5 env
# steps), so that its second point is the second edition's budget of 10^6 steps; 20 episodes a
# point: 16 x 20 x 1000 = 3.2 x 10^5 steps, 4% of the training steps. Store:
# results/reference/reduced-budget.
name: reduced-budget
tasks: [half-cheetah]
methods:
  dr-g: {episodes_per_round: 16}
  db-uor: {k: [1, 21], blocks: 16}
  df-uor: {k: [1, 21], n1: 16, n2: 1, correlation: 0.99}
seeds: [2, 4]
budget:
  env_steps: 8000000
ppo:
  defaults:
    steps_per_iteration: 0       # one plan per iteration
evaluation:
  test_sets: [in-range, out-of-range]
  test_size: 100
  deterministic: false
  grid_cells: 10
  grid_per_cell: 1
  curve: {every: 0.0625, size: 20}
