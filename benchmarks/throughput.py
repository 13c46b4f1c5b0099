"""Throughput of robench's PPO core against Stable-Baselines3 PPO, measured in one run.

On Hopper-v5 with identical hyperparameters (2048 env steps per iteration, minibatch 64,
10 epochs, one torch thread, no observation normalisation, SB3's other defaults) it prints:

- raw ``env.step`` steps/s of the plain unwrapped Hopper-v5 (random actions, resets included);
- robench rollout steps/s (batched policy inference over parametric envs, params drawn from D);
- robench training and SB3 training env-steps/s;

and ends with ``ratio robench/sb3: X.XX  rollout/raw: Y.YY``.

Usage: ``python benchmarks/throughput.py [--steps N] [--profile]``. Timings on a shared machine
are noisy; compare the ratios, which are measured back to back.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import gymnasium as gym
import numpy as np


def raw_steps_per_second(steps: int, env=None) -> float:
    env = env if env is not None else gym.make("Hopper-v5").unwrapped
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(steps, env.action_space.shape[0]))
    t0 = time.perf_counter()
    t = 0
    for i in range(steps):
        _, _, term, _, _ = env.step(actions[i])
        t += 1
        if term or t >= 1000:
            env.reset()
            t = 0
    return steps / (time.perf_counter() - t0)


def rollout_steps_per_second(steps: int, num_envs: int, _cache: dict = {}) -> float:  # noqa: B006
    import robench
    from robench.ppo.config import PPOConfig
    from robench.ppo.policy import Policy
    from robench.ppo.rollout import collect

    task = robench.make_task("hopper")
    if num_envs not in _cache:  # envs and policy built once, outside the timing
        config = PPOConfig(normalize_obs=False, num_envs=num_envs)
        envs = [task.make_unwrapped() for _ in range(num_envs)]
        act = envs[0].action_space
        policy = Policy.create(
            11, act.shape[0], act.low, act.high, config, np.random.default_rng(0)
        )
        _cache[num_envs] = envs, policy
    envs, policy = _cache[num_envs]
    rng = np.random.default_rng(len(_cache))
    t0 = time.perf_counter()
    batch = collect(
        envs,
        policy,
        lambda: task.space.to_dicts(task.dist.sample(rng, num_envs)),
        task.max_episode_steps,
        rng=rng,
        reset_seeds=rng,
        min_steps=steps,
    )
    return batch.n_samples / (time.perf_counter() - t0)


def robench_train_steps_per_second(steps: int, num_envs: int) -> float:
    import robench
    from robench.method import make_method
    from robench.ppo.config import PPOConfig
    from robench.ppo.trainer import train

    config = PPOConfig(
        normalize_obs=False,
        steps_per_iteration=2048,
        minibatch_size=64,
        n_epochs=10,
        num_envs=num_envs,
    )
    t0 = time.perf_counter()
    result = train(robench.make_task("hopper"), make_method("dr-g"), config, steps, seed=0)
    return result.env_steps / (time.perf_counter() - t0)


def sb3_train_steps_per_second(steps: int) -> float:
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    env = gym.make("Hopper-v5")
    t0 = time.perf_counter()
    model = PPO("MlpPolicy", env, n_steps=2048, batch_size=64, n_epochs=10, seed=0, device="cpu")
    model.learn(total_timesteps=steps)
    return model.num_timesteps / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=40960, help="training env steps per side")
    parser.add_argument("--num-envs", type=int, default=8, help="robench envs per process")
    parser.add_argument("--profile", action="store_true", help="cProfile robench's training")
    args = parser.parse_args()

    # Raw and rollout alternate in short slices after a warm-up, and the ratio is of their
    # totals, so that the load bursts of a shared machine hit both sides alike.
    slices, n = 10, max(min(args.steps, 20000) // 10, 500)
    raw_env = gym.make("Hopper-v5").unwrapped
    raw_steps_per_second(1000, raw_env)
    rollout_steps_per_second(1000, args.num_envs)
    raw_s = roll_s = 0.0
    for _ in range(slices):
        raw_s += n / raw_steps_per_second(n, raw_env)
        roll_s += n / rollout_steps_per_second(n, args.num_envs)
    raw, rollout = slices * n / raw_s, slices * n / roll_s
    print(f"raw env.step (Hopper-v5):   {raw:8.0f} steps/s")
    print(f"robench rollout:            {rollout:8.0f} steps/s")
    if args.profile:
        import cProfile
        import pstats

        cProfile.runctx(
            "robench_train_steps_per_second(args.steps, args.num_envs)",
            globals(),
            {"args": args},
            "/tmp/robench-train.prof",
        )
        pstats.Stats("/tmp/robench-train.prof").sort_stats("tottime").print_stats(15)
    # Training alternates too: robench, SB3, robench, SB3, each for half the steps.
    half = args.steps // 2
    ours_s = sb3_s = 0.0
    for _ in range(2):
        ours_s += half / robench_train_steps_per_second(half, args.num_envs)
        sb3_s += half / sb3_train_steps_per_second(half)
    ours, sb3 = 2 * half / ours_s, 2 * half / sb3_s
    print(f"robench PPO training:       {ours:8.0f} env-steps/s")
    print(f"SB3 PPO training:           {sb3:8.0f} env-steps/s")
    print(f"ratio robench/sb3: {ours / sb3:.2f}  rollout/raw: {rollout / raw:.2f}")


if __name__ == "__main__":
    main()
