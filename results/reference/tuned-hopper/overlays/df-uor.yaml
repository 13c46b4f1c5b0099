# Tuned by `robench tune` (study tuned-hopper-df-uor, 10 trials):
# best E1 on the validation set = 2367.
# Pull it into a suite with include: [overlays/df-uor.yaml]
overrides:
- method: df-uor
  task: hopper
  config: {}
  ppo:
    actor_lr: 8.781151050871786e-05
    critic_lr: 0.0009979095746826764
    ent_coef: 0.0006495367106234533
