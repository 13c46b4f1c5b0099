"""Throughput of robench's PPO core against Stable-Baselines3 PPO and against the physics.

On one task (Hopper by default, ``--task`` for any other) with SB3's settings (2048 env steps
per iteration, minibatch 64, 10 epochs, one torch thread, no observation normalisation, SB3's
other defaults) it measures, in one run:

- **raw**: ``env.step`` of the plain unwrapped Gymnasium v5 env (random actions, resets
  included);
- **rollout**: robench's rollout core (batched policy inference and the task's batched stepper,
  params drawn from D);
- **physics**: the same episodes replayed through MuJoCo alone: each recorded episode's reset
  state is set with ``mj_resetData`` / ``mj_forward`` and its recorded actions are stepped with
  ``mj_step`` (frame skip included), on the same parametric models. This is the rate no
  Python harness can beat;
- **training**: robench's and SB3's PPO training, env steps per second.

It ends with ``ratio robench/sb3: X.XX  rollout/raw: Y.YY  train/physics: Z.ZZ
rollout/physics: W.WW``. Raw, rollout and physics alternate in short slices after a warm-up
(and training alternates robench, SB3, robench, SB3), so that a shared machine's load bursts
hit every side alike; compare the ratios, which are measured back to back.

Usage: ``python benchmarks/throughput.py [--task NAME] [--steps N] [--profile]``.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import robench

# isort: split

import gymnasium as gym
import numpy as np


def raw_steps_per_second(env, steps: int, max_steps: int, seed: int) -> float:
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(
        env.action_space.low, env.action_space.high, size=(steps, env.action_space.shape[0])
    )
    t0 = time.perf_counter()
    t = 0
    for i in range(steps):
        _, _, term, _, _ = env.step(actions[i])
        t += 1
        if term or t >= max_steps:
            env.reset()
            t = 0
    return steps / (time.perf_counter() - t0)


class Rollouts:
    """robench's rollout core on ``task``, and the replay of what it ran through mj_step."""

    def __init__(self, task, num_envs: int) -> None:
        from robench.ppo.config import PPOConfig
        from robench.ppo.policy import Policy

        self.task = task
        self.stepper = task.make_stepper(num_envs)
        space, act = self.stepper.observation_space, self.stepper.action_space
        config = PPOConfig(normalize_obs=False, num_envs=num_envs)
        self.policy = Policy.create(
            space.shape[0], act.shape[0], act.low, act.high, config, np.random.default_rng(0)
        )
        self.replay_env = task.make_unwrapped()
        self.calls = 0

    def rollout(self, steps: int) -> tuple[float, object, list[int]]:
        """steps/s of one rollout of at least ``steps`` steps, its batch and reset seeds."""
        from robench.ppo.rollout import collect

        self.calls += 1
        rng = np.random.default_rng(self.calls)
        n, task = self.stepper.n, self.task
        seed_rng = np.random.default_rng([self.calls, 1])
        replay_rng = np.random.default_rng([self.calls, 1])  # the same seed stream, to replay
        t0 = time.perf_counter()
        batch = collect(
            self.stepper,
            self.policy,
            lambda: task.space.to_dicts(task.dist.sample(rng, n)),
            task.max_episode_steps,
            rng=rng,
            reset_seeds=seed_rng,
            min_steps=steps,
        )
        rate = batch.n_samples / (time.perf_counter() - t0)
        # collect draws one reset seed per episode, in plan order
        seeds = [int(replay_rng.integers(0, 2**31 - 1)) for _ in batch.episodes]
        return rate, batch, seeds

    def physics(self, batch, seeds: list[int]) -> float:
        """steps/s of mj_step alone on the batch's episodes: same params, reset states and
        (clipped) actions; the resets' physics (mj_resetData, mj_forward) is timed too."""
        import mujoco

        env = self.replay_env
        low, high = self.policy.action_low, self.policy.action_high
        actions = np.clip(batch.actions, low, high)
        elapsed, steps = 0.0, 0
        for e, ep in enumerate(batch.episodes):
            env.reset(seed=int(seeds[e]), options={"params": ep.params})  # untimed: Python
            m, d = env.model, env.data
            qpos, qvel = d.qpos.copy(), d.qvel.copy()
            fs = env.frame_skip
            acts = actions[ep.start : ep.stop]
            t0 = time.perf_counter()
            mujoco.mj_resetData(m, d)
            d.qpos[:] = qpos
            d.qvel[:] = qvel
            mujoco.mj_forward(m, d)
            for a in acts:
                d.ctrl[:] = a
                mujoco.mj_step(m, d, nstep=fs)
            elapsed += time.perf_counter() - t0
            steps += len(acts)
        return steps / elapsed


