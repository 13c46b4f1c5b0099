"""Training env steps per second of one task through Gymnasium's own ``step`` and through the
task's batched stepper, measured back to back.

Both sides train the same DR-G run (the same seed, settings and budget, so the same
episodes: the batched stepper is bit-identical to Gymnasium's, ``tests/test_stepping.py``),
alternating ``gym``, ``batched``, ``gym``, … so that a shared machine's load hits both alike.
It ends with ``batched/gym: X.XX``, the ratio of the medians.

    python benchmarks/stepping_rate.py --task ant --steps 30000 --repeats 3
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import robench  # noqa: F401  first: it pins the numeric kernels before numpy loads

# isort: split

import numpy as np


def rate(task: str, stepping: str, steps: int, seed: int = 3) -> float:
    """Env steps per wall second of one short DR-G training run."""
    from robench.api import make_task
    from robench.method import make_method
    from robench.ppo.config import PPOConfig
    from robench.ppo.trainer import train
    from robench.trial import single_threaded

    config = PPOConfig(stepping=stepping)
    with single_threaded():
        t0 = time.perf_counter()
        result = train(make_task(task), make_method("dr-g"), config, steps, seed=seed)
        return result.env_steps / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", default="ant")
    parser.add_argument("--steps", type=int, default=30_000, help="env steps a run")
    parser.add_argument("--repeats", type=int, default=3, help="runs a side")
    args = parser.parse_args(argv)
    from robench.api import make_task

    task = make_task(args.task)
    print(f"# {task.id}: DR-G training, {args.steps:,} env steps a run, PPO defaults, one thread")
    rates: dict[str, list[float]] = {"gym": [], "batched": []}
    for i in range(args.repeats):
        for stepping in rates:
            r = rate(args.task, stepping, args.steps)
            rates[stepping].append(r)
            print(f"{stepping:8s} run {i + 1}: {r:,.0f} env steps/s", flush=True)
    med = {k: float(np.median(v)) for k, v in rates.items()}
    print(f"median: gym {med['gym']:,.0f}, batched {med['batched']:,.0f} env steps/s")
    print(f"batched/gym: {med['batched'] / med['gym']:.2f}")


if __name__ == "__main__":
    main()
