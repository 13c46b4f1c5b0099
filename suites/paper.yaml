# The paper's study (You et al., AAAI 2023, Section 5 and appendix Tables 4-6), sized for a
# cluster: 6 tasks x (4 baselines + 2 UOR methods x 3 k) x 6 seeds = 360 trials.
#   robench check suites/paper.yaml        (the iteration table and what each method will do)
#   robench run suites/paper.yaml --executor ray --address auto      (docs/cluster.md)
# Every method plans the same episodes per iteration on each task, as in the paper: 100 (the
# UOR methods' 100 blocks / clusters, the EPOpt and MRPO papers' N = 100), 256 on Walker 2d
# (Table 5's 256 blocks, so every method's iteration there is 256 episodes). The budget is the
# same number of sampled env steps for every method; suites/paper-faithful.yaml states the
# paper's own, unequal budgets instead.
name: paper
tasks: [reacher, hopper, half-cheetah, humanoid, ant, walker2d]
methods:
  dr-u: {episodes_per_round: 100}
  dr-g: {episodes_per_round: 100}
  # EPOpt: epsilon = 1 for the first 30% of the budget (EPOpt paper's warm start), then 0.1.
  epopt: {episodes_per_round: 100, epsilon: 0.1, warmup_fraction: 0.3}
  # MRPO: kappa in normalised-return units, 1 -> 12.1 over the run (methods/mrpo.py).
  mrpo: {episodes_per_round: 100, worst_fraction: 0.1, kappa0: 1.0, kappa_final: 12.1}
  db-uor: {k: [0, 1, 21], blocks: 100, jitter: true}
  # Table 5: 100 clusters for UOR-RL-DF too; one episode each keeps the paper's 100 episodes
  # per iteration (and a cluster of one episode is trivially a near-constant environment).
  df-uor: {k: [0, 1, 21], n1: 100, n2: 1, correlation: 0.99}
seeds: 2..12:2
budget:
  env_steps: 10000000          # 100 iterations of 100 full-length episodes (1000 steps)
ppo:
  defaults:
    steps_per_iteration: 0      # one plan (100 episodes) per iteration
    minibatch_size: 0           # full batch ("No Minibatch", Table 6)
    n_epochs: 10
evaluation:
  test_size: 100                # 100 test environments drawn from D (Section 5)
  episodes: 1
  seed: 0
  deterministic: false          # the authors' test script samples actions
  grid_cells: 10                # 10x10 heat maps
  grid_per_cell: 2
overrides:
  # Table 6: baselines use Adam with learning rate 5e-4; minibatches only on Humanoid (128)
  # and Walker 2d (256).
  - method: [dr-u, dr-g, epopt, mrpo]
    ppo: {actor_lr: 5.0e-4, critic_lr: 5.0e-4}
  # Advantages standardised over the whole batch (the core's rule), chosen on held-out data
  # against SB3's per-minibatch rule: DR-G on Humanoid at 10^6, six seeds a side, the declared
  # held-out-curve rule (suites/humanoid-advantage-*.yaml; batch 500 +- 31, minibatch
  # 472 +- 34, Welch p = 0.17: benchmarks/results/humanoid-advantage-2026-12-22.txt).
  - method: [dr-u, dr-g, epopt, mrpo]
    task: humanoid
    ppo: {n_minibatches: 128, advantage_norm: batch}
  - method: [dr-u, dr-g, epopt, mrpo]
    task: walker2d
    ppo: {n_minibatches: 256}
  # Table 5: UOR-RL's actor and critic learning rates per task.
  - {method: [db-uor, df-uor], task: reacher, ppo: {actor_lr: 5.0e-4, critic_lr: 6.0e-4}}
  - {method: [db-uor, df-uor], task: hopper, ppo: {actor_lr: 4.0e-4, critic_lr: 5.0e-4}}
  - {method: [db-uor, df-uor], task: half-cheetah, ppo: {actor_lr: 6.0e-4, critic_lr: 8.0e-4}}
  - {method: [db-uor, df-uor], task: humanoid, ppo: {actor_lr: 3.0e-4, critic_lr: 3.0e-4}}
  - {method: [db-uor, df-uor], task: ant, ppo: {actor_lr: 3.0e-4, critic_lr: 3.0e-4}}
  - {method: [db-uor, df-uor], task: walker2d, ppo: {actor_lr: 3.0e-4, critic_lr: 8.0e-4}}
  # Walker 2d: Table 5's 256 blocks, and 256 episodes per iteration for every method there;
  # the budget grows with the iteration so that every method still gets 100 updates.
  - {method: db-uor, task: walker2d, config: {blocks: 256}}
  - {method: df-uor, task: walker2d, config: {n1: 256}}
  - {method: [dr-u, dr-g, epopt, mrpo], task: walker2d, config: {episodes_per_round: 256}}
  - {task: walker2d, budget: {env_steps: 25600000}}