def robench_train_steps_per_second(task_name: str, steps: int, num_envs: int) -> float:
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
    result = train(robench.make_task(task_name), make_method("dr-g"), config, steps, seed=0)
    return result.env_steps / (time.perf_counter() - t0)


def sb3_train_steps_per_second(gym_id: str, steps: int) -> float:
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    env = gym.make(gym_id)
    t0 = time.perf_counter()
    model = PPO("MlpPolicy", env, n_steps=2048, batch_size=64, n_epochs=10, seed=0, device="cpu")
    model.learn(total_timesteps=steps)
    return model.num_timesteps / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", default="hopper", help="a registered MuJoCo task")
    parser.add_argument("--steps", type=int, default=40960, help="training env steps per side")
    parser.add_argument("--num-envs", type=int, default=8, help="robench envs per process")
    parser.add_argument("--profile", action="store_true", help="cProfile robench's training")
    args = parser.parse_args()
    from robench import numeric

    print(f"numeric platform: {numeric.describe()}")
    task = robench.make_task(args.task)
    raw_env = gym.make(task.plain_gym_id).unwrapped
    rollouts = Rollouts(task, args.num_envs)
    slices, n = 10, max(min(args.steps, 20000) // 10, 500)
    raw_steps_per_second(raw_env, 1000, task.max_episode_steps, 0)  # warm-up
    rollouts.rollout(1000)
    raw_s = roll_s = phys_s = 0.0
    roll_n = phys_n = 0
    for i in range(slices):
        raw_s += n / raw_steps_per_second(raw_env, n, task.max_episode_steps, i + 1)
        rate, batch, seeds = rollouts.rollout(n)
        roll_s += batch.n_samples / rate
        roll_n += batch.n_samples
        phys_s += batch.n_samples / rollouts.physics(batch, seeds)
        phys_n += batch.n_samples
    raw, rollout, physics = slices * n / raw_s, roll_n / roll_s, phys_n / phys_s
    print(f"task: {task.name} ({task.plain_gym_id}), {args.num_envs} envs per rollout")
    print(f"raw env.step:               {raw:8.0f} steps/s")
    print(f"robench rollout:            {rollout:8.0f} steps/s")
    print(f"physics only (mj_step):     {physics:8.0f} steps/s")
    if args.profile:
        import cProfile
        import pstats

        cProfile.runctx(
            "robench_train_steps_per_second(args.task, args.steps, args.num_envs)",
            globals(),
            {"args": args},
            "/tmp/robench-train.prof",
        )
        pstats.Stats("/tmp/robench-train.prof").sort_stats("tottime").print_stats(15)
    half = args.steps // 2
    ours_s = sb3_s = 0.0
    for _ in range(2):
        ours_s += half / robench_train_steps_per_second(args.task, half, args.num_envs)
        sb3_s += half / sb3_train_steps_per_second(task.plain_gym_id, half)
    ours, sb3 = 2 * half / ours_s, 2 * half / sb3_s
    print(f"robench PPO training:       {ours:8.0f} env-steps/s")
    print(f"SB3 PPO training:           {sb3:8.0f} env-steps/s")
    print(
        f"ratio robench/sb3: {ours / sb3:.2f}  rollout/raw: {rollout / raw:.2f}  "
        f"train/physics: {ours / physics:.2f}  rollout/physics: {rollout / physics:.2f}"
    )


if __name__ == "__main__":
    main()
