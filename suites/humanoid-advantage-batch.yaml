# Humanoid's advantage rule, chosen on held-out data: one of the two arms (the other is
# suites/humanoid-advantage-minibatch.yaml). Declared, with the rule below, before the first trial.
# The learning check found robench's PPO 0.87 of SB3's on Humanoid at 10^6 with the core's
# `batch` rule (505 +- 20 against 579 +- 47, 3 seeds) and 0.97 with SB3's `minibatch` rule
# (560 +- 71), which three seeds do not settle. Here: the same settings as that check (about
# 2,000 env steps an update, minibatches of 64, 10 epochs), DR-G training on D, 10^6 env
# steps, six seeds a side. The rule is chosen on the held-out curve only (a validation set
# of 20 environments from D with a stream of its own, at every tenth of the budget), never
# on a test set. Decision rule, fixed now: the arm whose mean over the six seeds of the
# held-out return averaged over the curve's last three points (80%, 90%, 100% of the budget)
# is higher wins; a tie keeps `batch`, the core's rule. The decision is written into
# suites/paper.yaml for Humanoid's baselines (the methods whose own rule is `batch`); the UOR
# methods keep their own rule. Reported by benchmarks/humanoid_advantage.py.
name: humanoid-advantage-batch
tasks: [humanoid]
methods:
  dr-g: {episodes_per_round: 2}
seeds: 2..12:2
budget:
  env_steps: 1000000
ppo:
  defaults:
    steps_per_iteration: 2000    # the learning check's: two plans of two episodes at least
    num_envs: 2
    minibatch_size: 64
    n_epochs: 10
    advantage_norm: batch
evaluation:
  test_size: 20                # the test set is not looked at for the decision
  deterministic: true          # the learning check's protocol: the policy's mean action
  grid_cells: 0
  curve: {every: 0.1, size: 20}
