"""Claims tested against a study, as their paper states them, with verdicts worded no stronger
than the intervals and a multiplicity correction allow.

A :class:`Claim` (declared in a suite's ``report.claims``) says that some methods beat
(``better``) or match (``not worse``) comparators on a metric of the report's tables (``E0``,
``E1``, ``E21``, ``worst10``; UOR methods with their trials at the metric's k), or that a larger
k attends to the poorer trajectories (``k effect``, the paper's Figures 5-6). For each claim,
test set and claimant method, :func:`assess_claims` gives:

- **Across tasks**: the IQM difference of normalised scores against the comparator, with its
  95% stratified-bootstrap interval in which the normalising reference's runs (DR-G's) are
  resampled too (:func:`robench.stats.inference.renormalised_replicates`), and P(better) with its
  interval. The comparator is the claim's fixed one, or the *strongest* of its comparators
  picked by the claim's rule (``select: validation``: the highest IQM of the held-out curve's
  last point, data no claim is judged on; ``test``: the highest IQM on the same test scores,
  which favours the comparator). With ``fixed``, the verdict against that comparator stands in
  a row of its own beside it.
- **The verdict** (:func:`verdict`), unadjusted, and **after Holm's correction** over the whole
  family of comparisons (every row), from one-sided bootstrap p-values of the difference at
  0.025 each way.
- **Per task** (``per_task``): the difference of mean normalised scores on each task against
  each comparator, with its interval, and the counts; ``each`` holds when the claim holds on
  every task, ``most`` on more than half of them (:data:`robench.study.report_block.MOST`).
- **k effect**: per method and consecutive pair of ks, the least-squares slope over the sorted
  groups of the normalised ART difference (:func:`robench.stats.inference.art_slope`), with a
  bootstrap over seeds; below 0 supports the claim. The returns are pooled over seeds before
  they are grouped, as declared; beside it, in ``.attrs["k_effect_per_seed"]`` and outside
  Holm's family, the sensitivity analysis with each seed grouped on its own
  (:func:`robench.stats.inference.art_slope_per_seed`), since pooling sorts a bimodal study's poor
  seeds into the low groups.
- **budget effect**: per method and comparator (every one of ``against``), the change of the
  IQM difference of normalised scores from an early budget to the full one, with its interval,
  measured twice: within the same trials on the held-out curve (the point at ``early`` of the
  budget against the last point, both normalised by the in-range references; a paired
  bootstrap, the same seeds resampled at both points), and on each test set against the
  trials of the ``early_suite`` store (those of the same seeds; each budget normalised by its
  own references, the two bootstraps independent). A change above 0 (the method gains on the
  comparator with the budget) supports the claim, one below 0 contradicts it.

The verdict rule (:func:`verdict`): ``better``: *supported* when both intervals lie above no
effect (difference > 0 and P(better) > 0.5), *contradicted* when both lie below; otherwise
*inconclusive* when the point estimate favours the claim and *not supported* when it does not.
``not worse`` (within ``margin`` of normalised score): *supported* when the difference's
interval lies above ``-margin``, *contradicted* when below; otherwise as above. The intervals are
nominal: at a few seeds a percentile bootstrap covers less than 95%, and
:func:`claims_coverage` measures by how much on the store's own scores. Nothing here knows a
method by name: the claims come from the caller.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial

import numpy as np
import pandas as pd

from robench.folder import EVAL
from robench.report.names import method_label
from robench.report.tables import Report, nearest_k, trial_dirs
from robench.stats import aggregate, inference
from robench.study.report_block import MOST, Claim, References

__all__ = [
    "CLAIM_COLUMNS",
    "PER_TASK_COLUMNS",
    "VERDICTS",
    "Claim",
    "assess_claims",
    "claims_coverage",
    "holm_verdict",
    "verdict",
]

VERDICTS = ("supported", "contradicted", "inconclusive", "not supported")

CLAIM_COLUMNS = (
    "claim",
    "kind",
    "test_set",
    "metric",
    "method",
    "comparator",
    "role",
    "threshold",
    "diff",
    "diff_lo",
    "diff_hi",
    "p_improve",
    "p_lo",
    "p_hi",
    "n_tasks",
    "p_for",
    "p_against",
    "p_for_holm",
    "p_against_holm",
    "verdict",
    "verdict_holm",
    "tasks_holding",
    "tasks_needed",
    "per_task_verdict",
    "per_task_counts",
    "reps",
)
"""``reps``: the bootstrap replicates the row was drawn with (:data:`FINE_REPS` where the
first draw left a p-value at its floor). ``role``: ``strongest (validation)`` /
``strongest (test)`` (the comparator the rule picked),
``fixed`` (the fixed comparator beside it), ``declared`` (the claim's one comparator), or the
pair of ks of a k effect (``k 0 → 1``; then ``diff`` is the ART slope). ``threshold``: where
no effect lies (0, or ``-margin`` for a ``not worse`` claim). ``p_for``/``p_against``:
one-sided bootstrap p-values that the difference lies above / below the threshold;
``*_holm`` after Holm over every row. ``tasks_holding``: tasks where the claim's
per-task part holds (its interval, against every comparator), of ``n_tasks``;
``tasks_needed``: how many ``each``/``most`` needs; ``per_task_counts``: per comparator, the
tasks whose point favours the claim."""

PER_TASK_COLUMNS = (
    "claim",
    "test_set",
    "method",
    "task",
    "comparator",
    "diff",
    "diff_lo",
    "diff_hi",
    "n_x",
    "n_y",
    "verdict",
)


def verdict(
    kind: str,
    diff: float,
    diff_lo: float,
    diff_hi: float,
    p_lo: float,
    p_hi: float,
    margin: float = 0.0,
) -> str:
    """The verdict of one comparison (see the module's docstring for the rule). A NaN P(better)
    interval (a per-task or slope comparison) leaves the difference's interval to decide."""
    if not np.isfinite([diff, diff_lo, diff_hi]).all():
        return "inconclusive"
    no_p = not np.isfinite([p_lo, p_hi]).all()
    if kind == "better":
        if diff_lo > 0 and (no_p or p_lo > 0.5):
            return "supported"
        if diff_hi < 0 and (no_p or p_hi < 0.5):
            return "contradicted"
        return "inconclusive" if diff > 0 else "not supported"
    if kind == "not worse":
        if diff_lo > -margin:
            return "supported"
        if diff_hi < -margin:
            return "contradicted"
        return "inconclusive" if diff > -margin else "not supported"
    raise ValueError(f"kind must be 'better' or 'not worse', got {kind!r}")


def holm_verdict(unadjusted: str, p_for_holm: float, p_against_holm: float) -> str:
    """The verdict after Holm: a supported or contradicted verdict survives when its adjusted
    p-value stays below the one-sided level; withdrawn, it becomes inconclusive (the point
    favoured the claim) or not supported (it did not)."""
    if unadjusted == "supported":
        return "supported" if p_for_holm < inference.ALPHA else "inconclusive"
    if unadjusted == "contradicted":
        return "contradicted" if p_against_holm < inference.ALPHA else "not supported"
    return unadjusted


# ---------------------------------------------------------------------------------------------
# scores


def _frame(report: Report, test_set: str, metric: str) -> pd.DataFrame:
    n = report.normalized
    return n[(n.test_set == test_set) & (n.metric == metric)]


def _runs(frame: pd.DataFrame, method: str, min_runs: int, column: str) -> dict[str, np.ndarray]:
    """Per task (with at least ``min_runs``), a method's runs of ``column``."""
    rows = frame[frame.method == method]
    out = {t: g[column].to_numpy(float) for t, g in rows.groupby("task", sort=True)}
    return {t: v for t, v in out.items() if len(v) >= min_runs}


def _raw(frame: pd.DataFrame, method: str, min_runs: int) -> dict[str, np.ndarray]:
    """The raw values of a method's runs (the normalised scores where a stand-in report has no
    raw ``value``)."""
    return _runs(frame, method, min_runs, "value" if "value" in frame else "score")


def _scores(frame: pd.DataFrame, method: str, min_runs: int) -> dict[str, np.ndarray]:
    return _runs(frame, method, min_runs, "score")


def _references(
    report: Report,
    refs: References | None,
    frame: pd.DataFrame,
    test_set: str,
    metric: str,
    method: str,
    rival: str,
) -> dict[str, tuple]:
    """Per task: ``(low, high)`` :class:`~robench.stats.inference.Reference` of the normalisation,
    a method reference carrying its runs (so that the bootstrap resamples them)."""
    out: dict[str, tuple] = {}
    table = getattr(report, "references", None)
    if refs is None or "value" not in frame or table is None or table.empty:
        return {
            t: (inference.Reference(0.0), inference.Reference(1.0)) for t in frame.task.unique()
        }
    hits = table[(table.test_set == test_set) & (table.metric == metric)]
    for row in hits.itertuples():
        names = refs.for_task(row.task)
        ends = []
        for end, value in (("low", row.low), ("high", row.high)):
            name = names[end]
            if isinstance(name, str) and name in set(frame.method):
                runs = frame[(frame.method == name) & (frame.task == row.task)]["value"]
                shares = "x" if name == method else "y" if name == rival else ""
                ends.append(inference.Reference(float(value), runs.to_numpy(float), shares))
            else:
                ends.append(inference.Reference(float(value)))
        out[row.task] = tuple(ends)
    return out  # fmt: skip


def _task_runs(x: dict, y: dict, ends: dict) -> dict[str, inference.TaskRuns]:
    tasks = sorted(set(x) & set(y) & set(ends))
    return {t: inference.TaskRuns(x[t], y[t], *ends[t]) for t in tasks}


def _validation_strongest(report: Report, claim: Claim) -> str | None:
    """The comparator with the highest IQM, across tasks, of its held-out curve's last point
    on the claim's metric (normalised by the in-range references); None without curves."""
    from robench.report.learning_curves import points

    table = getattr(report, "references", None)
    if table is None or table.empty or not hasattr(report, "planned"):
        return None
    refs = table[(table.test_set == report.test_sets[0]) & (table.metric == claim.metric)]
    best, best_iqm = None, -np.inf
    for rival in claim.against:
        scores = {}
        for row in refs.itertuples():
            frame = points(report, rival, row.task, None, claim.metric)
            if frame.empty or row.high == row.low:
                continue
            last = frame[frame.share == frame.share.max()]["value"].to_numpy(float)
            scores[row.task] = (last - row.low) / (row.high - row.low)
        if len(scores) < len(refs) or not scores:
            return None  # a comparator without curves on some task: no fair choice here
        iqm = aggregate.aggregate_iqm(scores)
        if iqm > best_iqm:
            best, best_iqm = rival, iqm
    return best


def _test_strongest(frame: pd.DataFrame, claim: Claim, mine: dict, min_runs: int) -> str | None:
    normalized = {m: _scores(frame, m, min_runs) for m in claim.against}
    best, best_iqm = None, -np.inf
    for rival, theirs in normalized.items():
        tasks = sorted(set(mine) & set(theirs))
        iqm = aggregate.aggregate_iqm({t: theirs[t] for t in tasks}) if tasks else -np.inf
        if iqm > best_iqm:
            best, best_iqm = rival, iqm
    return best


# ---------------------------------------------------------------------------------------------
# the table


def _comparison(claim: Claim, runs: dict, stream, reps: int) -> dict:
    """Across tasks: the IQM difference (references resampled), P(better), p-values."""
    point, boot = inference.renormalized_replicates(
        runs, inference.iqm_difference_of, reps=reps, seed=stream
    )
    d = inference.percentile_interval(point, boot)
    xs = {t: r.normalized()[0] for t, r in runs.items()}
    ys = {t: r.normalized()[1] for t, r in runs.items()}
    p = aggregate.probability_of_improvement_interval(xs, ys, reps=reps, seed=stream)
    threshold = -claim.margin if claim.kind == "not worse" else 0.0
    p_for, p_against = inference.p_values(boot, threshold)
    return {
        "threshold": threshold,
        "diff": d.point,
        "diff_lo": d.low,
        "diff_hi": d.high,
        "p_improve": p.point,
        "p_lo": p.low,
        "p_hi": p.high,
        "n_tasks": len(runs),
        "p_for": p_for,
        "p_against": p_against,
        "verdict": verdict(claim.kind, d.point, d.low, d.high, p.low, p.high, claim.margin),
    }


def _per_task(claim, test_set, method, rivals_runs, reps, seed) -> tuple[list[dict], dict]:
    """Per task and comparator: the difference of mean normalised scores with its interval
    and verdict; and the claim's per-task summary."""
    rows = []
    for rival, runs in rivals_runs.items():
        for task, r in runs.items():
            stream = aggregate._stream(seed, "task", claim.name, test_set, method, rival, task)
            point, boot = inference.renormalized_replicates(
                {task: r}, inference.mean_difference_of, reps=reps, seed=stream
            )
            d = inference.percentile_interval(point, boot)
            v = verdict(claim.kind, d.point, d.low, d.high, np.nan, np.nan, claim.margin)
            rows.append(
                {"claim": claim.name, "test_set": test_set, "method": method, "task": task,
                 "comparator": rival, "diff": d.point, "diff_lo": d.low, "diff_hi": d.high,
                 "n_x": r.x.size, "n_y": r.y.size, "verdict": v}
            )  # fmt: skip
    frame = pd.DataFrame(rows, columns=list(PER_TASK_COLUMNS))
    tasks = sorted(set(frame.task))
    threshold = -claim.margin if claim.kind == "not worse" else 0.0
    holding = sum(bool((frame[frame.task == t].verdict == "supported").all()) for t in tasks)
    against = sum(bool((frame[frame.task == t].verdict == "contradicted").any()) for t in tasks)
    favour = sum(bool((frame[frame.task == t]["diff"] > threshold).all()) for t in tasks)
    n = len(tasks)
    needed = n if claim.per_task == "each" else int(np.floor(n * MOST)) + 1
    if claim.per_task in ("each", "most") and n:
        if holding >= needed:
            summary = "supported"
        elif n - against < needed:
            summary = "contradicted"
        else:
            summary = "inconclusive" if favour >= needed else "not supported"
    else:
        summary, needed = "", np.nan
    counts = "; ".join(
        f"{method_label(rival)} {int((g['diff'] > threshold).sum())}/{len(g)}"
        for rival, g in frame.groupby("comparator", sort=False)
    )
    return rows, {
        "tasks_holding": holding,
        "tasks_needed": needed,
        "per_task_verdict": summary,
        "per_task_counts": counts,
    }


def _k_effect_rows(
    report: Report, claim: Claim, reps: int, seed: int, per_seed: bool = False
) -> list[dict]:
    """Per test set, method and consecutive pair of ks: the ART slope with its interval, the
    returns pooled over seeds before they are grouped (the declared test), or (``per_seed``)
    each seed's returns grouped on their own (the sensitivity analysis)."""
    rows = []
    planned = getattr(report, "planned", None)
    if planned is None or claim.task not in set(planned.task):
        return rows
    for test_set in claim.test_sets or tuple(report.test_sets):
        for method in claim.methods:
            per_k = {}
            for k in claim.ks:
                runs = []
                for d in trial_dirs(report, method, claim.task, float(k)):
                    ev = pd.read_csv(d / EVAL)
                    if "test_set" in ev:
                        ev = ev[ev.test_set == test_set]
                    if len(ev) >= claim.groups:
                        runs.append(ev["return"].to_numpy(float))
                if len(runs) >= 2:
                    per_k[k] = runs
            present = [k for k in claim.ks if k in per_k]
            for a, b in zip(present[:-1], present[1:]):
                stream = aggregate._stream(seed, "k", claim.name, test_set, method, f"{a}-{b}")

                def compute(n, a=a, b=b, stream=stream, test_set=test_set, method=method,
                            per_k=per_k):  # fmt: skip
                    point, boot = inference.art_slope_replicates(
                        per_k[a], per_k[b], claim.groups, reps=n, seed=stream, per_seed=per_seed
                    )
                    d = inference.percentile_interval(point, boot)
                    # the claim: the slope lies below 0 (flip the sign to read it as "better")
                    p_above_0, p_below_0 = inference.p_values(boot, 0.0)
                    v = verdict("better", -d.point, -d.high, -d.low, np.nan, np.nan)
                    return {"claim": claim.name, "kind": claim.kind, "test_set": test_set,
                     "metric": "ART slope", "method": method, "comparator": f"k={a:g}",
                     "role": f"k {a:g} → {b:g}" + (", per seed" if per_seed else ""),
                     "threshold": 0.0, "diff": d.point,
                     "diff_lo": d.low, "diff_hi": d.high, "p_improve": np.nan, "p_lo": np.nan,
                     "p_hi": np.nan, "n_tasks": 1, "p_for": p_below_0, "p_against": p_above_0,
                     "verdict": v, "tasks_holding": np.nan, "tasks_needed": np.nan,
                     "per_task_verdict": "",
                     "per_task_counts": f"{len(per_k[a])} and {len(per_k[b])} seeds"}  # fmt: skip

                rows.append({**compute(reps), "_refine": compute})
    return rows


def _early_report(report: Report, claim: Claim, root, references: References | None, reps, seed,
                  build=None):  # fmt: skip
    """The ``early_suite`` store's report on the same tasks (by ``build``, the report's own
    builder), or None where it is absent."""
    from pathlib import Path

    if build is None or root is None or not (Path(root) / str(claim.early_suite)).is_dir():
        return None
    # the same references, without the claims (the early store's report assesses none)
    refs = None if references is None else References(references.low, references.high,
                                                       references.tasks)  # fmt: skip
    return build(
        root, claim.early_suite, seed=seed, n_resamples=reps, references=refs,
        tasks=list(report.tasks),
    )  # fmt: skip


def _seeds_of(report: Report) -> set[int]:
    p = report.planned
    return set(p[p.status == "done"].seed.astype(int)) if "seed" in p else set()


def _curve_runs(report: Report, claim: Claim, method: str, rival: str) -> tuple[dict, dict]:
    """Per task, the held-out curve's normalised ``(late, early)`` runs of method and rival:
    :class:`~robench.stats.inference.TaskRuns` at the last point and at ``claim.early``."""
    from robench.report.learning_curves import points

    late, early = {}, {}
    table = getattr(report, "references", None)
    if table is None or table.empty:
        return late, early
    refs = table[(table.test_set == report.test_sets[0]) & (table.metric == claim.metric)]
    if "used" in refs:
        refs = refs[refs.used.astype(bool)]
    for row in refs.itertuples():
        sides = []
        for name in (method, rival):
            k = nearest_k(report, name, row.task, _metric_k(claim.metric))
            frame = points(report, name, row.task, k, claim.metric)
            if frame.empty:
                break
            top = frame.share.max()
            at = frame.share.unique()[np.argmin(np.abs(frame.share.unique() - claim.early * top))]
            by_trial = frame.set_index(["trial_id", "share"])["value"]
            trials = sorted(set(frame.trial_id))
            end = np.array([by_trial.get((t, top), np.nan) for t in trials], float)
            mid = np.array([by_trial.get((t, at), np.nan) for t in trials], float)
            keep = np.isfinite(end) & np.isfinite(mid)
            sides.append((end[keep], mid[keep]))
        if len(sides) < 2 or min(s[0].size for s in sides) < 2:
            continue
        low, high = inference.Reference(float(row.low)), inference.Reference(float(row.high))
        late[row.task] = inference.TaskRuns(sides[0][0], sides[1][0], low, high)
        early[row.task] = inference.TaskRuns(sides[0][1], sides[1][1], low, high)
    return late, early


def _metric_k(metric: str) -> float:
    from robench.stats.registry import metric as registered

    return registered(metric).train_k


def _change_row(claim, test_set, method, rival, role, late, early, streams, reps) -> dict:
    """A budget-effect row: the change of the IQM difference from ``early`` to ``late``."""
    p_late, b_late = inference.renormalized_replicates(
        late, inference.iqm_difference_of, reps=reps, seed=streams[0]
    )
    p_early, b_early = inference.renormalized_replicates(
        early, inference.iqm_difference_of, reps=reps, seed=streams[1]
    )
    d = inference.percentile_interval(p_late - p_early, b_late - b_early)
    p_for, p_against = inference.p_values(b_late - b_early, 0.0)
    return {
        "claim": claim.name, "kind": claim.kind, "test_set": test_set, "metric": claim.metric,
        "method": method, "comparator": rival, "role": role, "threshold": 0.0,
        "diff": d.point, "diff_lo": d.low, "diff_hi": d.high, "p_improve": np.nan,
        "p_lo": np.nan, "p_hi": np.nan, "n_tasks": len(late), "p_for": p_for,
        "p_against": p_against,
        "verdict": verdict("better", d.point, d.low, d.high, np.nan, np.nan),
        "tasks_holding": np.nan, "tasks_needed": np.nan, "per_task_verdict": "",
        "per_task_counts": f"at {p_early:+.2f}, then {p_late:+.2f}",
    }  # fmt: skip


def _budget_effect_rows(report, claim, references, root, reps, seed, min_runs,
                        build=None) -> list[dict]:  # fmt: skip
    """Per method and comparator: the change with the budget on the held-out curve, and per
    test set against the early store's trials of the same seeds."""
    rows = []
    share = _share_words(float(claim.early))
    for method in claim.methods:
        for rival in claim.against:
            late, early = _curve_runs(report, claim, method, rival)
            if late:
                stream = aggregate._stream(seed, "budget", claim.name, method, rival)
                # one stream: the same seeds resampled at both points
                args = (claim, "held-out", method, rival, f"held-out {share} → end", late, early,
                        (stream, stream))  # fmt: skip
                rows.append({**_change_row(*args, reps), "_refine": partial(_change_row, *args)})
    before = _early_report(report, claim, root, references, reps, seed, build)
    if before is None or before.normalized.empty:
        return rows
    seeds = _seeds_of(report)
    for test_set in claim.test_sets or tuple(report.test_sets):
        frame = _frame(report, test_set, claim.metric)
        then = _frame(before, test_set, claim.metric)
        then = then[then.seed.astype(int).isin(seeds)] if "seed" in then else then
        if frame.empty or then.empty:
            continue
        for method in claim.methods:
            for rival in claim.against:
                late = _task_runs(
                    _raw(frame, method, min_runs), _raw(frame, rival, min_runs),
                    _references(report, references, frame, test_set, claim.metric, method,
                                rival),
                )  # fmt: skip
                early = _task_runs(
                    _raw(then, method, min_runs), _raw(then, rival, min_runs),
                    _references(before, references, then, test_set, claim.metric, method,
                                rival),
                )  # fmt: skip
                tasks = sorted(set(late) & set(early))
                if not tasks:
                    continue
                streams = (
                    aggregate._stream(seed, "budget", claim.name, test_set, method, rival),
                    aggregate._stream(seed, "budget-early", claim.name, test_set, method, rival),
                )
                late = {t: late[t] for t in tasks}
                early = {t: early[t] for t in tasks}
                args = (claim, test_set, method, rival, f"vs {claim.early_suite}", late, early,
                        streams)  # fmt: skip
                rows.append({**_change_row(*args, reps), "_refine": partial(_change_row, *args)})
    return rows


def _share_words(share: float) -> str:
    """``1/8`` for 0.125, else the share as a percentage."""
    from fractions import Fraction

    f = Fraction(share).limit_denominator(64)
    return f"{f.numerator}/{f.denominator}" if abs(float(f) - share) < 1e-9 else f"{share:.0%}"


FINE_REPS = 20_000
"""Replicates a row is drawn again with when a p-value of it lies at the floor of the first
draw: at 2,000, ``1/2001`` is the smallest p-value a bootstrap can give, and Holm's
multiplier of that floor decided verdicts (one row changed verdict between bootstrap seeds)."""


def _resolve(rows: list[dict], reps: int, redraw: bool = True) -> None:
    """Draw again, with :data:`FINE_REPS` (or ten times ``reps``, whichever is more), every row
    whose smaller p-value lies at the floor ``1/(reps + 1)`` (none when ``redraw`` is False);
    ``reps`` records each row's draw."""
    fine = max(FINE_REPS, 10 * reps)
    floor = 1.0 / (reps + 1)
    for row in rows:
        refine = row.pop("_refine", None)
        row["reps"] = reps
        low = min(row.get("p_for", np.nan), row.get("p_against", np.nan))
        if redraw and refine is not None and np.isfinite(low) and low <= floor * (1 + 1e-9):
            row.update(refine(fine))
            row["reps"] = fine


def assess_claims(
    report: Report,
    claims: Sequence[Claim],
    *,
    references: References | None = None,
    reps: int = 2000,
    seed: int = 0,
    min_runs: int = 2,
    root=None,
    resolve: bool = True,
    build=None,
) -> pd.DataFrame:
    """One row per claim, test set, claimant method and comparator role
    (:data:`CLAIM_COLUMNS`), with Holm's correction over all of them; the per-task rows in
    ``.attrs["per_task"]`` (:data:`PER_TASK_COLUMNS`).

    A task enters a comparison when both sides have at least ``min_runs`` runs on it (a
    bootstrap of one run has no spread and would give a zero-width interval); a method or
    comparator without such a task gives no row. With ``references`` (the suite's), a
    reference that is a method's mean has its runs resampled in every replicate; without, the
    report's normalised scores are taken as given. Intervals are 95%, from ``reps``
    stratified-bootstrap replicates seeded per row (the same store gives the same table).
    ``root``: the results folder, where a ``budget effect`` finds its ``early_suite``.
    ``build``: the report's builder (``build_report``, passed in), for an ``early_suite``.
    ``resolve``: draw a row again with :data:`FINE_REPS` where a p-value of it lies at the
    first draw's floor (False: every row as first drawn, to show what the redraw changed)."""
    if min_runs < 1:
        raise ValueError(f"min_runs must be >= 1, got {min_runs}")
    rows: list[dict] = []
    per_task: list[dict] = []
    per_seed: list[dict] = []  # the k effect's sensitivity analysis, outside Holm's family
    for claim in claims:
        if claim.kind == "k effect":
            rows += _k_effect_rows(report, claim, reps, seed)
            per_seed += _k_effect_rows(report, claim, reps, seed, per_seed=True)
            continue
        if claim.kind == "budget effect":
            rows += _budget_effect_rows(report, claim, references, root, reps, seed, min_runs,
                                        build)  # fmt: skip
            continue
        chosen = None
        if claim.comparator == "strongest" and claim.select == "validation":
            chosen = _validation_strongest(report, claim)
        for test_set in claim.test_sets or tuple(report.test_sets):
            frame = _frame(report, test_set, claim.metric)
            if frame.empty:
                continue
            for method in claim.methods:
                mine = _raw(frame, method, min_runs)
                if not mine:
                    continue
                if claim.comparator != "strongest":
                    roles = [(claim.comparator, "declared")]
                elif chosen is not None:
                    roles = [(chosen, "strongest (validation)")]
                else:
                    best = _test_strongest(frame, claim, _scores(frame, method, min_runs),
                                           min_runs)  # fmt: skip
                    roles = [(best, "strongest (test)")] if best else []
                if claim.fixed and roles and claim.fixed != roles[0][0]:
                    roles.append((claim.fixed, "fixed"))
                rivals_runs = {}
                for rival in claim.against:
                    theirs = _raw(frame, rival, min_runs)
                    ends = _references(report, references, frame, test_set, claim.metric,
                                       method, rival)  # fmt: skip
                    runs = _task_runs(mine, theirs, ends)
                    if runs:
                        rivals_runs[rival] = runs
                summary = {"tasks_holding": np.nan, "tasks_needed": np.nan,
                           "per_task_verdict": "", "per_task_counts": ""}  # fmt: skip
                if claim.per_task:
                    wanted = {r: v for r, v in rivals_runs.items() if r in claim.rivals}
                    more, summary = _per_task(claim, test_set, method, wanted, reps, seed)
                    per_task += more
                for rival, role in roles:
                    runs = rivals_runs.get(rival)
                    if not runs:
                        continue
                    stream = aggregate._stream(seed, "claim", claim.metric, test_set, method,
                                               rival)  # fmt: skip
                    rows.append(
                        {"claim": claim.name, "kind": claim.kind, "test_set": test_set,
                         "metric": claim.metric, "method": method, "comparator": rival,
                         "role": role, **_comparison(claim, runs, stream, reps), **summary,
                         "_refine": partial(_comparison, claim, runs, stream)}
                    )  # fmt: skip
    _resolve(rows, reps, redraw=resolve)
    for row in per_seed:  # outside the family: as drawn
        row.pop("_refine", None)
        row["reps"] = reps
    table = pd.DataFrame(rows, columns=list(CLAIM_COLUMNS))
    if not table.empty:
        table["p_for_holm"] = inference.holm(table["p_for"].to_numpy(float))
        table["p_against_holm"] = inference.holm(table["p_against"].to_numpy(float))
        table["verdict_holm"] = [
            holm_verdict(v, a, b)
            for v, a, b in zip(table.verdict, table.p_for_holm, table.p_against_holm)
        ]
    table.attrs["per_task"] = pd.DataFrame(per_task, columns=list(PER_TASK_COLUMNS))
    table.attrs["k_effect_per_seed"] = pd.DataFrame(per_seed, columns=list(CLAIM_COLUMNS))
    return table


def claims_coverage(
    report: Report, claims: Sequence[Claim], *, sims: int = 200, reps: int = 500, seed: int = 0
) -> dict[str, float | int]:
    """The coverage of the nominal 95% intervals at the store's number of seeds, simulated
    under no difference (:func:`robench.stats.inference.interval_coverage`): each task's pool is the
    normalised scores of the claims' methods and comparators on the in-range test set, each
    method's runs centred on its mean. ``{"across": …, "per_task": …, "seeds": n, "tasks": T}``
    (``{}`` without scores)."""
    metrics = [c.metric for c in claims if c.metric]
    names = {m for c in claims for m in (*c.methods, *c.against)}
    n = report.normalized
    if not metrics or n.empty:
        return {}
    frame = n[(n.test_set == report.test_sets[0]) & n.metric.isin(metrics) & n.method.isin(names)]
    if frame.empty:
        return {}
    centred = frame.score - frame.groupby(["metric", "method", "task"]).score.transform("mean")
    pools = {t: centred[frame.task == t].to_numpy(float) for t in sorted(set(frame.task))}
    pools = {t: p[np.isfinite(p)] for t, p in pools.items()}
    pools = {t: p for t, p in pools.items() if p.size >= 2}
    if not pools:
        return {}
    seeds = int(frame.groupby(["metric", "method", "task"]).size().median())
    across = inference.interval_coverage(
        pools, seeds, inference.iqm_difference_of, sims=sims, reps=reps, seed=seed
    )
    per_task = float(np.mean([
        inference.interval_coverage({t: pools[t]}, seeds, inference.mean_difference_of,
                                    sims=sims // 2, reps=reps, seed=seed + 1)
        for t in sorted(pools)
    ]))  # fmt: skip
    return {"across": across, "per_task": per_task, "seeds": seeds, "tasks": len(pools)}
