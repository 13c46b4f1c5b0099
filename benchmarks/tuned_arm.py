"""The tuned arm, pre-registered: does tuning change Table 2's verdict on Hopper?

The paper tuned UOR's learning rates per task (its Table 5: Hopper 4e-4 actor, 5e-4 critic)
and ran its baselines at 5e-4, while the reduced study runs every method at the PPO defaults.
Everything this arm could choose is fixed here, in a commit made before its first trial:

1. **Tuning, the same for every method.** DR-U, DR-G, DB-UOR at k = 1 and DF-UOR at k = 1 on
   Hopper, each from the reduced study's settings (suites/reduced.yaml: 16 episodes per
   iteration) at its budget of 10^6 env steps: :data:`TRIALS` Optuna trials of
   :data:`TUNING_SEEDS` training seed each (seeds 10000…, never a test seed), TPE seeded with
   :data:`SAMPLER_SEED`, median pruning, over the same space for all four, the actor and
   critic learning rates and the entropy coefficient (:data:`SPACE`; the ranges of
   ``robench.study.tune.PPO_SPACE`` hold Table 5's values and the defaults). The objective is
   E_1 at the end of the held-out validation curve, never a test set.
2. **The tuned suite**, written from the studies' best values (:func:`suite_text`): the
   reduced study's Hopper settings with each method's tuned PPO values, seeds 2 to 12, and the
   claims of Table 2 as the reduced study declares them.
3. **The verdict**, judged with the reduced study's rules, beside the untuned one: the same
   claims on the reduced study's Hopper trials (results/reference/reduced-2).

About 3 worker-hours here: 4 × 10 tuning trials of 10^6 env steps (pruning ends some early)
and 4 × 6 trials of the tuned suite.

Usage: ``python benchmarks/tuned_arm.py tune`` (resumable: each study continues), then
``python benchmarks/tuned_arm.py suite`` (writes suites/tuned-hopper.yaml), then
``benchmarks/run_study.sh suites/tuned-hopper.yaml tuned-hopper``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
TASK = "hopper"
METHODS = {"dr-u": None, "dr-g": None, "db-uor": 1.0, "df-uor": 1.0}
"""Each method and the k it is tuned and run at (None: a baseline, scored on E_1)."""
TRIALS = 10
TUNING_SEEDS = 1
BUDGET = 1_000_000
SPACE = ("actor_lr", "critic_lr", "ent_coef")
SAMPLER_SEED = 0
BASE_SUITE = ROOT / "suites" / "reduced.yaml"
STORE = ROOT / "results" / "reference" / "tuned-hopper"
STORAGE = f"sqlite:///{STORE / 'optuna.db'}"
OUT = ROOT / "suites" / "tuned-hopper.yaml"

METHOD_CONFIG = {
    "dr-u": {"episodes_per_round": 16},
    "dr-g": {"episodes_per_round": 16},
    "db-uor": {"k": [1], "blocks": 16},
    "df-uor": {"k": [1], "n1": 16, "n2": 1, "correlation": 0.99},
}
CLAIMS = [
    {
        "name": "DB-UOR is best on E_1 (Table 2), tuned",
        "quote": "Among all algorithms, DB-UOR-RL performs the best, and it outperforms the four "
        "baselines in each environment.",
        "source": "uor-rl.tex, the results paragraph on Table 2 (E_1); Hopper, every method tuned",
        "metric": "E1",
        "methods": ["db-uor"],
        "against": ["dr-u", "dr-g"],
        "comparator": "strongest",
        "select": "validation",
        "fixed": "dr-g",
        "kind": "better",
        "per_task": "each",
    },
    {
        "name": "DF-UOR is better than the baselines on E_1 (Table 2), tuned",
        "quote": "although the performance of DF-UOR-RL is not as good as that of DB-UOR-RL, it "
        "is better than those of the baselines.",
        "source": "uor-rl.tex, the results paragraph on Table 2 (E_1); Hopper, every method tuned",
        "metric": "E1",
        "methods": ["df-uor"],
        "against": ["dr-u", "dr-g"],
        "comparator": "strongest",
        "select": "validation",
        "fixed": "dr-g",
        "kind": "better",
        "per_task": "count",
    },
]


def study_name(method: str) -> str:
    return f"tuned-hopper-{method}"


def finished(method: str) -> int:
    """Trials of one method's study that finished (complete or pruned): a rerun of ``tune``
    runs the rest of :data:`TRIALS`, never more."""
    import optuna

    try:
        study = optuna.load_study(study_name=study_name(method), storage=STORAGE)
    except KeyError:  # no such study yet
        return 0
    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    return sum(t.state in states for t in study.trials)


def tune_command(method: str, trials: int = TRIALS) -> list[str]:
    """The `robench tune` of one method: every setting of the protocol, none left to a
    default that a later robench could change."""
    k = METHODS[method]
    cmd = [
        str(Path(sys.executable).with_name("robench")), "tune", str(BASE_SUITE),
        "--method", method, "--task", TASK, "--trials", str(trials),
        "--seeds", str(TUNING_SEEDS), "--budget", str(BUDGET), "--space", ",".join(SPACE),
        "--sampler", "tpe", "--seed", str(SAMPLER_SEED), "--pruner", "median",
        "--objective", "final", "--storage", STORAGE, "--study", study_name(method),
        "--results", str(STORE.parent),
        "--overlay", str(STORE / "overlays" / f"{method}.yaml"),
    ]  # fmt: skip
    if k is not None:
        cmd += ["--k", f"{k:g}"]
    return cmd


def best_ppo(method: str) -> dict:
    """The best trial's tuned PPO values of one method's study."""
    import optuna

    study = optuna.load_study(study_name=study_name(method), storage=STORAGE)
    return {k.removeprefix("ppo."): v for k, v in study.best_trial.params.items()}


def suite_text(tuned: dict[str, dict]) -> str:
    """suites/tuned-hopper.yaml from each method's tuned PPO values."""
    base = yaml.safe_load(BASE_SUITE.read_text())
    suite = {
        "name": "tuned-hopper",
        "tasks": [TASK],
        "methods": METHOD_CONFIG,
        "seeds": [2, 4, 6, 8, 10, 12],
        "budget": {"env_steps": BUDGET},
        "ppo": {"defaults": base["ppo"]["defaults"]},
        "evaluation": base["evaluation"],
        "overrides": [{"task": TASK, "method": m, "ppo": dict(tuned[m])} for m in METHOD_CONFIG],
        "report": {"claims": CLAIMS},
    }
    head = (
        "# The tuned arm (benchmarks/tuned_arm.py, which declared it before its first trial):\n"
        "# the reduced study's Hopper settings with each method's PPO values tuned by\n"
        f"# `robench tune` ({TRIALS} trials x {TUNING_SEEDS} seed, space {', '.join(SPACE)}, the\n"
        "# held-out curve's E_1), written by `python benchmarks/tuned_arm.py suite`.\n"
    )
    return head + yaml.safe_dump(suite, sort_keys=False, width=100)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("step", choices=["tune", "suite"], help="tune the four, or write the suite")
    args = parser.parse_args()
    if args.step == "tune":
        STORE.mkdir(parents=True, exist_ok=True)
        for method in METHODS:
            left = TRIALS - finished(method)
            if left <= 0:
                continue
            done = subprocess.run(tune_command(method, left), check=False)
            if done.returncode != 0:
                return done.returncode
        return 0
    OUT.write_text(suite_text({m: best_ppo(m) for m in METHODS}))
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
