"""The reproduction page's section on the eight-times-budget study (suites/budget-8x.yaml):
its state while it runs and, once every trial has finished, its claims, the gap to DR-G along
the held-out curve per task and the one-sentence answer: does the verdict change with the
budget? And the worst case over the box of every trial, a descriptive section beside it
(``python benchmarks/eight_x.py worst`` evaluates the finished trials; resumable).
(``benchmarks/update_reproduction.py`` renders the page.)"""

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
COMMITTED_FIGURES = ROOT / "docs" / "reproduction"
EARLY_STORE = ROOT / "results" / "reference" / "reduced-2"  # the same design at 10⁶ env steps
WORST_PROTOCOL = ("--mesh", "10", "--search", "200", "--sampler", "cmaes",
                  "--worst-episodes", "1", "--fresh", "10", "--worst-seed", "0")  # fmt: skip
"""The worst case over the box of every trial, fixed before the first was evaluated: the
minimum over a 10 × 10 mesh of the box, and 200 episodes of CMA-ES from the in-range test
set's worst environment, each on common random numbers and re-run on 10 fresh episodes;
every trial's own action rule (the study samples its actions)."""


def verdict_changes(late: pd.DataFrame, early: pd.DataFrame) -> tuple[int, list[str]]:
    """The rows two claims tables share (same claim, test set, method and comparator) and,
    for each whose verdict after Holm differs, ``"DB-UOR against DR-G on in-range (claim):
    contradicted → inconclusive"``; ``early`` the study at 10⁶, ``late`` at 8 × 10⁶."""
    keys = ["claim", "test_set", "method", "comparator"]
    a, b = late.copy(), early.copy()
    a.attrs, b.attrs = {}, {}
    both = a.set_index(keys).join(b.set_index(keys), suffixes=("", "_early"), how="inner")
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


def eight_x_block(figures: Path | None) -> tuple[str, dict[str, str]]:
    """The eight-times-budget study: its state while it runs; once every trial has finished,
    its claims, the gap to DR-G along the held-out curve per task, and the answer (against the
    study at 10⁶ on the same tasks, :data:`SAME_TASKS`). Its claims are judged only then, as
    they were declared."""
    facts = {"eight_x_answer": "No answer yet: the study is running.",
             "eight_x_worst": "Not yet: the study is running."}  # fmt: skip
    planned = planned_trials(EIGHT_X_SUITE) if EIGHT_X_SUITE.exists() else 0
    if not EIGHT_X_STORE.is_dir():
        return f"Not started: 0 of {planned} trials done.", facts
    # the state needs no statistics (and a task whose DR-G trials have not run yet has no
    # normalisation): the claims are computed only for a whole study or a finished task
    report = build_report(EIGHT_X_STORE, aggregate=False)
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
        state = (
            f"In progress: {len(done)} of {planned} trials done ({by_task}), {on}. Its claims "
            "are judged when every trial has finished, as they were declared."
        )
        finished = finished_tasks(report)
        if not finished:
            return state + " No number of it is shown before a task's trials are all done.", facts
        parts, interim = interim_block(finished, figures)
        facts.update(interim)
        return "\n".join([state, "", *parts]).strip(), facts
    report = build_report(EIGHT_X_STORE)
    parts = [f"Complete: {len(done)} of {planned} trials ({by_task}), {on}.", ""]
    parts += _claims_and_gaps(report, figures, heading="#### {}")
    early = build_report(EARLY_STORE, tasks=report.tasks)
    names = " and ".join(task_label(t) for t in report.tasks)
    same = SAME_TASKS.format(tasks=names, all=_planned_tasks(EARLY_STORE))
    facts["eight_x_answer"] = budget_answer(report.claims, early.claims) + " " + same
    facts["eight_x_worst"] = worst_block(report, planned)
    return "\n".join(parts).strip(), facts


