"""The claims table's views: rows for the terminal, Markdown and HTML reports (one table per
claim, its sentence above it), the per-task rows, the coverage sentence and the forest plot.
The assessment is :mod:`robench.report.claims`, which never imports this module (computing and
rendering live apart)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from robench.report.formats import md_table, print_fitted, pyplot
from robench.report.names import method_label, task_label
from robench.report.tables import Report
from robench.words import plural

__all__ = [
    "CLAIMS_EXPLANATION",
    "PER_SEED_EXPLANATION",
    "claim_tables",
    "claims_markdown",
    "claims_rows",
    "coverage_sentence",
    "per_seed_rows",
    "per_task_rows",
    "plot_claims",
    "print_claims",
]


CLAIMS_EXPLANATION = (
    "Each claim of the suite's report.claims, per test set and method: the IQM difference of "
    "normalised scores against the comparator across tasks, with its 95% stratified-bootstrap "
    "CI (the normalising DR-G runs resampled too), and P(better). The comparator is the "
    "claim's own, or the strongest baseline picked by the rule in the 'against' column "
    "(validation: the held-out curves), with the fixed one beside it. Supported / "
    "contradicted: both intervals on one side of no effect (not worse: the difference's "
    "interval above / below minus the margin); otherwise inconclusive (the point favours the "
    "claim) or not supported. Holm: the same verdict after Holm's correction over every row. "
    "Per task: the tasks where the claim holds by its interval, of those needed (each: all; "
    "most: more than half). The intervals are nominal; their simulated coverage is below."
)


def _fmt_p(lo: float, hi: float, point: float) -> str:
    if not np.isfinite(point):
        return "–"
    return f"{point:.2f} [{lo:.2f}, {hi:.2f}]"


ROLE_NOTES = {
    "strongest (validation)": "best held-out",
    "strongest (test)": "best on test",
    "fixed": "fixed",
    "declared": "",
}


def _row(r) -> list[str]:
    if r.kind == "k effect":
        against, what = r.role, "slope"
    elif r.kind == "budget effect":  # the role says where the change is measured
        against, what = f"{method_label(r.comparator)} ({r.role})", "Δ"
    else:
        note = ROLE_NOTES.get(r.role, r.role)
        against = method_label(r.comparator) + (f" ({note})" if note else "")
        what = "IQM"
    per_task = ""
    counts = r.per_task_counts if isinstance(r.per_task_counts, str) else ""
    if r.kind == "budget effect":
        per_task = f"difference {counts}" if counts else ""
    elif r.kind != "k effect" and counts:
        per_task = f"point favours vs {counts}"
    if r.per_task_verdict:
        per_task = (
            f"{r.per_task_verdict}: holds on {int(r.tasks_holding)} of "
            f"{plural(int(r.n_tasks), 'task')} (needs {int(r.tasks_needed)}); {per_task}"
        )
    return [
        r.test_set,
        method_label(r.method),
        against,
        f"{what} {r.diff:+.2f} [{r.diff_lo:+.2f}, {r.diff_hi:+.2f}]",
        _fmt_p(r.p_lo, r.p_hi, r.p_improve),
        r.verdict,
        r.verdict_holm,
        per_task,
    ]


CLAIM_HEADER = ["set", "method", "against", "difference [95% CI]", "P(better)", "verdict",
                "Holm", "per task"]  # fmt: skip


def claims_rows(report: Report) -> tuple[list[str], list[list[str]]]:
    """The claims table (:attr:`Report.claims`) as rows, the claim's name first."""
    body = [[r.claim, *_row(r)] for r in report.claims.itertuples()]
    return ["claim", *CLAIM_HEADER], body


def claim_tables(report: Report) -> list[tuple[str, str, list[str], list[list[str]]]]:
    """One table per claim: ``(name, its sentence and source or "", header, rows)``, in the
    order declared (a table a claim reads at 80 columns, its long name as the title)."""
    quotes = report.claims.attrs.get("quotes", {})
    out = []
    for name, rows in report.claims.groupby("claim", sort=False):
        quote, source = quotes.get(name, ("", ""))
        said = f"“{quote}” ({source})" if quote else ""
        out.append((name, said, list(CLAIM_HEADER), [_row(r) for r in rows.itertuples()]))
    return out


