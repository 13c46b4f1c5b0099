"""Which advantage rule lets UOR-RL optimise its own target?

DB-UOR and DF-UOR at k = 1 and 21 on Hopper, Half Cheetah and Reacher, seeds 2, 4 and 6, with
the reduced study's settings, under each advantage rule of the weighted update
(``ppo.advantage_norm``):

- ``batch``: the reduced study's own UOR trials (``results/reference/reduced``), the rule they
  ran with;
- ``weighted`` and ``group``: ``benchmarks/uor-ablation/{weighted,group}.yaml``, run into
  ``results/reference/uor-ablation-*`` by ``benchmarks/run_uor_ablation.sh``.

For every task, method, rule and k it reports, on the paper's test set (in-range), mean ± std
over seeds of the target the trial was trained for (E_1 at k = 1, E_21 at k = 21), of the
worst 10% and of the average return E_0, the policy's entropy at the start and over the last
quarter of training, and whether k = 21 beats k = 1 on the worst 10% (the point of a larger k).
Trials not finished yet are counted (n) and left out.

    python benchmarks/uor_ablation.py            # writes benchmarks/results/uor_ablation.{md,csv}
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import robench  # noqa: F401  first: it pins the numeric kernels before numpy loads

# isort: split

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
STORES = {
    "batch": ROOT / "results" / "reference" / "reduced",
    "weighted": ROOT / "results" / "reference" / "uor-ablation-weighted",
    "group": ROOT / "results" / "reference" / "uor-ablation-group",
}
METHODS = ("db-uor", "df-uor")
KS = (1.0, 21.0)
TASKS = ("hopper", "half-cheetah", "reacher")
OUT = ROOT / "benchmarks" / "results"


def per_trial(rule: str, store: Path) -> pd.DataFrame:
    """One row per finished UOR trial at k 1 or 21: its test metrics and entropy."""
    from robench.report.diagnostics import training_diagnostics
    from robench.report.tables import trial_scores

    if not (store / "suite.json").exists():
        return pd.DataFrame()
    scores, planned, _ = trial_scores(store.parent, store.name, ks=(21.0,))
    scores = scores[(scores.test_set == "in-range") & scores.method.isin(METHODS)]
    wide = scores.pivot_table(
        index=["trial_id", "method", "task", "seed", "train_k"], columns="metric", values="value"
    ).reset_index()
    wide = wide[wide.train_k.isin(KS)]
    rows = []
    for r in wide.itertuples():
        one = planned[planned.trial_id == r.trial_id]
        d = training_diagnostics(one)
        rows.append(
            {
                "rule": rule,
                "task": r.task,
                "method": r.method,
                "k": r.train_k,
                "seed": r.seed,
                "target": r.E1 if r.train_k == 1.0 else r.E21,
                "E0": r.E0,
                "worst10": r.worst10,
                "entropy_start": d.entropy_start.iloc[0] if len(d) else np.nan,
                "entropy_last": d.entropy_last.iloc[0] if len(d) else np.nan,
            }
        )
    planned = planned[planned.method.isin(METHODS) & planned.train_k.isin(KS)]
    out = pd.DataFrame(rows)
    out.attrs["planned"] = planned.groupby(["task", "method", "train_k"]).size().to_dict()
    return out


def summary(trials: pd.DataFrame) -> pd.DataFrame:
    """Mean ± std over seeds (ddof 1, as the paper's tables) per task, method, rule and k, and
    whether k = 21's worst 10% beats k = 1's."""
    cols = ["target", "E0", "worst10", "entropy_start", "entropy_last"]
    g = trials.groupby(["task", "method", "rule", "k"])
    table = g[cols].mean().add_suffix("_mean").join(g[cols].std(ddof=1).add_suffix("_std"))
    table["n"] = g.size()
    table = table.reset_index()
    wins = []
    for (task, method, rule), sub in table.groupby(["task", "method", "rule"]):
        w = sub.set_index("k")["worst10_mean"]
        beats = bool(w.get(21.0, np.nan) > w.get(1.0, np.nan)) if len(w) == 2 else None
        wins.append({"task": task, "method": method, "rule": rule, "k21_beats_k1": beats})
    return table.merge(pd.DataFrame(wins), on=["task", "method", "rule"], how="left")


def _pm(mean: float, std: float) -> str:
    if pd.isna(mean):
        return "–"
    return f"{mean:.0f} ± {std:.0f}" if abs(mean) >= 100 else f"{mean:.1f} ± {std:.1f}"


def markdown(table: pd.DataFrame, counts: dict) -> str:
    lines = [
        "# UOR advantage-rule ablation",
        "",
        "Written by `python benchmarks/uor_ablation.py` from the stores it names; in-range test "
        "set, mean ± std over the finished seeds (n of 3). *target* is what the trial was "
        "trained for: E_1 at k = 1, E_21 at k = 21. *entropy*: first iteration → last quarter "
        "(a rise marks a failed optimisation). *k=21 > k=1*: whether k = 21 beats k = 1 on "
        "its own target's tail, the worst 10%.",
        "",
    ]
    for task in TASKS:
        sub = table[table.task == task]
        lines += [
            f"## {task}",
            "",
            "| method | rule | k | n | target | E0 | worst 10% | entropy | k=21 > k=1 |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for r in sub.sort_values(["method", "rule", "k"]).itertuples():
            planned = counts.get((r.rule, task, r.method, r.k), 3)
            entropy = (
                "–"
                if pd.isna(r.entropy_start_mean)
                else f"{r.entropy_start_mean:.1f} → {r.entropy_last_mean:.1f}"
            )
            beats = {True: "yes", False: "no", None: "–"}.get(r.k21_beats_k1, "–")
            lines.append(
                f"| {r.method} | {r.rule} | {r.k:g} | {r.n}/{planned} | "
                f"{_pm(r.target_mean, r.target_std)} | {_pm(r.E0_mean, r.E0_std)} | "
                f"{_pm(r.worst10_mean, r.worst10_std)} | {entropy} | "
                f"{beats if r.k == 21.0 else ''} |"
            )
        lines.append("")
    return "\n".join(lines)


def choice(table: pd.DataFrame) -> pd.DataFrame:
    """Which rule optimises each method's own target best: per method, task and k, each
    rule's target scored 0 (the worst rule there) to 1 (the best), then averaged over the
    tasks and both k; the rule with the highest mean is the method's default. Also the mean
    rank (1 best) and in how many of the cells the rule is best. Only cells where every rule
    has all its seeds count."""
    rows = []
    full = table[table.n == table.groupby(["task", "method", "k"]).n.transform("max")]
    for (method, task, k), cell in full.groupby(["method", "task", "k"]):
        if cell.rule.nunique() < len(STORES):
            continue
        best, worst = cell.target_mean.max(), cell.target_mean.min()
        for r in cell.itertuples():
            rows.append(
                {
                    "method": method,
                    "rule": r.rule,
                    "task": task,
                    "k": k,
                    "score": 1.0 if best == worst else (r.target_mean - worst) / (best - worst),
                    "rank": int((cell.target_mean > r.target_mean).sum()) + 1,
                    "best": r.target_mean == best,
                }
            )
    cells = pd.DataFrame(rows)
    if cells.empty:
        return cells
    out = (
        cells.groupby(["method", "rule"])
        .agg(
            score=("score", "mean"),
            rank=("rank", "mean"),
            best=("best", "sum"),
            cells=("k", "size"),
        )
        .reset_index()
        .sort_values(["method", "score"], ascending=[True, False])
    )
    out["chosen"] = out.groupby("method").score.transform("max") == out.score
    return out


def choice_markdown(picked: pd.DataFrame) -> str:
    lines = [
        "## The default rule",
        "",
        "Per method: each rule's own-target mean scored 0 (worst rule) to 1 (best rule) in "
        "every task and k, averaged; mean rank (1 best); cells where it is best.",
        "",
        "| method | rule | score | mean rank | best in | chosen |",
        "|---|---|---|---|---|---|",
    ]
    for r in picked.itertuples():
        lines.append(
            f"| {r.method} | {r.rule} | {r.score:.2f} | {r.rank:.2f} | {r.best}/{r.cells} | "
            f"{'yes' if r.chosen else ''} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=OUT, help="folder of the .md and .csv")
    args = parser.parse_args(argv)
    frames, counts = [], {}
    for rule, store in STORES.items():
        trials = per_trial(rule, store)
        if trials.empty:
            print(f"{rule}: no finished trial in {store}", file=sys.stderr)
            continue
        frames.append(trials)
        for (task, method, k), n in trials.attrs["planned"].items():
            counts[(rule, task, method, k)] = n
    if not frames:
        print("no finished trial in any arm", file=sys.stderr)
        return 1
    table = summary(pd.concat(frames, ignore_index=True))
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "uor_ablation.csv", index=False, float_format="%.6g")
    text = markdown(table, counts)
    picked = choice(table)
    if not picked.empty:
        text += "\n" + choice_markdown(picked)
    (args.out / "uor_ablation.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
