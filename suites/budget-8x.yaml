# Does the verdict survive the budget? The reduced study (suites/reduced.yaml, store
# results/reference/reduced-2) at eight times its budget, pre-registered: this file, with its
# claims, was committed before the first trial ran. Half Cheetah and Hopper, 8 x 10^6 env steps
# per trial, the paper's seeds 2, 4, 6, 8, 10, 12. Everything else is the reduced study's: 16
# episodes per iteration (DR's rounds of 16, DB-UOR's 4 x 4 blocks, DF-UOR's 16 clusters of
# 1), the PPO defaults, both test sets of 100 environments, actions sampled.
# - Comparators, fixed in advance: DR-G (the paper's named comparator, Table 3) and DR-U (the
#   strongest baseline the reduced study's rule picked on its held-out curves). EPOpt and MRPO
#   are not rerun: they trailed DR-U on the held-out curves at 10^6.
# - DB-UOR and DF-UOR at k = 1 (Table 2, E_1) and k = 21 (Table 4, worst 10%).
# - Held-out curve at every 1/16 of the budget (5 x 10^5 env steps), 20 episodes a point, so
#   that its second point is the reduced study's budget of 10^6: the budget effect within the
#   same trials.
# (2 tasks) x (2 baselines + 2 UOR methods x 2 ks) x 6 seeds = 72 trials. The budget arm
# (suites/reduced-budget.yaml, 10 trials) recorded no numeric platform, so its trials are not
# pooled here: all 72 run on one core version and one numeric platform
# (docs/reproducibility.md). Store: results/reference/budget-8x, policies kept.
name: budget-8x
tasks: [half-cheetah, hopper]
methods:
  dr-u: {episodes_per_round: 16}
  dr-g: {episodes_per_round: 16}
  db-uor: {k: [1, 21], blocks: 16}
  df-uor: {k: [1, 21], n1: 16, n2: 1, correlation: 0.99}
seeds: [2, 4, 6, 8, 10, 12]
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
report:
  # The claims, in the paper's words, as the reduced study declares them: each UOR method on
  # its own, on both test sets (the paper's is in-range), across the two tasks (IQM of
  # normalised scores, 95% stratified-bootstrap CIs that resample the normalising DR-G runs
  # too) and per task, with Holm's correction over this whole family. The strongest baseline
  # is picked on the held-out curves among the two comparators, with the verdict against DR-G
  # beside it. "Most" environments: more than half of the tasks (here: both). A margin of 0.1
  # is a tenth of DR-G's gain over the random policy. Declared before the first trial.
  claims:
    - name: DB-UOR is best on E_1 (Table 2)
      quote: >-
        Among all algorithms, DB-UOR-RL performs the best, and it outperforms the four
        baselines in each environment.
      source: uor-rl.tex, the results paragraph on Table 2 (E_1)
      metric: E1
      methods: [db-uor]
      against: [dr-u, dr-g]
      comparator: strongest
      select: validation
      fixed: dr-g
      kind: better
      per_task: each
    - name: DB-UOR is better than DF-UOR on E_1 (Table 2)
      quote: >-
        Among all algorithms, DB-UOR-RL performs the best
      source: uor-rl.tex, the results paragraph on Table 2 (E_1); DF-UOR-RL is one of the
        algorithms ("the performance of DF-UOR-RL is not as good as that of DB-UOR-RL")
      metric: E1
      methods: [db-uor]
      against: [df-uor]
      comparator: df-uor
      kind: better
      per_task: each
    - name: DF-UOR is better than the baselines on E_1 (Table 2)
      quote: >-
        although the performance of DF-UOR-RL is not as good as that of DB-UOR-RL, it is
        better than those of the baselines.
      source: uor-rl.tex, the results paragraph on Table 2 (E_1)
      metric: E1
      methods: [df-uor]
      against: [dr-u, dr-g]
      comparator: strongest
      select: validation
      fixed: dr-g
      kind: better
      per_task: count
    - name: UOR is no worse than the best baseline on the worst 10% (Table 4)
      quote: >-
        both DB-UOR-RL and DF-UOR-RL perform no worse than the best baselines in most
        environments
      source: uor-rl.tex, the results paragraph on Table 4 (worst 10%)
      metric: worst10
      methods: [db-uor, df-uor]
      against: [dr-u, dr-g]
      comparator: strongest
      select: validation
      fixed: dr-g
      kind: not worse
      margin: 0.1
      per_task: most
    # Our own claim, declared with the rest: the budget effect. For each UOR method, metric
    # and comparator (each of against, no pick), the change of the normalised difference
    # (method minus comparator, IQM across the two tasks) from 10^6 to 8 x 10^6 env steps,
    # with its 95% interval: within the same trials on the held-out curve (its 1/8 point
    # against its end, a paired bootstrap), and on each test set against the reduced study's
    # 10^6 trials of the same tasks, methods, ks and seeds (results/reference/reduced-2, each
    # budget normalised by its own DR-G). The hypothesis is the one a reader of the reduced
    # study's "contradicted" would raise: UOR's shortfall is the budget's, so its gap rises
    # with the budget. Supported: the change's interval lies above 0; contradicted: below.
    # The verdict of a Table 2 or 4 claim changes with the budget when its verdict here
    # differs from the reduced study's.
    - name: UOR's gap to the baselines on E_1 rises with the budget
      quote: >-
        Among all algorithms, DB-UOR-RL performs the best, and it outperforms the four
        baselines in each environment.
      source: uor-rl.tex, Table 2 (E_1), at 10^6 and at 8 x 10^6 env steps
      metric: E1
      methods: [db-uor, df-uor]
      against: [dr-u, dr-g]
      kind: budget effect
      early: 0.125
      early_suite: reduced-2
    - name: UOR's gap to the baselines on the worst 10% rises with the budget
      quote: >-
        both DB-UOR-RL and DF-UOR-RL perform no worse than the best baselines in most
        environments
      source: uor-rl.tex, Table 4 (worst 10%), at 10^6 and at 8 x 10^6 env steps
      metric: worst10
      methods: [db-uor, df-uor]
      against: [dr-u, dr-g]
      kind: budget effect
      early: 0.125
      early_suite: reduced-2