def print_claims(report: Report, console, full: bool = True) -> None:
    """The claims section on a rich console: a table per claim under its sentence, fitted to
    the console's width, the coverage sentence, and (``full``) the per-task rows."""
    console.rule("[bold]Claims[/]")
    console.print(CLAIMS_EXPLANATION, highlight=False)
    for name, said, header, body in claim_tables(report):
        if said:
            console.print(f"[dim]{said}[/]", highlight=False)
        print_fitted(console, header, body, name, keys=2)
    coverage = report.claims.attrs.get("coverage")
    if coverage:
        console.print(coverage_sentence(coverage), highlight=False)
    header, body = per_task_rows(report)
    if body and full:
        print_fitted(console, header, body, "Claims per task", keys=4)
    header, body = per_seed_rows(report)
    if body and full:
        console.print(PER_SEED_EXPLANATION, highlight=False)
        print_fitted(console, header, body, "The effect of k, each seed grouped on its own",
                     keys=3)  # fmt: skip


def per_task_rows(report: Report) -> tuple[list[str], list[list[str]]]:
    """The per-task comparisons behind the claims' per-task part, as rows: one per claim, test
    set, method and task, a column per comparator (the difference of mean normalised scores
    with its 95% CI, and its verdict)."""
    frame = report.claims.attrs.get("per_task") if not report.claims.empty else None
    if frame is None or frame.empty:
        return ["claim", "set", "method", "task"], []
    rivals = list(dict.fromkeys(frame.comparator))
    header = ["claim", "set", "method", "task", *(f"vs {method_label(r)}" for r in rivals)]
    body = []
    for (claim, test_set, method, task), g in frame.groupby(
        ["claim", "test_set", "method", "task"], sort=False
    ):
        by = {r.comparator: r for r in g.itertuples()}
        cells = [
            f"{by[r].diff:+.2f} [{by[r].diff_lo:+.2f}, {by[r].diff_hi:+.2f}] {by[r].verdict}"
            if r in by
            else ""
            for r in rivals
        ]
        body.append([claim, test_set, method_label(method), task_label(task), *cells])
    return header, body


def claims_markdown(report: Report, level: str = "##") -> str:
    """The claims section as Markdown ("" when the suite declares none): the paper's sentences,
    the table, the per-task counts behind it and the intervals' simulated coverage."""
    if report.claims.empty:
        return ""
    out = [f"{level} Claims", "", CLAIMS_EXPLANATION, ""]
    for name, said, header, body in claim_tables(report):
        out += [f"**{name}**" + (f": {said}" if said else ""), "", md_table(header, body), ""]
    coverage = report.claims.attrs.get("coverage") or {}
    if coverage:
        out += [coverage_sentence(coverage), ""]
    header, body = per_task_rows(report)
    if body:
        out += [f"{level}# Claims per task", "", md_table(header, body), ""]
    header, body = per_seed_rows(report)
    if body:
        out += [f"{level}# The effect of k with each seed grouped on its own", "",
                PER_SEED_EXPLANATION, "", md_table(header, body), ""]  # fmt: skip
    return "\n".join(out)


PER_SEED_EXPLANATION = (
    "A sensitivity analysis of the k-effect claim, outside Holm's family: the declared test "
    "pools every seed's test returns before it sorts them into groups, so when a task's seeds "
    "are bimodal the low groups hold mostly the poor seeds' trajectories. Here each seed's "
    "returns are grouped on their own and the group means averaged over seeds; the "
    "bootstrap resamples seeds as before."
)


def per_seed_rows(report: Report) -> tuple[list[str], list[list[str]]]:
    """The k effect's per-seed sensitivity rows beside the declared, pooled ones."""
    per_seed = report.claims.attrs.get("k_effect_per_seed")
    if per_seed is None or per_seed.empty:
        return [], []
    pooled = report.claims[report.claims["kind"] == "k effect"]
    header = ["set", "method", "ks", "pooled slope [95% CI]", "verdict", "per seed [95% CI]",
              "verdict"]  # fmt: skip
    body = []
    for r in per_seed.itertuples():
        role = r.role.removesuffix(", per seed")
        hit = pooled[(pooled.test_set == r.test_set) & (pooled.method == r.method)
                     & (pooled.role == role)]  # fmt: skip
        p = hit.iloc[0] if len(hit) else None
        body.append([
            r.test_set, method_label(r.method), role.removeprefix("k "),
            "–" if p is None else f"{p['diff']:+.3f} [{p['diff_lo']:+.3f}, {p['diff_hi']:+.3f}]",
            "–" if p is None else p["verdict"],
            f"{r.diff:+.3f} [{r.diff_lo:+.3f}, {r.diff_hi:+.3f}]", r.verdict,
        ])  # fmt: skip
    return header, body


