# The reduced reproduction, second edition (issue 26): what one two-core machine runs over a
# few sittings, at a size where the policies learn. Hopper, Half Cheetah, Walker 2d and
# Reacher; all six methods; DB-UOR and DF-UOR at k = 0, 1, 21; seeds 2, 4, 6:
# 4 tasks x (4 + 2 x 3) x 3 seeds = 120 trials. Its store is results/reference/reduced-2.
# The first edition (three tasks, no held-out curves, UOR under the batch advantage rule) is
# suites/reduced-first.yaml; its store results/reference/reduced stays as a record.
#
# - Every method plans the same number of episodes per iteration on a task, so round size
#   alone orders no method (16 on Hopper, Half Cheetah and Walker 2d: DB-UOR's 4 x 4 blocks,
#   DF-UOR's 16 clusters of 1; 100 on Reacher: the paper's 10 x 10 blocks and 100 clusters).
# - Hopper, Half Cheetah and Walker 2d: 10^6 env steps per trial (>= 62 PPO updates of 16
#   episodes); Walker 2d has Hopper's settings.
# - Reacher: the paper's iteration structure, 100 fifty-step episodes per iteration for 1000
#   iterations (5 x 10^6 env steps), the paper's Reacher learning rates (Table 5: 5e-4 actor,
#   6e-4 critic) for every method, and 10 minibatches per epoch (the paper: full batch).
# - DB-UOR and DF-UOR use their default advantage rule, `weighted` (centred and scaled under
#   the episode weights; method version 1), the rule the ablation chose
#   (benchmarks/uor_ablation.py, docs/REPRODUCTION.md).
# - Held-out learning curve: at every 10% of the budget the current policy runs 20 episodes
#   on a fixed validation set drawn from D (not the test sets). On the 1000-step robots that
#   costs at most 10 x 20 x 1000 = 2 x 10^5 steps, 20% of the training steps; on Reacher
#   10 x 20 x 50 = 10^4 steps, 0.2%.
# - Every trial is tested on the in-range set (100 params from D, paper Table 1) and on the
#   out-of-range set (100 params from the bands just outside the ranges), actions sampled as
#   the authors' test script does.
# `robench check suites/reduced.yaml -w 2` prints what each method does per iteration and how
# long the suite takes here.
name: reduced-2
tasks: [hopper, half-cheetah, walker2d, reacher]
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
  curve: {every: 0.1, size: 20}
overrides:
  - {task: reacher, budget: {iterations: 1000}}
  - {task: reacher, method: dr-u, config: {episodes_per_round: 100}}
  - {task: reacher, method: dr-g, config: {episodes_per_round: 100}}
  - {task: reacher, method: epopt, config: {episodes_per_round: 100}}
  - {task: reacher, method: mrpo, config: {episodes_per_round: 100}}
  - {task: reacher, method: db-uor, config: {blocks: 100}}
  - {task: reacher, method: df-uor, config: {n1: 100}}
report:
  # The paper's three claims (Tables 2-4), tested across tasks by robench report: each UOR
  # method against the strongest baseline, with verdicts no stronger than the CIs allow.
  claims:
    - {name: best on E_1 (Table 2), metric: E1, methods: [db-uor, df-uor],
       against: [dr-u, dr-g, epopt, mrpo]}
    - {name: competitive on the average return E_0 (Table 3), metric: E0,
       methods: [db-uor, df-uor], against: [dr-u, dr-g, epopt, mrpo],
       kind: not worse, margin: 0.1}
    - {name: best on the worst 10% (Table 4), metric: worst10, methods: [db-uor, df-uor],
       against: [dr-u, dr-g, epopt, mrpo]}
