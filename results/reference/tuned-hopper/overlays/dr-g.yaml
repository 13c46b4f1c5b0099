# Tuned by `robench tune` (study tuned-hopper-dr-g, 10 trials):
# best E1 on the validation set = 1760.
# Pull it into a suite with include: [overlays/dr-g.yaml]
overrides:
- method: dr-g
  task: hopper
  config: {}
  ppo:
    actor_lr: 0.00011535088052937139
    critic_lr: 0.000162412670968894
    ent_coef: 8.155517007264283e-08