def coverage_sentence(coverage: dict) -> str:
    """One sentence on the intervals' simulated coverage (:func:`claims_coverage`)."""
    tasks = plural(int(coverage["tasks"]), "task")
    return (
        f"The intervals are nominal. At {coverage['seeds']} seeds a side, simulated under no "
        f"difference from the store's own scores, the 95% interval of the IQM difference across "
        f"{tasks} held the truth in {coverage['across']:.0%} of the simulations, and a per-task "
        f"interval in {coverage['per_task']:.0%}."
    )


VERDICT_COLORS = {
    "supported": "tab:green",
    "contradicted": "tab:red",
    "inconclusive": "tab:grey",
    "not supported": "tab:orange",
}


def plot_claims(table: pd.DataFrame, out, *, labels=None, title: str | None = None):
    """The claims table as a forest plot: per row (method, comparator, metric and test set),
    the IQM difference with its 95% interval, coloured by verdict (a hollow point where Holm's
    correction withdraws it), a solid line at no difference and a dotted one at each
    non-inferiority margin (the row's ``threshold``).

    Args:
        table: :func:`assess_claims`' result (one row per claim, test set and method).
        out: Path of the PNG.
        labels: ``{method: label}`` for the row names (the method's name when absent).
        title: Figure title.

    Returns:
        ``Path(out)``, or None (and no file) for an empty table.
    """
    from pathlib import Path

    table = table[table["kind"] != "k effect"] if "kind" in table else table
    if table.empty:
        return None
    labels = labels or {}
    plt = pyplot()
    n = len(table)
    fig, ax = plt.subplots(figsize=(8.0, 1.6 + 0.36 * n), dpi=100, layout="constrained")
    y = np.arange(n)[::-1]
    holm = table["verdict_holm"] if "verdict_holm" in table else table["verdict"]
    for yi, r, h in zip(y, table.itertuples(), holm):
        color = VERDICT_COLORS.get(r.verdict, "black")
        ax.hlines(yi, r.diff_lo, r.diff_hi, color=color, lw=3, alpha=0.7)
        kept = h == r.verdict  # hollow: Holm's correction withdraws the verdict
        ax.plot([r.diff], [yi], "o", color=color, markersize=6,
                markerfacecolor=color if kept else "white")  # fmt: skip
        if r.threshold < 0:  # a not-worse claim's margin
            ax.vlines(r.threshold, yi - 0.4, yi + 0.4, color="grey", ls=":", lw=1)
    ax.axvline(0.0, color="black", lw=0.8)
    from robench.stats.registry import metric as registered

    names = [
        f"{labels.get(r.method, r.method)} vs {labels.get(r.comparator, r.comparator)}, "
        f"{registered(r.metric).label}, {r.test_set}"
        for r in table.itertuples()
    ]
    ax.set_yticks(y, names, fontsize=8)
    ax.set_xlabel("IQM difference of normalised scores, 95% CI (> 0 favours the claim)")
    handles = [
        plt.Line2D([], [], color=c, lw=3, label=v)
        for v, c in VERDICT_COLORS.items()
        if v in set(table["verdict"])
    ]
    if (holm != table["verdict"]).any():
        handles.append(
            plt.Line2D(
                [],
                [],
                color="grey",
                marker="o",
                markerfacecolor="white",
                lw=0,
                label="withdrawn by Holm",
            )
        )
    ax.legend(handles=handles, fontsize=8, loc="lower left", framealpha=0.9)
    ax.set_title(title or "The claims, across tasks")
    fig.savefig(out)
    plt.close(fig)
    return Path(out)