SAME_TASKS = (
    "Like for like: the study at 10⁶ is judged here on {tasks} alone, the same tasks and "
    "seeds, its claims computed again over them with Holm over that family; its declared "
    'verdicts, over its {all} tasks, are in "The paper\'s claims, tested" above.'
)
"""How the answer compares the two budgets: a verdict over other tasks would mix the budget's
effect with the tasks'."""


def finished_tasks(report) -> list[str]:
    """The report's tasks whose every planned trial has finished, in its order."""
    p = report.planned
    return [t for t in report.tasks if (p[p.task == t].status == "done").all()]


INTERIM = (
    "{tasks}'s trials are all done, so {its} answer is shown before the study's: an interim "
    "look at {those} alone, added while the study ran, at 25 of its 72 trials (the only look "
    "at its numbers before was a trial of this code on those 25). It changes nothing of the "
    "design: every trial runs, and the declared claims are judged, with Holm over their whole "
    "family, once all have finished. Here 'across tasks' means {those} alone, and Holm's "
    "correction runs over {its} rows alone, a smaller family than the declared one, in this "
    "study and in the study at 10⁶ that the answer compares it with."
)


def interim_block(finished: list[str], figures: Path | None) -> tuple[list[str], dict[str, str]]:
    """The finished tasks' part of a running study: their claims tables, gap figures, answer
    (against the early study on the same tasks) and worst cases, each marked as interim."""
    report = build_report(EIGHT_X_STORE, tasks=finished)
    names = " and ".join(task_label(t) for t in finished)
    one = len(finished) == 1
    parts = [f"#### Interim: {names} alone", "",
             INTERIM.format(tasks=names, its="its" if one else "their",
                            those="that task" if one else "those tasks"), ""]  # fmt: skip
    parts += _claims_and_gaps(report, figures, heading="**{}**")
    early = build_report(EARLY_STORE, tasks=finished)
    planned = len(report.planned)
    return parts, {
        "eight_x_answer": f"No answer yet: the study is running. {names} alone, an interim "
        f"look: {budget_answer(report.claims, early.claims)}",
        "eight_x_worst": worst_block(report, planned, scope=f"{names} "),
    }


def _claims_and_gaps(report, figures: Path | None, heading: str) -> list[str]:
    """A report's claims, a table per claim under its name (``heading`` formats it) and
    sentence, and its tasks' gap figures."""
    from robench.report.claims_render import claim_tables

    parts: list[str] = []
    for name, said, header, body in claim_tables(report):
        parts += [heading.format(name), ""] + ([f"> {said}", ""] if said else [])
        parts += [md_table(header, body), ""]
    for task in report.tasks:
        name = f"budget-8x-gap-{task}.png"
        drawn = (
            plot_gap_curves(report, task, figures / name)
            if figures is not None
            else (COMMITTED_FIGURES / name).exists()  # the page names the figure committed
        )
        if drawn:
            parts += [f"![gap to DR-G along the held-out curve, {task_label(task)}]"
                      f"(reproduction/{name})", ""]  # fmt: skip
    return parts


