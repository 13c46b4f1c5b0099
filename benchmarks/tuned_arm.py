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
``benchmarks/run_study.sh suites/tuned-hopper.yaml tuned-hopper``; ``python
benchmarks/tuned_arm.py verdict`` prints the reproduction page's section
(:func:`tuned_block`, which ``benchmarks/update_reproduction.py`` renders there).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import robench  # noqa: F401  first: it pins the numeric kernels before numpy loads

# isort: split

import pandas as pd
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


UNTUNED_STORE = ROOT / "results" / "reference" / "reduced-2"
"""The untuned verdict's trials: the reduced study's, whose Hopper settings the arm tuned."""
KEYS = ["claim", "test_set", "method", "role"]
"""A comparison both verdicts share (the strongest baseline is chosen on each side's own
held-out curves, so its name may differ)."""


def _interval(row) -> str:
    """``+0.25 [+0.05, +0.50]`` of a claims row (a mapping: a Series' ``.diff`` is a method)."""
    return f"{row['diff']:+.2f} [{row['diff_lo']:+.2f}, {row['diff_hi']:+.2f}]"


def side_by_side(tuned: pd.DataFrame, untuned: pd.DataFrame) -> tuple[list[str], list[list]]:
    """The two claims tables row by row (:data:`KEYS`): the comparator, the normalised
    difference with its 95% interval and the verdict after Holm, tuned beside untuned."""
    from robench.report import method_label

    header = ["claim", "test set", "method", "comparator", "tuned: difference [95% CI]",
              "tuned: after Holm", "untuned: comparator", "untuned: difference [95% CI]",
              "untuned: after Holm"]  # fmt: skip
    other = untuned.set_index(KEYS) if len(untuned) else None
    body = []
    for row in tuned.itertuples():
        key = (row.claim, row.test_set, row.method, row.role)
        mine = [
            row.claim.removesuffix(", tuned"),
            row.test_set,
            method_label(row.method),
            f"{method_label(row.comparator)}, {row.role}",
            _interval(row._asdict()),
            row.verdict_holm,
        ]
        if other is not None and key in other.index:
            u = other.loc[key]
            mine += [method_label(u.comparator), _interval(u), u.verdict_holm]
        else:
            mine += ["–", "–", "no such comparison"]
        body.append(mine)
    return header, body


RESOLVED = ("supported", "contradicted")
"""The verdicts a comparison resolves; "inconclusive" and "not supported" differ only in the
side of the point estimate (for the claim, against it), with the interval across zero."""


def tuning_answer(tuned: pd.DataFrame, untuned: pd.DataFrame) -> str:
    """The page's one sentence: does tuning change Table 2's verdict on Hopper? A change
    counts when either side resolves the comparison (supported or contradicted after Holm);
    a move between the two unresolved verdicts is said apart, as the point estimate's."""
    a = tuned.set_index(KEYS).verdict_holm if len(tuned) else pd.Series(dtype=str)
    b = untuned.set_index(KEYS).verdict_holm if len(untuned) else pd.Series(dtype=str)
    shared = [k for k in a.index if k in b.index]
    if not shared:
        return "The tuned and untuned verdicts share no comparison: the question stays open."
    from robench.report import method_label

    def said(k) -> str:
        return (
            f"{method_label(k[2])} against the {k[3]} comparator on {k[1]} ({b[k]} untuned, "
            f"{a[k]} tuned)"
        )

    changed = [k for k in shared if a[k] != b[k]]
    resolved = [k for k in changed if a[k] in RESOLVED or b[k] in RESOLVED]
    drifted = [k for k in changed if k not in resolved]
    held = sum(a[k] in RESOLVED for k in shared if a[k] == b[k])
    if resolved:
        out = f"Yes, in {len(resolved)} of the {len(shared)} verdicts after Holm: " + "; ".join(
            said(k) for k in resolved
        )
        out += "."
    elif held:
        out = (
            f"No: every verdict after Holm that either side resolves ({held} of the "
            f"{len(shared)}) is the same on the other."
        )
    else:
        out = (
            f"No. Neither side resolves any of the {len(shared)} comparisons after Holm: no "
            "claim is supported or contradicted, tuned or untuned."
        )
    if drifted:
        out += (
            f" In {len(drifted)} only the point estimate changes side, with the interval "
            "across zero on both: " + "; ".join(said(k) for k in drifted) + "."
        )
    return out


