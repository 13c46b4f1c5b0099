"""Where a rollout's time goes, per env step: the physics against everything robench adds.

It runs robench's rollout core (``robench.ppo.rollout.collect``) on a task's stepper with an
untrained policy, as ``benchmarks/throughput.py`` does, and times each part by wrapping the
callables the rollout calls (each wrapper's own cost, measured on an empty call, is taken
off):

- **physics**: ``mj_step`` (or the ``mujoco.batch`` call that runs it for every slot);
- **controls and copies**: the stepper's work around the physics (setting ``ctrl``, copying
  ``qpos``/``qvel``/… into batch arrays);
- **obs, reward, termination**: the robot's kernel (``Kernel.compute`` and ``position``);
- **resets**: the stepper's ``reset`` (Gymnasium's ``reset``: parameters, ``mj_setConst``,
  ``mj_resetData``, reset noise, ``mj_forward``, the first observation);
- **policy forward**: the actor's mean for every active slot, once per step;
- **values**: the critic over the whole batch, once per rollout;
- **rollout loop**: what remains of ``collect`` (normalisation, noise, clipping, episode
  bookkeeping, recording, the final reordering).

Each figure is µs per env step, beside ``mj_step``'s, and the physics alone replayed on one
model (the rate ``throughput.py`` calls physics) is printed for comparison.

Usage: ``python benchmarks/rollout_profile.py [--task hopper] [--num-envs 8] [--steps N]
[--physics batch|loop]``; ``--markdown`` prints one table row.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import robench

# isort: split

import numpy as np

PARTS = (
    ("physics", "physics (mj_step)"),
    ("stepper", "controls and copies"),
    ("kernel", "obs, reward, termination"),
    ("reset", "resets"),
    ("forward", "policy forward"),
    ("values", "values (once per rollout)"),
    ("loop", "rollout loop"),
)


class Timer:
    """Exclusive time spent in wrapped callables, by part: time spent in a wrapped callable
    that another wrapped callable calls counts for the inner one only (as a profiler's
    ``tottime`` does), so the kernel's work inside a reset counts as the kernel's."""

    def __init__(self) -> None:
        self.seconds = dict.fromkeys((name for name, _ in PARTS), 0.0)
        self.calls = dict.fromkeys(self.seconds, 0)
        self._inner: list[float] = []  # time of wrapped calls inside each open call

    def wrap(self, part: str, fn):
        clock = time.perf_counter
        seconds, calls, inner = self.seconds, self.calls, self._inner

        def timed(*args, **kwargs):
            inner.append(0.0)
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = clock() - t0
                seconds[part] += elapsed - inner.pop()
                calls[part] += 1
                if inner:
                    inner[-1] += elapsed

        return timed


def wrapper_cost(repeats: int = 20000) -> float:
    """Seconds one wrapped call adds over a bare call (the wrapper's own time)."""
    timer = Timer()

    def nothing(*args):
        return None

    wrapped = timer.wrap("loop", nothing)
    t0 = time.perf_counter()
    for _ in range(repeats):
        nothing(1)
    bare = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(repeats):
        wrapped(1)
    return max((time.perf_counter() - t0 - bare) / repeats, 0.0)


def instrument(stepper, timer: Timer) -> None:
    """Wrap the stepper's physics, kernel, step and reset with ``timer``."""
    kernel = stepper.kernel
    kernel.compute = timer.wrap("kernel", kernel.compute)
    kernel.position = timer.wrap("kernel", kernel.position)
    batch = getattr(stepper, "_batch", None)
    if batch is not None:
        batch.batch.step = timer.wrap("physics", batch.batch.step)
    else:
        stepper._mj_step = timer.wrap("physics", stepper._mj_step)
        stepper._post_constraint = timer.wrap("physics", stepper._post_constraint)
    stepper.step = timer.wrap("stepper", stepper.step)
    stepper.reset = timer.wrap("reset", stepper.reset)


def profile(task_name: str, num_envs: int, steps: int, physics: str | None) -> dict:
    from robench.ppo.config import PPOConfig
    from robench.ppo.policy import Policy
    from robench.ppo.rollout import collect

    task = robench.make_task(task_name)
    stepper = (
        task.make_stepper(num_envs) if physics is None else _stepper_with(task, num_envs, physics)
    )
    space, act = stepper.observation_space, stepper.action_space
    config = PPOConfig(num_envs=num_envs)
    policy = Policy.create(
        space.shape[0], act.shape[0], act.low, act.high, config, np.random.default_rng(0)
    )
    policy.obs_rms.update(np.random.default_rng(1).standard_normal((64, space.shape[0])))

    def run(timer: Timer | None, calls: int):
        rng = np.random.default_rng(calls)
        return collect(
            stepper,
            policy,
            lambda: task.space.to_dicts(task.dist.sample(rng, num_envs)),
            task.max_episode_steps,
            rng=rng,
            reset_seeds=np.random.default_rng([calls, 1]),
            min_steps=steps,
        )

    run(None, 0)  # warm-up
    timer = Timer()
    instrument(stepper, timer)
    net = policy.net
    frozen_mean = getattr(net, "frozen_mean", None)  # collect takes the actor once per rollout
    if frozen_mean is not None:  # (the core once called net.mean at every step)

        def timed_actor():
            return timer.wrap("forward", frozen_mean())

        net.frozen_mean = timed_actor
    net.mean = timer.wrap("forward", net.mean)
    net.value = timer.wrap("values", net.value)
    t0 = time.perf_counter()
    batch = run(timer, 1)
    total = time.perf_counter() - t0
    cost = wrapper_cost()
    sec = dict(timer.seconds)
    sec["loop"] = total - sum(sec.values())
    # each wrapper's own time lands in its caller; most calls come from the rollout loop
    sec["loop"] -= cost * sum(timer.calls.values())
    n = batch.n_samples
    replay = replay_physics(task, batch, policy)
    return {
        "task": task.name,
        "num_envs": num_envs,
        "physics": getattr(stepper, "physics", "loop"),
        "env_steps": n,
        "episodes": len(batch.episodes),
        "us_per_step": {k: 1e6 * v / n for k, v in sec.items()},
        "total_us_per_step": 1e6 * total / n,
        "replay_us_per_step": 1e6 / replay,
    }


def _stepper_with(task, n: int, physics: str):
    from robench.tasks.mujoco_batch import KERNELS, MujocoStepper

    return MujocoStepper([task.make_unwrapped() for _ in range(n)], KERNELS[task.kernel], physics)


def replay_physics(task, batch, policy) -> float:
    """Env steps/s of ``mj_step`` alone on the batch's episodes, on one model (as
    ``benchmarks/throughput.py`` measures the physics)."""
    import mujoco

    env = task.make_unwrapped()
    actions = np.clip(batch.actions, policy.action_low, policy.action_high)
    elapsed = 0.0
    for e, ep in enumerate(batch.episodes):
        env.reset(seed=e, options={"params": ep.params})
        m, d = env.model, env.data
        acts = actions[ep.start : ep.stop]
        fs = env.frame_skip
        t0 = time.perf_counter()
        for a in acts:
            d.ctrl[:] = a
            mujoco.mj_step(m, d, nstep=fs)
        elapsed += time.perf_counter() - t0
    return batch.n_samples / elapsed


def render(result: dict) -> str:
    us = result["us_per_step"]
    phys = us["physics"]
    lines = [
        f"task: {result['task']}, {result['num_envs']} envs, physics {result['physics']}, "
        f"{result['env_steps']} env steps in {result['episodes']} episodes",
        f"{'part':<28}{'µs/step':>9}{'× mj_step':>11}",
    ]
    for key, label in PARTS:
        lines.append(f"{label:<28}{us[key]:9.2f}{us[key] / phys:11.3f}")
    beyond = result["total_us_per_step"] - phys
    lines.append(f"{'total':<28}{result['total_us_per_step']:9.2f}")
    lines.append(
        f"beyond the physics: {beyond:.2f} µs/step ({beyond / phys:.1%} of mj_step); "
        f"rollout/physics {phys / result['total_us_per_step']:.2f}; "
        f"mj_step replayed on one model: {result['replay_us_per_step']:.2f} µs/step"
    )
    return "\n".join(lines)


def markdown_row(result: dict) -> str:
    us = result["us_per_step"]
    cells = [f"{us[k]:.1f}" for k, _ in PARTS]
    return (
        f"| {result['task']} | {result['physics']} | "
        + " | ".join(cells)
        + (
            f" | {result['total_us_per_step']:.1f} | "
            f"{us['physics'] / result['total_us_per_step']:.2f} |"
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", default="hopper")
    parser.add_argument("--num-envs", type=int, default=8)
    parser.add_argument("--steps", type=int, default=20000, help="env steps per rollout")
    parser.add_argument("--physics", choices=("batch", "loop"), default=None)
    parser.add_argument("--markdown", action="store_true", help="print one table row")
    args = parser.parse_args()
    result = profile(args.task, args.num_envs, args.steps, args.physics)
    print(markdown_row(result) if args.markdown else render(result))


if __name__ == "__main__":
    main()
