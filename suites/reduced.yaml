# The reduced reproduction, second edition (issues 26 and 35): what one two-core machine runs
# over a few sittings, at a size where the policies learn. Hopper, Half Cheetah, Walker 2d and
# Reacher; all six methods; DB-UOR and DF-UOR at k = 0, 1, 21 (and 5 on Half Cheetah, for the
# paper's Figures 5-6); the paper's six seeds 2, 4, 6, 8, 10, 12:
# (4 tasks x (4 + 2 x 3) + 2 x 1) x 6 seeds = 252 trials. Its store is
# results/reference/reduced-2; the first 120 trials (seeds 2, 4, 6 without k = 5) ran for
# issue 26 and keep their ids. Every trial runs on the locked environment
# (requirements/lock.txt: MuJoCo 4.0.1, numpy 2.4.6, Gymnasium 1.4.0; docs/reproducibility.md).
# The first edition (three tasks, no held-out curves, UOR under the batch advantage rule) is
# suites/reduced-first.yaml; its store results/reference/reduced stays as a record.
#
# - Every method plans the same number of episodes per iteration on a task (16 on Hopper, Half
#   Cheetah and Walker 2d: DB-UOR's 4 x 4 blocks, DF-UOR's 16 clusters of 1; 100 on Reacher:
#   the paper's 10 x 10 blocks and 100 clusters). A weighted method's effective round is its
#   weights' effective sample size, which is smaller: at k = 21 a round of 16 carries about
#   two episodes (suites/reduced-round.yaml asks what the paper's round of 100 changes).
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
seeds: [2, 4, 6, 8, 10, 12]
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
  - {task: half-cheetah, method: [db-uor, df-uor], k: [0, 1, 5, 21]}
  - {task: reacher, budget: {iterations: 1000}}
  - {task: reacher, method: dr-u, config: {episodes_per_round: 100}}
  - {task: reacher, method: dr-g, config: {episodes_per_round: 100}}
  - {task: reacher, method: epopt, config: {episodes_per_round: 100}}
  - {task: reacher, method: mrpo, config: {episodes_per_round: 100}}
  - {task: reacher, method: db-uor, config: {blocks: 100}}
  - {task: reacher, method: df-uor, config: {n1: 100}}
report:
  # The paper's claims as the paper states them (issue 35), declared before any trial of seeds
  # 8, 10 and 12 ran. Each UOR method is assessed on its own, on both test sets (the paper's
  # is in-range), across tasks (IQM of normalised scores, 95% stratified-bootstrap CIs that
  # resample the normalising DR-G runs too) and per task; a Holm-adjusted verdict stands
  # beside each unadjusted one over the whole family. "Most" environments: more than half of
  # the tasks. The strongest baseline is picked on the held-out curves (never on a test set a
  # claim is judged on), with the verdict against DR-G, fixed in advance, beside it. A
  # margin of 0.1 is a tenth of DR-G's gain over the random policy.
  claims:
    - name: DB-UOR is best on E_1 (Table 2)
      quote: >-
        Among all algorithms, DB-UOR-RL performs the best, and it outperforms the four
        baselines in each environment.
      source: uor-rl.tex, the results paragraph on Table 2 (E_1)
      metric: E1
      methods: [db-uor]
      against: [dr-u, dr-g, epopt, mrpo]
      comparator: strongest
      select: validation
      fixed: dr-g
      kind: better
      per_task: each
    - name: DF-UOR is better than the baselines on E_1 (Table 2)
      quote: >-
        although the performance of DF-UOR-RL is not as good as that of DB-UOR-RL, it is
        better than those of the baselines.
      source: uor-rl.tex, the results paragraph on Table 2 (E_1)
      metric: E1
      methods: [df-uor]
      against: [dr-u, dr-g, epopt, mrpo]
      comparator: strongest
      select: validation
      fixed: dr-g
      kind: better
      per_task: count
    - name: UOR is close to or better than DR-G on E_0 (Table 3)
      quote: >-
        the performance of DB-UOR-RL and DF-UOR-RL is close to or better than that of DR-G
        in most environments.
      source: uor-rl.tex, the results paragraph on Table 3 (average return)
      metric: E0
      methods: [db-uor, df-uor]
      against: [dr-g]
      comparator: dr-g
      kind: not worse
      margin: 0.1
      per_task: most
    - name: UOR is no worse than the best baseline on the worst 10% (Table 4)
      quote: >-
        both DB-UOR-RL and DF-UOR-RL perform no worse than the best baselines in most
        environments
      source: uor-rl.tex, the results paragraph on Table 4 (worst 10%); the abstract says
        "comparable to the state-of-the-art baselines under the average-case and worst-case
        performance metrics"
      metric: worst10
      methods: [db-uor, df-uor]
      against: [dr-u, dr-g, epopt, mrpo]
      comparator: strongest
      select: validation
      fixed: dr-g
      kind: not worse
      margin: 0.1
      per_task: most
    - name: a larger k attends to the poorer trajectories (Figures 5 and 6)
      quote: >-
        every curve in these two figures shows a decreasing trend as the group index
        increases. Such observation indicates that, as k increases, both DB-UOR-RL and
        DF-UOR-RL pay more attention to the trajectories that perform poorer
      source: uor-rl.tex, the paragraph on Figures 5 and 6 (Half Cheetah, k in {0, 1, 5, 21})
      kind: k effect
      methods: [db-uor, df-uor]
      task: half-cheetah
      ks: [0, 1, 5, 21]
      groups: 10
      test_sets: [in-range]
