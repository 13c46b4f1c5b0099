# The round-size arm of the reduced study (issue 35): does k = 21 reach its own target when
# its weights rest on about nine episodes per update instead of two?
#
# Half Cheetah at the paper's round: 100 episodes per iteration (DB-UOR in the paper's 10 x 10
# blocks, DF-UOR in 100 clusters of 1, DR-G 100 episodes), for as many PPO updates as the main
# study's Half Cheetah trials ran (63 iterations of 16 episodes there; 63 of 100 here, about
# 6.3 x 10^6 env steps). DR-G and both UOR methods at k = 1 and 21, seeds 2, 4, 6: 15 trials.
# Everything else is suites/reduced.yaml's (PPO, test sets, held-out curve), so the two differ
# in the round alone: the same number of updates, six times the episodes per update.
# Its store is results/reference/reduced-round; docs/REPRODUCTION.md compares it with the
# main study's 16-episode trials of the same seeds.
name: reduced-round
tasks: [half-cheetah]
methods:
  dr-g: {episodes_per_round: 100}
  db-uor: {k: [1, 21], blocks: 100}
  df-uor: {k: [1, 21], n1: 100, n2: 1, correlation: 0.99}
seeds: [2, 4, 6]
budget:
  iterations: 63
ppo:
  defaults:
    steps_per_iteration: 0       # one plan per iteration
evaluation:
  test_sets: [in-range, out-of-range]
  test_size: 100
  deterministic: false
  grid_cells: 10
  grid_per_cell: 1
  curve: {every: 0.1, size: 20}
