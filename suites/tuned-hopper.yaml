# The tuned arm (benchmarks/tuned_arm.py, which declared it before its first trial):
# the reduced study's Hopper settings with each method's PPO values tuned by
# `robench tune` (10 trials x 1 seed, space actor_lr, critic_lr, ent_coef, the
# held-out curve's E_1), written by `python benchmarks/tuned_arm.py suite`.
name: tuned-hopper
tasks:
- hopper
methods:
  dr-u:
    episodes_per_round: 16
  dr-g:
    episodes_per_round: 16
  db-uor:
    k:
    - 1
    blocks: 16
  df-uor:
    k:
    - 1
    n1: 16
    n2: 1
    correlation: 0.99
seeds:
- 2
- 4
- 6
- 8
- 10
- 12
budget:
  env_steps: 1000000
ppo:
  defaults:
    steps_per_iteration: 0
evaluation:
  test_sets:
  - in-range
  - out-of-range
  test_size: 100
  deterministic: false
  grid_cells: 10
  grid_per_cell: 1
  curve:
    every: 0.1
    size: 20
overrides:
- task: hopper
  method: dr-u
  ppo:
    actor_lr: 0.00011535088052937139
    critic_lr: 0.000162412670968894
    ent_coef: 8.155517007264283e-08
- task: hopper
  method: dr-g
  ppo:
    actor_lr: 0.00011535088052937139
    critic_lr: 0.000162412670968894
    ent_coef: 8.155517007264283e-08
- task: hopper
  method: db-uor
  ppo:
    actor_lr: 0.00011535088052937139
    critic_lr: 0.000162412670968894
    ent_coef: 8.155517007264283e-08
- task: hopper
  method: df-uor
  ppo:
    actor_lr: 8.781151050871786e-05
    critic_lr: 0.0009979095746826764
    ent_coef: 0.0006495367106234533
report:
  claims:
  - name: DB-UOR is best on E_1 (Table 2), tuned
    quote: Among all algorithms, DB-UOR-RL performs the best, and it outperforms the four baselines in
      each environment.
    source: uor-rl.tex, the results paragraph on Table 2 (E_1); Hopper, every method tuned
    metric: E1
    methods:
    - db-uor
    against:
    - dr-u
    - dr-g
    comparator: strongest
    select: validation
    fixed: dr-g
    kind: better
    per_task: each
  - name: DF-UOR is better than the baselines on E_1 (Table 2), tuned
    quote: although the performance of DF-UOR-RL is not as good as that of DB-UOR-RL, it is better than
      those of the baselines.
    source: uor-rl.tex, the results paragraph on Table 2 (E_1); Hopper, every method tuned
    metric: E1
    methods:
    - df-uor
    against:
    - dr-u
    - dr-g
    comparator: strongest
    select: validation
    fixed: dr-g
    kind: better
    per_task: count
