"""Claims tested against a study: each a comparison of methods on one metric across tasks, with
a verdict worded no stronger than its confidence intervals allow.

A :class:`Claim` says that some methods beat (``kind="better"``) or match (``kind="not worse"``)
a set of comparators on a metric of the report's tables (``E0``, ``E1``, ``E21``, ``worst10``,
UOR methods with their trials at the metric's k, as in the tables). :func:`assess_claims`
measures it on the normalised scores of the statistics across tasks, for each claimant method
against the *strongest* comparator on that test set and metric (the highest IQM):

- the difference of the two IQMs, with its 95% stratified-bootstrap interval (each method's
  runs resampled within each task, independently of the other's);
- the probability that a run of the method beats a run of the comparator (averaged over tasks)
  with its interval.

The verdict (:func:`verdict`) is read off these intervals:

- ``better``: *supported* when both intervals lie above no effect (difference > 0 and
  P(improvement) > 0.5); *contradicted* when both lie below it; otherwise *inconclusive* when
  the point estimate favours the claim and *not supported at this budget* when it does not.
- ``not worse`` (non-inferiority within ``margin`` of normalised score): *supported* when the
  difference's interval lies above ``-margin``; *contradicted* when it lies below ``-margin``;
  otherwise *inconclusive* or *not supported at this budget* as above.

Choosing the strongest comparator on the same data favours the comparator a little; the table
names it. Nothing here knows a method by name: the claims come from the caller.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from robench import aggregate
from robench.report.names import method_label
from robench.report.tables import Report
from robench.study.report_block import Claim

__all__ = [
    "CLAIMS_EXPLANATION",
    "CLAIM_COLUMNS",
    "VERDICTS",
    "Claim",
    "assess_claims",
    "claims_markdown",
    "claims_rows",
    "plot_claims",
    "verdict",
]

VERDICTS = ("supported", "contradicted", "inconclusive", "not supported at this budget")

CLAIM_COLUMNS = (
    "claim",
    "test_set",
    "metric",
    "method",
    "comparator",
    "diff",
    "diff_lo",
    "diff_hi",
    "p_improve",
    "p_lo",
    "p_hi",
    "n_tasks",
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
    """The verdict of one comparison (see the module's docstring for the rule)."""
    if not np.isfinite([diff, diff_lo, diff_hi]).all():
        return "inconclusive"
    if kind == "better":
        if diff_lo > 0 and p_lo > 0.5:
            return "supported"
        if diff_hi < 0 and p_hi < 0.5:
            return "contradicted"
        return "inconclusive" if diff > 0 else "not supported at this budget"
    if kind == "not worse":
        if diff_lo > -margin:
            return "supported"
        if diff_hi < -margin:
            return "contradicted"
        return "inconclusive" if diff > -margin else "not supported at this budget"
    raise ValueError(f"kind must be 'better' or 'not worse', got {kind!r}")


def _scores(frame: pd.DataFrame, method: str, min_runs: int) -> dict[str, np.ndarray]:
    rows = frame[frame.method == method]
    out = {t: g["score"].to_numpy(float) for t, g in rows.groupby("task", sort=True)}
    return {t: v for t, v in out.items() if len(v) >= min_runs}


def _common(x: dict, y: dict) -> tuple[dict, dict]:
    tasks = sorted(set(x) & set(y))
    return {t: x[t] for t in tasks}, {t: y[t] for t in tasks}


def assess_claims(
    report: Report,
    claims: Sequence[Claim],
    *,
    reps: int = 2000,
    seed: int = 0,
    min_runs: int = 2,
) -> pd.DataFrame:
    """One row per claim, test set and claimant method (:data:`CLAIM_COLUMNS`), from the
    report's normalised scores (its statistics across tasks). A task enters a comparison when
    both sides have at least ``min_runs`` runs on it (a bootstrap of one run has no spread and
    would give a zero-width interval); a method or comparator without such a task gives no
    row. Intervals are 95%, from ``reps`` stratified-bootstrap replicates seeded per row (the
    same store gives the same table)."""
    if min_runs < 1:
        raise ValueError(f"min_runs must be >= 1, got {min_runs}")
    normalised = report.normalised
    rows = []
    for claim in claims:
        sets = claim.test_sets or tuple(report.test_sets)
        for test_set in sets:
            frame = normalised[
                (normalised.test_set == test_set) & (normalised.metric == claim.metric)
            ]
            if frame.empty:
                continue
            rivals = {m: _scores(frame, m, min_runs) for m in claim.against}
            rivals = {m: s for m, s in rivals.items() if s}
            if not rivals:
                continue
            for method in claim.methods:
                mine = _scores(frame, method, min_runs)
                if not mine:
                    continue
                # the strongest comparator on the tasks this method has
                best, best_iqm = None, -np.inf
                for rival, theirs in rivals.items():
                    _, y = _common(mine, theirs)
                    iqm = aggregate.aggregate_iqm(y) if y else -np.inf
                    if iqm > best_iqm:
                        best, best_iqm = rival, iqm
                if best is None:
                    continue
                x, y = _common(mine, rivals[best])
                stream = aggregate._stream(seed, "claim", claim.metric, test_set, method, best)
                d = aggregate.iqm_difference_interval(x, y, reps=reps, seed=stream)
                p = aggregate.probability_of_improvement_interval(x, y, reps=reps, seed=stream)
                rows.append(
                    {
                        "claim": claim.name,
                        "test_set": test_set,
                        "metric": claim.metric,
                        "method": method,
                        "comparator": best,
                        "diff": d.point,
                        "diff_lo": d.low,
                        "diff_hi": d.high,
                        "p_improve": p.point,
                        "p_lo": p.low,
                        "p_hi": p.high,
                        "n_tasks": len(x),
                        "verdict": verdict(
                            claim.kind, d.point, d.low, d.high, p.low, p.high, claim.margin
                        ),
                    }
                )
    return pd.DataFrame(rows, columns=list(CLAIM_COLUMNS))


CLAIMS_EXPLANATION = (
    "Each claim of the suite's report.claims, per test set and method, against the strongest "
    "of its comparators (the highest IQM): the IQM difference of normalised scores and "
    "P(better), each with its 95% stratified-bootstrap CI, on the tasks where both sides have "
    "two runs. Supported / contradicted: both intervals on one side of no effect (for "
    "'not worse': the difference's interval above / below minus the margin); otherwise "
    "inconclusive (the point favours the claim) or not supported at this budget."
)


def claims_rows(report: Report) -> tuple[list[str], list[list[str]]]:
    """The claims table (:attr:`Report.claims`) as rows."""
    header = ["claim", "set", "method", "against", "IQM diff [95% CI]", "P(better)", "verdict"]
    body = [
        [
            r.claim,
            r.test_set,
            method_label(r.method),
            method_label(r.comparator),
            f"{r.diff:+.2f} [{r.diff_lo:+.2f}, {r.diff_hi:+.2f}]",
            f"{r.p_improve:.2f} [{r.p_lo:.2f}, {r.p_hi:.2f}]",
            r.verdict,
        ]
        for r in report.claims.itertuples()
    ]
    return header, body


def claims_markdown(report: Report, level: str = "##") -> str:
    """The claims section as Markdown ("" when the suite declares none)."""
    if report.claims.empty:
        return ""
    from robench.report.render import _md_table  # render imports this module when it renders

    return "\n".join(
        [f"{level} Claims", "", CLAIMS_EXPLANATION, "", _md_table(*claims_rows(report)), ""]
    )


VERDICT_COLORS = {
    "supported": "tab:green",
    "contradicted": "tab:red",
    "inconclusive": "tab:grey",
    "not supported at this budget": "tab:orange",
}


def plot_claims(table: pd.DataFrame, out, *, labels=None, margins=None, title: str | None = None):
    """The claims table as a forest plot: per row, the IQM difference with its 95% interval,
    coloured by verdict, a solid line at no difference and a dotted one at each non-inferiority
    margin.

    Args:
        table: :func:`assess_claims`' result (one row per claim, test set and method).
        out: Path of the PNG.
        labels: ``{method: label}`` for the row names (the method's name when absent).
        margins: ``{claim name: margin}`` of the ``not worse`` claims, drawn at ``-margin``.
        title: Figure title.

    Returns:
        ``Path(out)``, or None (and no file) for an empty table.
    """
    from pathlib import Path

    from robench.report.plots import _plt

    if table.empty:
        return None
    labels = labels or {}
    plt = _plt()
    n = len(table)
    fig, ax = plt.subplots(figsize=(8.0, 1.4 + 0.42 * n), dpi=100, layout="constrained")
    y = np.arange(n)[::-1]
    for yi, r in zip(y, table.itertuples()):
        color = VERDICT_COLORS.get(r.verdict, "black")
        ax.hlines(yi, r.diff_lo, r.diff_hi, color=color, lw=3, alpha=0.7)
        ax.plot([r.diff], [yi], "o", color=color, markersize=5)
        margin = (margins or {}).get(r.claim)
        if margin:
            ax.vlines(-margin, yi - 0.4, yi + 0.4, color="grey", ls=":", lw=1)
    ax.axvline(0.0, color="black", lw=0.8)
    names = [
        f"{labels.get(r.method, r.method)} vs {labels.get(r.comparator, r.comparator)}: "
        f"{r.claim} ({r.test_set})"
        for r in table.itertuples()
    ]
    ax.set_yticks(y, names, fontsize=8)
    ax.set_xlabel("IQM difference of normalised scores (95% CI); > 0 favours the claim")
    handles = [
        plt.Line2D([], [], color=c, lw=3, label=v)
        for v, c in VERDICT_COLORS.items()
        if v in set(table["verdict"])
    ]
    ax.legend(handles=handles, fontsize=8, loc="best")
    ax.set_title(title or "The claims, across tasks")
    fig.savefig(out)
    plt.close(fig)
    return Path(out)
