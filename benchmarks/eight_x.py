"""The reproduction page's section on the eight-times-budget study (suites/budget-8x.yaml):
its state while it runs and, once every trial has finished, its claims, the gap to DR-G along
the held-out curve per task and the one-sentence answer: does the verdict change with the
budget? (``benchmarks/update_reproduction.py`` renders the page.)"""

from __future__ import annotations

from pathlib import Path

import robench  # noqa: F401  first: it pins the numeric kernels before numpy loads

# isort: split

import pandas as pd

from robench.report import build_report, method_label, task_label
from robench.report.formats import md_table
from robench.report.learning_curves import plot_gap_curves

ROOT = Path(__file__).resolve().parent.parent
EIGHT_X_STORE = ROOT / "results" / "reference" / "budget-8x"
EIGHT_X_SUITE = ROOT / "suites" / "budget-8x.yaml"


def verdict_changes(late: pd.DataFrame, early: pd.DataFrame) -> tuple[int, list[str]]:
    """The rows two claims tables share (same claim, test set, method and comparator) and,
    for each whose verdict after Holm differs, ``"DB-UOR against DR-G on in-range (claim):
    contradicted → inconclusive"``; ``early`` the study at 10⁶, ``late`` at 8 × 10⁶."""
    keys = ["claim", "test_set", "method", "comparator"]
    a, b = late.copy(), early.copy()
    a.attrs, b.attrs = {}, {}
    both = a.set_index(keys).join(b.set_index(keys), rsuffix="_early", how="inner")
    changed = [
        f"{method_label(m)} against {method_label(c)} on {ts} ({claim}): "
        f"{r.verdict_holm_early} → {r.verdict_holm}"
        for (claim, ts, m, c), r in both.iterrows()
        if r.verdict_holm != r.verdict_holm_early
    ]
    return len(both), changed


def budget_answer(late: pd.DataFrame, early: pd.DataFrame) -> str:
    """The page's one-sentence answer: does the verdict change with the budget?"""
    shared, changed = verdict_changes(late, early)
    if not shared:
        return "The two studies share no comparison: the budget's effect on a verdict is unknown."
    if not changed:
        return (
            f"No: all {shared} verdicts after Holm that the two studies share are the same at "
            "8 × 10⁶ env steps as at 10⁶."
        )
    return (
        f"In {len(changed)} of the {shared} verdicts after Holm the two studies share, yes: "
        + "; ".join(changed)
        + ". The others are the same at both budgets."
    )


def eight_x_block(main_report, figures: Path | None) -> tuple[str, dict[str, str]]:
    """The eight-times-budget study: its state while it runs; once every trial has finished,
    its claims, the gap to DR-G along the held-out curve per task, and the answer. Its claims
    are judged only then, as they were declared."""
    facts = {"eight_x_answer": "No answer yet: the study is running."}
    planned = planned_trials(EIGHT_X_SUITE) if EIGHT_X_SUITE.exists() else 0
    if not EIGHT_X_STORE.is_dir():
        return f"Not started: 0 of {planned} trials done.", facts
    report = build_report(EIGHT_X_STORE)
    done = report.planned[report.planned.status == "done"]
    by_task = ", ".join(
        f"{task_label(t)} {int((done.task == t).sum())} of {int((report.planned.task == t).sum())}"
        for t in report.tasks
    )
    prov = report.provenance
    cores = [c for c in prov.get("core_versions", {}) if c != "unknown"]
    sets = [e for e in prov.get("environments", {}) if e != "unrecorded"]
    on = (
        f"on core {cores[0]} under {sets[0]}"
        if len(cores) == 1 and len(sets) == 1
        else f"on {len(cores)} core versions and {len(sets)} sets of versions and platforms"
    )
    if len(done) < planned:
        return (
            f"In progress: {len(done)} of {planned} trials done ({by_task}), {on}. Its claims "
            "are judged when every trial has finished, as they were declared; no number of it "
            "is shown before.",
            facts,
        )
    parts = [f"Complete: {len(done)} of {planned} trials ({by_task}), {on}.", ""]
    from robench.report.claims_render import claim_tables

    for name, said, header, body in claim_tables(report):
        parts += [f"#### {name}", ""] + ([f"> {said}", ""] if said else [])
        parts += [md_table(header, body), ""]
    for task in report.tasks:
        name = f"budget-8x-gap-{task}.png"
        if figures is not None and plot_gap_curves(report, task, figures / name):
            parts += [f"![gap to DR-G along the held-out curve, {task_label(task)}]"
                      f"(reproduction/{name})", ""]  # fmt: skip
    facts["eight_x_answer"] = budget_answer(report.claims, main_report.claims)
    return "\n".join(parts).strip(), facts


def planned_trials(suite_file: Path) -> int:
    """How many trials the suite file plans."""
    from robench.study.suite import load_suite

    return len(load_suite(suite_file).trials)
