"""The shared PPO core: policy, episode rollouts over many envs, weighted update, training loop."""
