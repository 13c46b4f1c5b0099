# The paper's study (You et al., AAAI 2023, Section 5 and appendix Tables 4-6), sized for a
# cluster: 6 tasks x (4 baselines + 2 UOR methods x 3 k) x 6 seeds = 360 trials.
#   robench check suites/paper.yaml
#   robench run suites/paper.yaml --executor ray --address auto      (docs/cluster.md)
name: paper
tasks: [reacher, hopper, half-cheetah, humanoid, ant, walker2d]
methods:
  # Every method runs 100 episodes per iteration, as the paper's UOR methods (100 blocks) and
  # the EPOpt and MRPO papers do.
  dr-u: {episodes_per_round: 100}
  dr-g: {episodes_per_round: 100}
  epopt: {episodes_per_round: 100, epsilon: 0.1, warmup_iterations: 100}
  mrpo: {episodes_per_round: 100, worst_fraction: 0.1, kappa0: 1.0, kappa_growth: 1.005}
  db-uor: {k: [0, 1, 21], blocks: 100}
  df-uor: {k: [0, 1, 21], n1: 10, n2: 10, correlation: 0.9}
seeds: 2..12:2
budget:
  # The paper trains UOR for 1000 iterations of 100 episodes and the baselines for 5e4
  # episodes; robench gives every method the same budget of sampled env steps.
  env_steps: 10000000
ppo:
  defaults:
    steps_per_iteration: 0      # one plan (100 episodes) per iteration
    minibatch_size: 0           # full batch ("No Minibatch", Table 6)
    n_epochs: 10
evaluation:
  test_size: 100                # 100 test environments drawn from D (Section 5)
  episodes: 1
  seed: 0
  grid_cells: 10                # 10x10 heat maps
  grid_per_cell: 2
overrides:
  # Table 6: baselines use Adam with learning rate 5e-4; minibatches only on Humanoid (128)
  # and Walker 2d (256).
  - method: [dr-u, dr-g, epopt, mrpo]
    ppo: {actor_lr: 5.0e-4, critic_lr: 5.0e-4}
  - method: [dr-u, dr-g, epopt, mrpo]
    task: humanoid
    ppo: {n_minibatches: 128}
  - method: [dr-u, dr-g, epopt, mrpo]
    task: walker2d
    ppo: {n_minibatches: 256}
  # Table 5: UOR-RL's actor and critic learning rates per task; 256 blocks on Walker 2d.
  - {method: [db-uor, df-uor], task: reacher, ppo: {actor_lr: 5.0e-4, critic_lr: 6.0e-4}}
  - {method: [db-uor, df-uor], task: hopper, ppo: {actor_lr: 4.0e-4, critic_lr: 5.0e-4}}
  - {method: [db-uor, df-uor], task: half-cheetah, ppo: {actor_lr: 6.0e-4, critic_lr: 8.0e-4}}
  - {method: [db-uor, df-uor], task: humanoid, ppo: {actor_lr: 3.0e-4, critic_lr: 3.0e-4}}
  - {method: [db-uor, df-uor], task: ant, ppo: {actor_lr: 3.0e-4, critic_lr: 3.0e-4}}
  - {method: [db-uor, df-uor], task: walker2d, ppo: {actor_lr: 3.0e-4, critic_lr: 8.0e-4}}
  - {method: db-uor, task: walker2d, config: {blocks: 256}}