def tuned_values_rows() -> tuple[list[str], list[list[str]]]:
    """Each method's tuned PPO values beside the defaults the untuned trials ran, and how
    long its tuning study trained (Optuna's trial durations)."""
    import optuna

    from robench.ppo.config import PPOConfig
    from robench.report import method_label

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    default = PPOConfig()
    header = ["method", *SPACE, "best of", "tuning worker-hours"]
    body = [["defaults (untuned)", *(f"{getattr(default, k):.3g}" for k in SPACE), "–", "–"]]
    for method in METHODS:
        study = optuna.load_study(study_name=study_name(method), storage=STORAGE)
        best = best_ppo(method)
        hours = sum(t.duration.total_seconds() for t in study.trials if t.duration) / 3600
        body.append(
            [
                method_label(method),
                *(f"{best[k]:.3g}" for k in SPACE),
                f"trial {study.best_trial.number} of {len(study.trials)}",
                f"{hours:.2f}",
            ]
        )
    return header, body


def shared_configurations() -> tuple[int, int]:
    """``(shared, trials)``: at how many trial numbers every method's study tried the same
    configuration. robench's TPE draws its first five trials at random and every later
    candidate from a seed of the sampler's seed and the trial's number, the same in every
    study; only each study's own history (values, pruning) makes its choices part."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    tried = [
        [t.params for t in optuna.load_study(study_name=study_name(m), storage=STORAGE).trials]
        for m in METHODS
    ]
    n = min(len(t) for t in tried)
    return sum(all(t[i] == tried[0][i] for t in tried) for i in range(n)), n


def tuned_block() -> tuple[str, dict[str, str]]:
    """The reproduction page's section: the tuned values, the arm's state while it runs and,
    once all its trials have finished, its claims beside the same claims on the untuned
    trials, and the answer. Its verdict is judged only then, as it was declared."""
    from robench.report import build_report
    from robench.report.formats import md_table
    from robench.report.references import suite_references
    from robench.study.report_block import References

    facts = {"tuned_answer": "No answer yet: the tuned trials are running."}
    planned = len(yaml.safe_load(OUT.read_text())["seeds"]) * len(METHODS) if OUT.exists() else 0
    if not (STORE / "suite.json").exists():
        return f"Not started: 0 of {planned} trials done.", facts
    parts = []
    header, body = tuned_values_rows()
    shared, n = shared_configurations()
    parts += [md_table(header, body), "",
              f"The four studies tried the same configuration at {shared} of their {n} trial "
              "numbers: TPE draws its first five trials at random and its later candidates "
              "from the same per-trial seeds in every study, so with ten trials the studies "
              "part only where their own values steer them apart.", ""]  # fmt: skip
    report = build_report(STORE.parent, STORE.name)
    done = int((report.planned.status == "done").sum())
    from robench.record import TrialRecord

    finished = report.planned[report.planned.status == "done"].path
    records = [TrialRecord.read(p) for p in finished]
    hours = sum(r.train_seconds + r.eval_seconds for r in records) / 3600
    if done < planned:
        parts.append(f"In progress: {done} of {planned} tuned trials done ({hours:.1f} "
                     "worker-hours so far). The verdict is judged when every trial has "
                     "finished, as it was declared; no number of it is shown before.")  # fmt: skip
        return "\n".join(parts).strip(), facts
    refs, _ = suite_references(STORE.parent, STORE.name)
    untuned = build_report(UNTUNED_STORE.parent, UNTUNED_STORE.name, tasks=[TASK],
                           references=References(claims=refs.claims))  # fmt: skip
    parts.append(
        f"Complete: {done} of {planned} tuned trials, {hours:.1f} worker-hours. The "
        "untuned side is the same claims on the reduced study's Hopper trials "
        "(seeds 2 to 12, the PPO defaults), each side with Holm over its own rows."
    )
    header, body = side_by_side(report.claims, untuned.claims)
    parts += ["", md_table(header, body)]
    facts["tuned_answer"] = tuning_answer(report.claims, untuned.claims)
    return "\n".join(parts).strip(), facts


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "step", choices=["tune", "suite", "verdict"],
        help="tune the four, write the suite, or print the page's section",
    )  # fmt: skip
    args = parser.parse_args()
    if args.step == "verdict":
        block, facts = tuned_block()
        print(block + "\n\n**The answer.** " + facts["tuned_answer"])
        return 0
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
