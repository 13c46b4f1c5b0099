"""The report's "worst case found" table: per task and method, the worst return over the
parameter box that ``robench evaluate --mesh/--search`` found for each seed's policy,
re-run on fresh episodes, with its 95% bootstrap interval over seeds, beside the in-range
test set's worst 10% of the same trials.

Only trials evaluated with one protocol compare: per task and estimate, the definition that
most trials were evaluated with is the one shown (the others are counted in a note).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["WORST_EXPLANATION", "worst_case_table", "worst_markdown", "worst_rows"]

WORST_EXPLANATION = (
    "The worst return over the parameter box that `robench evaluate` found for each seed's "
    "policy (mesh: the minimum over a mesh of each range; search: an adversarial search), "
    "re-run on fresh episodes; mean over seeds [95% bootstrap CI], beside the in-range test "
    "set's worst 10% of the same trials. Descriptive: no claim is judged on it."
)


def worst_case_table(report, seed: int = 0, n_resamples: int = 2000) -> pd.DataFrame:
    """One row per task, method (and k) and estimate: ``n``, ``fresh`` (mean over seeds of
    the worst found, re-run), ``lo``/``hi`` (95% bootstrap CI), ``worst10`` (mean in-range
    worst 10%) and ``found`` (the search's own value, mean over seeds); empty when no trial
    of the report was evaluated so."""
    from robench import metrics
    from robench.stats import aggregate
    from robench.study.scoring import stored_runs

    planned = report.planned
    done = planned[planned["status"] == "done"] if "status" in planned else planned
    records = []
    for r in done.itertuples():
        path = Path(r.path)
        for run in stored_runs(path):
            if run.get("kind") != "worst case":
                continue
            d = run["definition"]
            records.append({
                "task": r.task, "method": r.method, "train_k": r.train_k, "seed": r.seed,
                "how": d["how"], "key": _protocol(d), "fresh": run["result"]["fresh_mean"],
                "found": run["result"]["value"], "worst10": _worst10(path),
            })  # fmt: skip
    if not records:
        return pd.DataFrame()
    frame = _in_report_order(pd.DataFrame(records), report)
    rows = []
    for (task, how), group in frame.groupby(["task", "how"], sort=False):
        common = Counter(group["key"]).most_common(1)[0][0]
        group = group[group["key"] == common]
        for (method, k), g in group.groupby(["method", "train_k"], sort=False, dropna=False):
            g = g.drop_duplicates("seed")
            x = g["fresh"].to_numpy(np.float64)
            lo, hi = (np.nan, np.nan)
            if len(x) > 1:
                # a stream of its own per row, so a row stays when other trials join the table
                stream = aggregate._stream(seed, "worst", task, how, method, f"{k}")
                rng = np.random.default_rng(stream)
                _, lo, hi = metrics.bootstrap_ci(x, np.mean, n_resamples=n_resamples, rng=rng)
            rows.append({"task": task, "method": method, "train_k": k, "how": how, "n": len(x),
                         "fresh": float(x.mean()), "lo": lo, "hi": hi,
                         "found": float(g["found"].mean()),
                         "worst10": float(np.nanmean(g["worst10"]))})  # fmt: skip
    return pd.DataFrame(rows)


def _in_report_order(frame: pd.DataFrame, report) -> pd.DataFrame:
    """The records by the report's tasks and methods (its suite's order), mesh before
    search, then k: the table reads method by method, not in its trials' folder order."""

    def rank(column: str, order) -> pd.Series:
        return frame[column].map({v: i for i, v in enumerate(order)}).fillna(len(order))

    keys = pd.DataFrame({
        "task": rank("task", report.tasks), "how": rank("how", ("mesh", "search")),
        "method": rank("method", report.methods), "k": frame["train_k"],
    })  # fmt: skip
    return frame.loc[keys.sort_values(list(keys.columns), kind="stable").index]


def _protocol(definition: dict) -> str:
    """A worst-case definition without its prior (each trial's own test set)."""
    import json

    return json.dumps({k: v for k, v in definition.items() if k != "prior"}, sort_keys=True)


def _worst10(path: Path) -> float:
    import json

    try:
        return float(json.loads((path / "trial.json").read_text())["test"]["worst10"])
    except (OSError, ValueError, KeyError, TypeError):
        return float("nan")


def worst_rows(table: pd.DataFrame) -> tuple[list[str], list[list[str]]]:
    """The table's header and rows as text."""
    from robench.report.names import method_label, task_label

    header = ["task", "method", "how", "worst found (fresh)", "worst 10%", "n"]
    body = []
    for r in table.itertuples():
        k = "" if pd.isna(r.train_k) else f" (k={r.train_k:g})"
        ci = "" if np.isnan(r.lo) else f" [{r.lo:.0f}, {r.hi:.0f}]"
        body.append([task_label(r.task), method_label(r.method) + k, r.how,
                     f"{r.fresh:.0f}{ci}", f"{r.worst10:.0f}", str(r.n)])  # fmt: skip
    return header, body


def worst_markdown(report, level: str = "##") -> str:
    """The section in Markdown, or "" when no trial was evaluated so."""
    from robench.report.formats import md_table

    table = worst_case_table(report)
    if table.empty:
        return ""
    header, body = worst_rows(table)
    return "\n".join([f"{level} Worst case found", "", WORST_EXPLANATION, "",
                      md_table(header, body), ""])  # fmt: skip
