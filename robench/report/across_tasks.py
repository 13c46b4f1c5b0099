"""The statistics across tasks of a report: per-task normalised scores, IQM, mean,
P(improvement over DR-G) and performance profiles with stratified-bootstrap CIs, built on the
pure estimators of :mod:`robench.stats.aggregate`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from robench.report.names import method_label, task_label
from robench.report.references import (
    check_references,
    normalization_sentence,
    random_reference_returns,
    reference_text,
    suite_references,
    test_protocols,
)
from robench.report.tables import Report, metric_value
from robench.study.report_block import BASELINE, RANDOM, References


def add_aggregates(
    report: Report,
    root: str | Path,
    references: References | None,
    seed: int,
    reps: int,
    build=None,
) -> None:
    """Fill in the report's statistics across tasks (see :class:`~robench.report.tables.Report`).
    ``build`` builds another suite's report, for a budget effect's early suite."""
    suite = str(report.planned["suite"].iloc[0])
    root = Path(root)
    if (root / "suite.json").exists():  # given the suite's own folder
        root = root.parent
    from_suite, notes = suite_references(root, suite)
    refs = (references or References()).over(from_suite)
    check_references(refs, report.tasks, report.methods)
    report.aggregate_notes = notes
    info: dict[str, Any] = {
        "normalisation": normalization_sentence(refs, report.tasks),
        "reference": BASELINE,
        "reps": reps,
        "seed": seed,
        "confidence": 0.95,
    }
    report.aggregate_info = info
    unnormalised = [
        (task, key, value)
        for task in report.tasks
        for key, value in refs.for_task(task).items()
        if isinstance(value, str) and value != RANDOM and value in report.methods
        and not ((report.scores.task == task) & (report.scores.method == value)).any()
    ]  # fmt: skip
    if unnormalised:  # e.g. a running study whose DR-G trials of one task have not finished
        task, key, value = unnormalised[0]
        notes.append(
            f"{task_label(task)} has no finished {method_label(value)} trial yet, whose mean is "
            f"its {key} reference: the statistics across tasks are left out until one has."
        )
        return
    if BASELINE not in report.methods:
        notes.append(
            "no DR-G trials: the statistics across tasks (probability of improvement over "
            "DR-G) are left out."
        )
        return
    evaluations, eval_notes = test_protocols(report.planned)
    notes += eval_notes
    wanted = {
        (task, test_set): evaluations[task]
        for task in report.tasks
        if task in evaluations and RANDOM in refs.for_task(task).values()
        for test_set in report.test_sets
        if ((report.scores.task == task) & (report.scores.test_set == test_set)).any()
    }
    random_returns: dict[tuple[str, str], np.ndarray] = {}
    if wanted:
        random_returns, cache = random_reference_returns(root / suite, wanted)
        protocols = {(e.test_size, e.episodes, e.seed) for e in evaluations.values()}
        info["random"] = {
            **cache,
            "protocol": [
                {"test_size": n, "episodes": e, "seed": s} for n, e, s in sorted(protocols)
            ],
        }
        for task in dict.fromkeys(cache.get("unknown_tasks", [])):
            notes.append(
                f"the random policy cannot run on {task}: the task is not registered (its "
                "plugin is not loaded)"
            )
        if "unwritable" in cache:
            notes.append(f"the random policy's returns could not be cached ({cache['unwritable']})")
    agg, refs_frame, normalized, left_out = _aggregates(
        report.table,
        report.scores,
        refs,
        random_returns,
        report.tasks,
        report.methods,
        reps,
        seed,
    )
    report.aggregate, report.references, report.normalized = agg, refs_frame, normalized
    notes += left_out
    if refs.claims and not normalized.empty:
        from robench.report.claims import assess_claims, claims_coverage

        claims = assess_claims(
            report, refs.claims, references=refs, reps=reps, seed=seed, root=root, build=build
        )
        claims.attrs["quotes"] = {c.name: (c.quote, c.source) for c in refs.claims if c.quote}
        claims.attrs["coverage"] = claims_coverage(report, refs.claims, seed=seed)
        report.claims = claims


def _aggregates(
    table: pd.DataFrame,
    scores: pd.DataFrame,
    refs: References,
    random_returns: dict[tuple[str, str], np.ndarray],
    tasks: list[str],
    method_names: list[str],
    reps: int,
    seed: int,
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, list[str]]:
    """Per test set and metric: the reference values, each trial's normalised score, and
    :func:`robench.stats.aggregate.aggregate_table` against DR-G; with notes on what was left
    out."""
    from robench.stats import aggregate

    agg_rows, ref_rows, norm_rows = [], [], []
    left_out: dict[tuple[str, str], list[str]] = {}  # (who, why) -> ["E1 in-range", …]
    for (test_set, metric), t in table.groupby(["test_set", "metric"], sort=False):
        where = f"{metric} {test_set}"
        s = scores[(scores.test_set == test_set) & (scores.metric == metric)]
        per_method: dict[str, dict[str, np.ndarray]] = {}
        rows_of: dict[tuple[str, str], pd.DataFrame] = {}
        for r in t.itertuples():
            sel = s[(s.method == r.method) & (s.task == r.task)]
            k = r.train_k
            sel = sel[sel["train_k"].isna()] if pd.isna(k) else sel[sel["train_k"] == k]
            rows_of[(r.method, r.task)] = sel
        mean_of = {(r.method, r.task): r.mean for r in t.itertuples() if r.n > 0}
        used_tasks = []
        for task in tasks:
            pair = refs.for_task(task)
            values, sources = {}, {}
            for key, ref in pair.items():
                if ref == RANDOM:
                    returns = random_returns.get((task, test_set))
                    values[key] = None if returns is None else metric_value(returns, metric)
                elif isinstance(ref, str):
                    values[key] = mean_of.get((ref, task))
                else:
                    values[key] = ref
                sources[key] = "fixed" if isinstance(ref, float) else reference_text(ref)
            ok = all(v is not None for v in values.values()) and values["high"] > values["low"]
            if (BASELINE, task) not in mean_of:
                ok = False
                left_out.setdefault((task_label(task), "no DR-G trial"), []).append(where)
            elif not all(v is not None for v in values.values()):
                missing = [sources[k] for k, v in values.items() if v is None]
                why = f"no {' or '.join(missing)} score"
                left_out.setdefault((task_label(task), why), []).append(where)
            elif not ok:
                said = {
                    k: f"{v:.4g}" if sources[k] == "fixed" else f"{sources[k]}, {v:.4g}"
                    for k, v in values.items()
                }
                why = (
                    f"its high reference ({said['high']}) is not above its low one ({said['low']})"
                )
                left_out.setdefault((task_label(task), why), []).append(where)
            ref_rows.append(
                {
                    "test_set": test_set,
                    "metric": metric,
                    "task": task,
                    "low": np.nan if values["low"] is None else values["low"],
                    "low_source": sources["low"],
                    "high": np.nan if values["high"] is None else values["high"],
                    "high_source": sources["high"],
                    "used": ok,
                }
            )
            if not ok:
                continue
            used_tasks.append(task)
            lo, hi = values["low"], values["high"]
            for method in method_names:
                sel = rows_of.get((method, task))
                if sel is None or sel.empty:
                    continue
                normalized = aggregate.normalize_scores(
                    {task: sel["value"].to_numpy()}, {task: lo}, {task: hi}
                )[task]
                per_method.setdefault(method, {})[task] = normalized
                for row, score in zip(sel.itertuples(), normalized):
                    norm_rows.append(
                        {
                            "test_set": test_set,
                            "metric": metric,
                            "task": task,
                            "method": method,
                            "train_k": row.train_k,
                            "seed": row.seed,
                            "trial_id": row.trial_id,
                            "value": row.value,
                            "score": float(score),
                        }
                    )
        if not used_tasks:
            continue
        complete = {}
        for method in method_names:
            have = per_method.get(method, {})
            missing = [task_label(x) for x in used_tasks if x not in have]
            if not have:
                continue
            if missing:
                label = method_label(method)
                why = f"no finished trial on {', '.join(missing)}"
                left_out.setdefault((label, why), []).append(where)
            else:
                complete[method] = have
        if BASELINE not in complete:
            continue
        table_ = aggregate.aggregate_table(complete, BASELINE, reps=reps, seed=seed)
        for row in table_.to_dict("records"):
            agg_rows.append({"test_set": test_set, "metric": metric, **row})
    notes = [
        f"{who} is left out of the aggregate of {_places(places)}: {why}."
        for (who, why), places in left_out.items()
    ]
    return (
        pd.DataFrame(agg_rows, columns=["test_set", "metric", *aggregate.TABLE_COLUMNS]),
        pd.DataFrame(ref_rows, columns=REFERENCE_COLUMNS),
        pd.DataFrame(norm_rows, columns=NORMALIZED_COLUMNS),
        notes,
    )


REFERENCE_COLUMNS = [
    "test_set",
    "metric",
    "task",
    "low",
    "low_source",
    "high",
    "high_source",
    "used",
]
NORMALIZED_COLUMNS = [
    "test_set",
    "metric",
    "task",
    "method",
    "train_k",
    "seed",
    "trial_id",
    "value",
    "score",
]


def _places(places: list[str]) -> str:
    """``E0, E1 in-range; E1 out-of-range`` from ``["E0 in-range", "E1 in-range", …]``."""
    by_set: dict[str, list[str]] = {}
    for p in places:
        metric, test_set = p.split(" ", 1)
        by_set.setdefault(test_set, []).append(metric)
    return "; ".join(f"{', '.join(m)} ({s})" for s, m in by_set.items())


def aggregate_scores(
    report: Report, test_set: str, metric: str
) -> dict[str, dict[str, np.ndarray]]:
    """The normalised scores behind one aggregate table: method → task → ``(runs,)``, the
    methods of ``report.aggregate`` for that test set and metric (those on every task), in
    its order."""
    agg = report.aggregate
    if agg.empty:
        return {}
    kept = agg[(agg.test_set == test_set) & (agg.metric == metric)]["method"].tolist()
    n = report.normalized
    n = n[(n.test_set == test_set) & (n.metric == metric)]
    out: dict[str, dict[str, np.ndarray]] = {}
    for method in kept:
        rows = n[n.method == method]
        out[method] = {
            task: rows.loc[rows.task == task, "score"].to_numpy()
            for task in report.tasks
            if (rows.task == task).any()
        }
    return out


def aggregate_profiles(
    report: Report, test_set: str, metric: str, points: int = 101
) -> tuple[np.ndarray, dict[str, Any]]:
    """Performance profiles with pointwise bootstrap bands for one aggregate table: ``(taus,
    method → Estimate)``; the thresholds span [min(0, lowest score), max(1.5, highest)].
    Each method draws from its own stream of the report's seed."""
    from robench.stats import aggregate

    scores = aggregate_scores(report, test_set, metric)
    if not scores:
        return np.zeros(0), {}
    values = np.concatenate([a for s in scores.values() for a in s.values()])
    taus = np.linspace(min(0.0, float(values.min())), max(1.5, float(values.max())), points)
    info = report.aggregate_info
    seed, reps = int(info.get("seed", 0)), int(info.get("reps", 2000))
    profiles = {
        method: aggregate.performance_profile_interval(
            s, taus, reps=reps, seed=aggregate._stream(seed, "profile", method)
        )
        for method, s in scores.items()
    }
    return taus, profiles