def worst_block(report, planned: int, scope: str = "") -> str:
    """The worst case over the box (:data:`WORST_PROTOCOL`) of every trial: per task and
    method, the worst found, re-run, beside the in-range worst 10%; which method's worst is
    least bad. Shown once every trial has been evaluated (``scope`` names which trials,
    e.g. ``"Hopper "``, while they are not)."""
    from robench.report.worst_cases import worst_case_table, worst_rows

    table = worst_case_table(report)
    evaluated = int(table["n"].sum() // 2) if not table.empty else 0  # two estimates a trial
    if table.empty or evaluated < planned:
        return (f"{evaluated} of {planned} {scope}trials evaluated so far "
                "(`python benchmarks/eight_x.py worst`); shown once every trial is.")  # fmt: skip
    header, body = worst_rows(table)
    lines = []
    for task in report.tasks:
        ours = table[table.task == task]
        least = "; ".join(_least_bad(ours[ours.how == how], how) for how in ("search", "mesh"))
        search = ours[ours.how == "search"]
        ratio = (search["fresh"] / search["worst10"]).agg(["min", "max"])
        lines.append(
            f"{task_label(task)}: {least}. The worst found by the search, re-run, is "
            f"{ratio['min']:.2f} to {ratio['max']:.2f} times the in-range worst 10%."
        )
    return " ".join(lines) + "\n\n" + md_table(header, body)  # the table a paragraph of its own


def _least_bad(rows: pd.DataFrame, how: str) -> str:
    """Which method's worst case (one estimate, ``how``) is least bad, and whether the 95%
    intervals over seeds separate it from the next."""

    def name(r) -> str:
        return method_label(r.method) + ("" if pd.isna(r.train_k) else f" (k = {r.train_k:g})")

    ranked = rows.sort_values("fresh", ascending=False)
    best = ranked.iloc[0]
    text = f"by the {how}, {name(best)}'s worst case is the least bad ({best.fresh:.0f})"
    if len(ranked) > 1:
        nxt = ranked.iloc[1]
        text += (
            f", within the interval of the next, {name(nxt)} ({nxt.fresh:.0f})"
            if best.lo <= nxt.hi
            else f", its interval clear of the next, {name(nxt)} ({nxt.fresh:.0f})"
        )
    return text


def worst_command(workers: int = 1) -> list[str]:
    """`robench evaluate` of the whole store with :data:`WORST_PROTOCOL`."""
    import sys

    robench_bin = str(Path(sys.executable).with_name("robench"))
    return [robench_bin, "evaluate", str(EIGHT_X_STORE), *WORST_PROTOCOL,
            "--workers", str(workers), "--format", "csv"]  # fmt: skip


def kept_policies(store: Path) -> tuple[int, int]:
    """How many of a store's finished trials kept their policy, of how many finished."""
    from robench.folder import DONE, POLICY

    done = [d.parent for d in store.glob(f"*/{DONE}")]
    return sum((d / POLICY).exists() for d in done), len(done)


def policies_sentence(without: dict[str, Path], kept: dict[str, Path]) -> str:
    """Which stores can be evaluated again without retraining (``kept``, the stores committed
    with their policies) and which cannot (``without``): the worst case over the box exists
    only for a trial whose policy does. Each labelled by its name on the page."""

    def counts(stores: dict[str, Path]) -> str:
        return ", ".join(f"{name} {k} of {n}" for name, (k, n) in
                         ((name, kept_policies(s)) for name, s in stores.items()))  # fmt: skip

    missing = {name: s for name, s in without.items() if kept_policies(s)[0] == 0}
    if not missing:
        return f"Every store here keeps its policies ({counts({**without, **kept})})."
    names = list(missing)
    names = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    return (
        f"The worst case over the box of {names} cannot be computed without retraining: "
        f"{'its' if len(missing) == 1 else 'their'} trials' policies were not committed (the "
        f"policies kept, of the finished trials: {counts(missing)}). The stores committed "
        f"since keep theirs ({counts(kept)}), so any question asked of them later needs none."
    )


def _planned_tasks(store: Path) -> int:
    """How many tasks a store's plan (its suite.json) holds."""
    import json

    trials = json.loads((store / "suite.json").read_text())["trials"]
    return len({t["task"] for t in trials.values()})


def planned_trials(suite_file: Path) -> int:
    """How many trials the suite file plans."""
    from robench.study.suite import load_suite

    return len(load_suite(suite_file).trials)


if __name__ == "__main__":
    import argparse
    import subprocess

    parser = argparse.ArgumentParser(description="The worst case of every finished trial.")
    parser.add_argument("step", choices=["worst"])
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args()
    raise SystemExit(subprocess.run(worst_command(args.workers), check=False).returncode)
