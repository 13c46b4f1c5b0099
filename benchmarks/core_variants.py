"""What each part of the fast core buys: robench's training rate with Gymnasium or batched
stepping and float64 or float32 network passes, measured in one run.

SB3's settings (2048 env steps per iteration, minibatch 64, 10 epochs, one thread, no
observation normalisation); each variant trains DR-G for ``--steps`` env steps, twice, the
variants alternating so that machine load hits them alike. Prints env-steps/s per variant and
its ratio to ``gym+float64`` (the old core's path).

    python benchmarks/core_variants.py [--tasks hopper half-cheetah reacher] [--steps 20480]
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

VARIANTS = {
    "gym+float64": {"stepping": "gym", "network_dtype": "float64"},
    "batched+float64": {"network_dtype": "float64"},
    "gym+float32": {"stepping": "gym"},
    "batched+float32": {},
}


def main() -> None:
    import robench
    from robench.method import make_method
    from robench.ppo.config import PPOConfig
    from robench.ppo.trainer import train

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", nargs="+", default=["hopper", "half-cheetah", "reacher"])
    parser.add_argument("--steps", type=int, default=20480)
    args = parser.parse_args()
    for task in args.tasks:
        seconds = dict.fromkeys(VARIANTS, 0.0)
        steps = dict.fromkeys(VARIANTS, 0)
        for rep in range(2):
            for name, settings in VARIANTS.items():
                config = PPOConfig(
                    normalize_obs=False,
                    steps_per_iteration=2048,
                    minibatch_size=64,
                    n_epochs=10,
                    num_envs=8,
                    **settings,
                )
                t0 = time.perf_counter()
                result = train(
                    robench.make_task(task), make_method("dr-g"), config, args.steps, rep
                )
                seconds[name] += time.perf_counter() - t0
                steps[name] += result.env_steps
        base = steps["gym+float64"] / seconds["gym+float64"]
        cells = [
            f"{n} {steps[n] / seconds[n]:.0f}/s ({steps[n] / seconds[n] / base:.2f}x)"
            for n in VARIANTS
        ]
        print(task, "  ".join(cells))


if __name__ == "__main__":
    main()
