"""Learning parity: robench's PPO core beside Stable-Baselines3 PPO + VecNormalize.

Plain Hopper-v5 and HalfCheetah-v5 (Walker2d-v5 and Reacher-v5 with ``--tasks``; no parameters),
200k env steps, seeds 2, 4, 6, the same
settings on both sides: about 2048 env steps per iteration (robench takes complete episodes:
two 1000-step episodes on Half Cheetah, 2000+ steps on Hopper), minibatch 64, 10 epochs,
64-64 tanh networks, observation and reward normalisation, γ 0.99, λ 0.95, clip 0.2, lr 3e-4.
Both sides are scored the same way: the mean return of 10 deterministic episodes on the plain
env, from the same 10 reset seeds.

The runs go to a pool of ``--workers`` processes in alternation (robench, SB3, robench, …),
so both sides meet the same machine load. It prints every run, mean ± std per side and task,
and ends with ``learning robench/sb3: hopper X.XX half-cheetah Y.YY``.

    python benchmarks/learning.py --out benchmarks/results/learning-DATE.txt
    python benchmarks/learning.py --sides robench --tasks half-cheetah \\
        --set lr_schedule=linear --set recompute_advantages=true       # try a robench option
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from datetime import datetime, timezone
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np

GYM_IDS = {
    "hopper": "Hopper-v5",
    "half-cheetah": "HalfCheetah-v5",
    "walker2d": "Walker2d-v5",
    "reacher": "Reacher-v5",
}
DEFAULT_TASKS = ["hopper", "half-cheetah"]  # Reacher on request: the reduced study's anchor
STEPS_PER_ITERATION = 2048


def evaluate(task: str, act, seed: int, episodes: int = 10) -> float:
    """Mean return of ``episodes`` deterministic episodes on the plain env."""
    import gymnasium as gym

    env = gym.make(GYM_IDS[task])
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=10_000 + 100 * seed + i)
        done, total = False, 0.0
        while not done:
            obs, r, term, trunc, _ = env.step(act(obs))
            total += float(r)
            done = term or trunc
        returns.append(total)
    env.close()
    return float(np.mean(returns))


def run_robench(task: str, seed: int, steps: int, overrides: dict) -> dict:
    import robench
    from robench.method import Method
    from robench.ppo.config import PPOConfig
    from robench.ppo.trainer import train
    from robench.trial import single_threaded

    class Plain(Method):
        """Two episodes per plan on the plain v5 env (no parameters): what SB3 trains on."""

        def plan(self, rng, iteration):
            return [{}, {}]

    settings = {
        "steps_per_iteration": 2000,  # complete episodes: 2 × 1000 on Half Cheetah
        "num_envs": 2,
        "minibatch_size": 64,
        "n_epochs": 10,
        **overrides,
    }
    t0 = time.perf_counter()
    with single_threaded():
        res = train(robench.make_task(task), Plain(), PPOConfig(**settings), steps, seed)
        score = evaluate(task, res.policy.act, seed)
    curve = res.curve[["env_steps", "mean_return"]].to_dict(orient="list")
    return {
        "side": "robench",
        "task": task,
        "seed": seed,
        "return": score,
        "seconds": time.perf_counter() - t0,
        "settings": settings,
        "curve": curve,
    }


def run_sb3(task: str, seed: int, steps: int) -> dict:
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    env = VecNormalize(DummyVecEnv([lambda: gym.make(GYM_IDS[task])]), gamma=0.99)
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=STEPS_PER_ITERATION,
        batch_size=64,
        n_epochs=10,
        seed=seed,
        device="cpu",
    )
    model.learn(steps)
    env.training = False

    def act(obs):
        return model.predict(env.normalize_obs(obs[None]), deterministic=True)[0][0]

    score = evaluate(task, act, seed)
    return {
        "side": "sb3",
        "task": task,
        "seed": seed,
        "return": score,
        "seconds": time.perf_counter() - t0,
    }


def _job(args: tuple) -> dict:
    side, task, seed, steps, overrides = args
    if side == "robench":
        return run_robench(task, seed, steps, overrides)
    return run_sb3(task, seed, steps)


def _value(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=DEFAULT_TASKS, choices=list(GYM_IDS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[2, 4, 6])
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--sides", nargs="+", default=["robench", "sb3"])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="A robench PPO setting (JSON value), e.g. lr_schedule=linear.",
    )
    parser.add_argument("--out", type=Path, help="Also write the report and a JSON here.")
    args = parser.parse_args()
    overrides = {k: _value(v) for k, v in (s.split("=", 1) for s in args.set)}
    jobs = [
        (side, task, seed, args.steps, overrides)
        for task in args.tasks
        for seed in args.seeds
        for side in args.sides
    ]
    lines = [
        f"# learning parity, {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, "
        f"{platform.node()} ({os.cpu_count()} cores, {platform.processor() or platform.machine()})",
        f"# {args.steps:,} env steps, seeds {args.seeds}, robench overrides {overrides or 'none'}",
    ]
    print("\n".join(lines), flush=True)
    results = []
    with ProcessPoolExecutor(args.workers) as pool:
        for r in pool.map(_job, jobs):
            results.append(r)
            line = f"{r['side']:8s} {r['task']:13s} seed {r['seed']:2d}: {r['return']:8.1f}"
            line += f"  ({r['seconds']:.0f} s)"
            print(line, flush=True)
            lines.append(line)
    means = {}
    for task in args.tasks:
        for side in args.sides:
            scores = [r["return"] for r in results if r["task"] == task and r["side"] == side]
            means[task, side] = float(np.mean(scores))
            line = f"{task:13s} {side:8s} {np.mean(scores):8.1f} ± {np.std(scores):6.1f}"
            print(line)
            lines.append(line)
    if set(args.sides) >= {"robench", "sb3"}:
        ratios = "  ".join(
            f"{task} {means[task, 'robench'] / means[task, 'sb3']:.2f}" for task in args.tasks
        )
        lines.append(f"learning robench/sb3: {ratios}")
        print(lines[-1])
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("\n".join(lines) + "\n")
        args.out.with_suffix(".json").write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
