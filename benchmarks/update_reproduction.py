"""Regenerate docs/REPRODUCTION.md, its figures and the first edition's record from the stores.

    python benchmarks/update_reproduction.py            # the second edition and the record
    python benchmarks/update_reproduction.py --no-figures

**The second edition** (``docs/REPRODUCTION.md``) is rendered whole from its template,
``benchmarks/reproduction/template.md``: every ``{{ name }}`` there is filled from the stores
``results/reference/reduced-2`` (``suites/reduced.yaml``) and ``results/reference/reduced-budget``
(``suites/reduced-budget.yaml``) by :func:`facts`. The template's own prose holds no measured
number (``tests/test_reproduction.py`` checks that it has no decimal figure outside the settings
it names), so every figure the page states comes from the stores, and the test renders the page
again and compares it with the committed one.

**The first edition** (``docs/reproduction-first-edition.md``, store
``results/reference/reduced``, ``suites/reduced-first.yaml``) stays as a record: its tables
block and its corrections block (what a review of its prose against its store found) are
regenerated the same way, by ``benchmarks/first_edition.py``.
"""

from __future__ import annotations

import argparse
import re
import sys
from datetime import datetime, timedelta
from pathlib import Path

import arms
import first_edition

import robench  # noqa: F401  first: it pins the numeric kernels before numpy loads

# isort: split

import numpy as np
import pandas as pd
from arms import UOR, num
from eight_x import (  # noqa: F401
    EIGHT_X_STORE,
    EIGHT_X_SUITE,
    budget_answer,
    eight_x_block,
    planned_trials,
    policies_sentence,
    verdict_changes,
)
from learned import learned_markdown
from tuned_arm import STORE as TUNED_STORE
from tuned_arm import tuned_block

from robench.folder import DONE, TRIAL_JSON
from robench.record import TrialRecord
from robench.report import build_report, method_label, task_label
from robench.report.files import write_report_files
from robench.report.formats import md_table
from robench.report.learning_curves import (
    gap_curves,
    plot_gap_curves,
    plot_validation_curves,
    points,
    validation_aggregate,
)
from robench.report.plots import curve_panels
from robench.report.render import (
    NO_CI,
    aggregate_markdown,
    diagnostics_markdown,
    tables_markdown,
)
from robench.report.tables import nearest_k
from robench.words import plural

ROOT = Path(__file__).resolve().parent.parent
STORE = ROOT / "results" / "reference" / "reduced-2"
BUDGET_STORE = ROOT / "results" / "reference" / "reduced-budget"
ROUND_STORE = ROOT / "results" / "reference" / "reduced-round"
MINI_STORE = ROOT / "results" / "reference" / "mini"  # the first run, a record
TEMPLATE = ROOT / "benchmarks" / "reproduction" / "template.md"
DOC = ROOT / "docs" / "REPRODUCTION.md"
FIGURES = ROOT / "docs" / "reproduction"
PLACEHOLDER = re.compile(r"\{\{\s*([a-z0-9_]+)\s*\}\}")

SUITE_FILE = ROOT / "suites" / "reduced.yaml"  # the study: its planned trials and budgets


SHARES = (0.1, 0.5, 1.0)  # the held-out curve's points the tables print


# ---------------------------------------------------------------------------------------------
# numbers as the page writes them


def ci(point: float, low: float, high: float) -> str:
    return f"{num(point)} [{num(low)}, {num(high)}]"


def duration(seconds: float) -> str:
    h, m = divmod(round(seconds / 60), 60)
    return f"{h} h {m:02d} min" if h else f"{m} min"


# ---------------------------------------------------------------------------------------------
# the store's own record


def trial_records(store: Path) -> list[TrialRecord]:
    """The typed records of the store's finished trials, in folder order."""
    return [
        TrialRecord.read(path.parent)
        for path in sorted(store.glob(f"*/{TRIAL_JSON}"))
        if (path.parent / DONE).exists()
    ]


def status_facts(report, store: Path, name: str, planned_n: int | None = None) -> dict[str, str]:
    """How far a study got: trials done of planned (``planned_n``, or the store's plan),
    worker time, span, steps and rates."""
    planned = report.planned
    done = int((planned.status == "done").sum())
    total = len(planned) if planned_n is None else planned_n
    records = trial_records(store)
    work = sum(r.train_seconds + r.eval_seconds for r in records)
    steps = sum(r.env_steps for r in records)
    train = sum(r.train_seconds for r in records)
    ends = [datetime.fromisoformat(r.provenance["date"]) for r in records]
    starts = [
        e - timedelta(seconds=r.train_seconds + r.eval_seconds) for e, r in zip(ends, records)
    ]
    rates = {}
    for task in report.tasks:
        mine = [r for r in records if r.task == task]
        t = sum(r.train_seconds for r in mine)
        if t:
            rates[task] = sum(r.env_steps for r in mine) / t
    cores = sorted({str(r.versions.core) if r.versions else "?" for r in records})
    methods: dict[str, set] = {m: set() for m in report.methods}
    for r in records:
        methods.setdefault(r.method, set()).add(str(r.versions.method if r.versions else None))
    versions = (
        f"core {', '.join(cores)}; methods "
        + ", ".join(f"{method_label(m)} {'/'.join(sorted(v))}" for m, v in methods.items() if v)
        if records
        else "–"
    )
    f = {
        f"{name}_done": f"{done}",
        f"{name}_planned": f"{total}",
        f"{name}_left": f"{total - done}",
        f"{name}_worker_hours": f"{work / 3600:.1f}",
        f"{name}_span": duration((max(ends) - min(starts)).total_seconds()) if ends else "–",
        f"{name}_env_steps": f"{steps / 1e6:.0f} × 10⁶" if steps else "0",
        f"{name}_rate": f"{steps / train:,.0f}" if train else "–",
        f"{name}_rates": ", ".join(f"{task_label(t)} {v:,.0f}" for t, v in rates.items()) or "–",
        f"{name}_code": versions,
    }
    f[f"{name}_state"] = (
        "complete" if done == total else f"in progress: {done} of {total} trials done"
    )
    return f


# ---------------------------------------------------------------------------------------------
# the blocks of the page


def _counts(verdicts: pd.Series) -> str:
    return ", ".join(f"{n} {v}" for v, n in verdicts.value_counts().items()) or "none"


def claims_block(report) -> tuple[str, dict[str, str]]:
    """The claims, a table per claim under the paper's sentence (robench report's own rows),
    the per-task rows, the coverage sentence and counts of the verdicts (their forest plot,
    ``claims.png``, is the report's own: ``write_report_files`` draws it)."""
    from robench.report.claims_render import claim_tables, coverage_sentence, per_task_rows

    table = report.claims  # robench report's own: the suite's report.claims
    empty = {"claims_summary": "no comparison yet", "claims_summary_holm": "none",
             "claims_summary_in_range": "none", "claims_per_task": "No per-task comparison yet.",
             "claims_coverage": ""}  # fmt: skip
    if table.empty:
        return (
            "No task has two finished seeds of a UOR method and of a baseline yet: no claim "
            "can be assessed.",
            empty,
        )
    parts = []
    for name, said, header, body in claim_tables(report):
        parts += [f"#### {name}", ""]
        if said:
            parts += [f"> {said}", ""]
        parts += [md_table(header, body), ""]
    header, body = per_task_rows(report)
    coverage = table.attrs.get("coverage") or {}
    return "\n".join(parts).strip(), {
        "claims_summary": f"{len(table)} comparisons: {_counts(table.verdict)}",
        "claims_summary_holm": _counts(table.verdict_holm),
        "claims_summary_in_range": _counts(table[table.test_set == "in-range"].verdict),
        "claims_per_task": md_table(header, body) if body else empty["claims_per_task"],
        "claims_coverage": coverage_sentence(coverage) if coverage else "",
    }


BLIND_HALF = (8, 10, 12)
"""The seeds that ran after the claims were declared."""


def blind_half_sentence(report) -> str:
    """The claims' verdicts on the trials of :data:`BLIND_HALF` alone (a store of links to
    them, each normalised by DR-G's runs of those seeds), against the whole study's."""
    import json
    import shutil
    import tempfile

    from robench.report.references import suite_references

    table = report.claims
    if table.empty:
        return "No claims yet."
    refs, _ = suite_references(STORE.parent, STORE.name)
    manifest = json.loads((STORE / "suite.json").read_text())
    with tempfile.TemporaryDirectory() as tmp:
        half = Path(tmp) / STORE.name
        half.mkdir()
        keep = {t: spec for t, spec in manifest["trials"].items() if spec.get("seed") in BLIND_HALF}
        (half / "suite.json").write_text(json.dumps({**manifest, "trials": keep}))
        for cached in ("references.json",):  # the random policy's returns, not run again
            if (STORE / cached).exists():
                shutil.copy(STORE / cached, half / cached)
        for tid in keep:
            if (STORE / tid).is_dir():
                (half / tid).symlink_to(STORE / tid)
        blind = build_report(Path(tmp), STORE.name, references=refs).claims
    if blind.empty:
        return "The blind half has no comparison yet."
    keys = ["claim", "test_set", "method", "comparator", "role"]
    whole, half = table.copy(), blind.copy()
    whole.attrs, half.attrs = {}, {}  # frames of their own, which a join compares
    both = whole.set_index(keys).join(half.set_index(keys), suffixes=("", "_blind"), how="inner")
    same = int((both.verdict == both.verdict_blind).sum())
    same_holm = int((both.verdict_holm == both.verdict_holm_blind).sum())
    seeds = ", ".join(map(str, BLIND_HALF))
    return (
        f"On seeds {seeds} alone (three seeds, the trials that ran after the claims were "
        f"declared), the {len(blind)} comparisons give {_counts(blind.verdict)}; after Holm, "
        f"{_counts(blind.verdict_holm)}. {same} of the {len(both)} verdicts are the whole "
        f"study's, and {same_holm} after Holm. Three seeds carry less than six: a verdict that "
        "weakens here to inconclusive is no contradiction of the whole study's."
    )


def mended_block(report) -> dict[str, str]:
    """The two statistics mended after the results were seen, each disclosed as such: the
    k effect with each seed grouped on its own beside the declared pooled test, and the rows
    drawn again with 20,000 replicates where 2,000 left a p-value at the floor."""
    from robench.report.claims import FINE_REPS, assess_claims
    from robench.report.claims_render import per_seed_rows
    from robench.report.references import suite_references

    table = report.claims
    out = {"mended_k": "No k-effect rows yet.", "mended_holm": "No claims yet."}
    if table.empty:
        return out
    header, body = per_seed_rows(report)
    if body:
        changed = sum(row[4] != row[6] for row in body)
        out["mended_k"] = (
            md_table(header, body)
            + f"\n\nGrouping each seed first changes {changed} of {len(body)} verdicts."
        )
    reps = int(table.reps.min())
    redrawn = table[table.reps > reps]
    refs, _ = suite_references(STORE.parent, STORE.name)
    first = assess_claims(report, refs.claims, references=refs, reps=reps, seed=0,
                          root=STORE.parent, resolve=False)  # fmt: skip
    keys = ["claim", "test_set", "method", "comparator", "role"]
    before = first.set_index(keys).verdict_holm
    now = table.set_index(keys).verdict_holm
    moved = [(k, before[k], now[k]) for k in now.index if k in before.index and before[k] != now[k]]
    said = (
        f"{plural(len(redrawn), 'row')} of the {len(table)} had a p-value at the floor of "
        f"{reps:,} replicates (1/{reps + 1:,}), where Holm's multiplier, not the data, decided "
        f"the adjusted verdict; each was drawn again with {FINE_REPS:,} (the `reps` column of "
        f"`claims.csv`), so the smallest p-value a row can show is 1/{FINE_REPS + 1:,}. "
    )
    if moved:
        said += (
            "This changed the verdict after Holm of "
            + "; ".join(f"{k[2]} against {k[3]} on {k[1]} ({k[0]}: {a} → {b})" for k, a, b in moved)
            + "."
        )
    else:
        said += "No verdict after Holm changed."
    out["mended_holm"] = said
    return out


def curves_block(report) -> str:
    """Per metric, a table of the held-out curve at a few shares of the budget, per task."""
    parts = []
    for _col, panel_k, title, metric in curve_panels():
        header = ["method", *(task_label(t) for t in report.tasks)]
        body = []
        for method in report.methods:
            row, any_value = [method_label(method)], False
            for task in report.tasks:
                k = nearest_k(report, method, task, panel_k)
                frame = points(report, method, task, k, metric)
                if frame.empty:
                    row.append("–")
                    continue
                means = frame.groupby("share")["value"].mean()
                cells = [num(means[s]) if s in means.index else "–" for s in SHARES]
                row.append(" → ".join(cells))
                any_value = True
            if any_value:
                body.append(row)
        if body:
            uor = " (UOR at k = 0)" if metric == "E0" else f" (UOR at k = {panel_k:g})"
            parts += [f"#### {title}{uor}", "", md_table(header, body), ""]
    return "\n".join(parts).strip() or "No held-out curve has been measured yet."


def curves_across_block(report) -> str:
    data = validation_aggregate(report, reps=2000, seed=0)
    if not data:
        return "No task has a held-out curve and a reference yet."
    parts = []
    for _col, _panel_k, title, metric in curve_panels():
        rows = []
        for method, frame in data.get(metric, {}).items():
            by = frame.set_index("share")
            cells = [
                "–"
                if s not in by.index
                else ci(by.loc[s, "iqm"], by.loc[s, "low"], by.loc[s, "high"])
                if by.loc[s, "min_runs"] >= 2
                else f"{num(by.loc[s, 'iqm'])} ({NO_CI})"
                for s in SHARES
            ]
            rows.append([method_label(method), *cells, f"{int(frame['tasks'].iloc[0])}"])
        if rows:
            header = ["method", *(f"{s:.0%} of the budget" for s in SHARES), "tasks"]
            parts += [f"#### {title}", "", md_table(header, rows), ""]
    return "\n".join(parts).strip()


def second_edition_steps(task: str = "half-cheetah") -> float:
    """The second edition's budget on ``task`` in env steps (its suite's plan)."""
    from robench.study.suite import build_suite
    from robench.study.suite_file import load_with_includes

    suite = build_suite(load_with_includes(SUITE_FILE))
    budget = next(t.budget for t in suite.trials if t.spec.task == task)
    if budget.unit != "env_steps":
        raise ValueError(f"{SUITE_FILE.name}: {task}'s budget is in {budget.unit}, not env steps")
    return float(budget.amount)


BUDGET_FIGURES = ("budget-half-cheetah.png", "budget-gap-half-cheetah.png")


def budget_block(report, figures: Path | None) -> tuple[str, dict[str, str]]:
    """The budget arm: each method's held-out E_1 and worst 10% at a few budgets, and the gap
    to DR-G at the second edition's budget and at the arm's."""
    facts: dict[str, str] = {}
    if report is None or report.planned.empty or not (report.planned.status == "done").any():
        return "No trial of the budget arm has finished yet.", facts
    second = second_edition_steps()
    marks = ((second, "the second edition's budget"),)
    if figures is not None:
        plot_validation_curves(report, "half-cheetah", figures / BUDGET_FIGURES[0], marks=marks)
        plot_gap_curves(report, "half-cheetah", figures / BUDGET_FIGURES[1], marks=marks)
    gaps = gap_curves(report, "half-cheetah", "dr-g")
    parts = []
    planned = report.planned
    for _col, _panel_k, title, metric in curve_panels()[1:]:
        series = {}
        for method in report.methods:
            ks = sorted(planned[planned.method == method]["train_k"].dropna().unique())
            for k in ks or [None]:
                frame = points(report, method, "half-cheetah", k, metric)
                if not frame.empty:
                    series[(method, k)] = frame
        if not series:
            continue
        steps = sorted({float(s) for f in series.values() for s in f["share"]})
        wanted = [s for s in steps if s in (0.0625, 0.125, 0.5, 1.0)]
        at = pd.concat(series.values()).groupby("share")["env_steps"].mean()
        # the share of the arm's budget nearest the second edition's (1/8 of 8 × 10⁶ steps)
        near = min(at.index, key=lambda s: abs(at[s] - second))
        header = ["method", *(f"{at[s] / 1e6:.1f} × 10⁶ steps" for s in wanted), "seeds"]
        has_base = ("dr-g", None) in series
        if has_base:
            header.append(f"DR-G minus it: at {at[near] / 1e6:.1f} → at the end")
        body = []
        for (method, k), frame in series.items():
            g = frame.groupby("share")["value"]
            means, n = g.mean(), g.count()
            label = method_label(method) + ("" if k is None else f" k={k:g}")
            row = [label, *(num(means.get(s, np.nan)) for s in wanted), f"{int(n.max())}"]
            if has_base:
                mine = gaps[(gaps.metric == metric) & (gaps.method == method)]
                mine = mine[mine.train_k.isna()] if k is None else mine[mine.train_k == k]
                gap = mine.set_index("share")["gap"]
                lead = [gap.get(s, np.nan) for s in (near, max(at.index))]
                row.append("–" if method == "dr-g" else f"{num(lead[0])} → {num(lead[1])}")
            body.append(row)
        parts += [f"#### {title}, held-out, Half Cheetah", "", md_table(header, body), ""]
    done = int((report.planned.status == "done").sum())
    facts["budget_done"] = f"{done}"
    return "\n".join(parts).strip(), facts


def own_target_block(report) -> tuple[str, dict[str, str]]:
    """Did k = 21 optimise its own target? Per task and UOR method, the tail metrics (E_21
    and the worst 10%) of the policies trained at k = 1 and at k = 21, mean over seeds, on
    each test set, and how often the k = 21 policy scores higher."""
    scores = report.scores  # every metric of every trial (the tables keep a k's own metric)
    facts: dict[str, str] = {}
    parts = []
    for test_set in report.test_sets:
        here = scores[(scores.test_set == test_set) & scores.method.isin(UOR)]
        body, wins, pairs = [], {"E21": 0, "worst10": 0}, 0
        for task in report.tasks:
            for method in UOR:
                cell = here[(here.task == task) & (here.method == method)]
                means = cell.groupby(["train_k", "metric"])["value"].mean()
                if (1.0, "E21") not in means.index or (21.0, "E21") not in means.index:
                    continue
                pairs += 1
                row = [task_label(task), method_label(method)]
                for metric in ("E21", "worst10"):
                    low, high = means[(1.0, metric)], means[(21.0, metric)]
                    wins[metric] += int(high > low)
                    row.append(f"{num(low)} → {num(high)}")
                body.append(row)
        if not body:
            continue
        key = "in" if test_set == report.test_sets[0] else "out"
        facts[f"k21_pairs_{key}"] = f"{pairs}"
        facts[f"k21_wins_e21_{key}"] = f"{wins['E21']}"
        facts[f"k21_wins_worst10_{key}"] = f"{wins['worst10']}"
        header = ["task", "method", "E_21: k = 1 → k = 21", "worst 10%: k = 1 → k = 21"]
        parts += [f"#### {test_set}", "", md_table(header, body), ""]
        parts.append(
            f"The k = 21 policy scores higher on E_21 in {wins['E21']} of {pairs} and on the "
            f"worst 10% in {wins['worst10']} of {pairs} (task, method) pairs on this test set."
        )
        parts.append("")
    return "\n".join(parts).strip() or "No UOR trial at both k = 1 and k = 21 yet.", facts


def figures_block(written: list[str]) -> str:
    """Links to the figures that exist, grouped."""
    groups = [
        ("The claims (the table above)", ["claims.png"]),
        ("Held-out learning curves across tasks", ["validation-aggregate.png"]),
        (
            "Held-out learning curves per task",
            [f for f in written if f.startswith("validation-") and f != "validation-aggregate.png"],
        ),
        ("The budget arm (Half Cheetah, 8 × 10⁶ steps)", list(BUDGET_FIGURES)),
        (
            "Statistics across tasks",
            [f for f in written if f.split("-")[0] in ("profile", "aggregate", "improvement")],
        ),
        (
            "What each method kept, and its weights' ESS",
            [f for f in written if f.startswith(("weights-", "ess-"))],
        ),
        (
            "Training curves and heat maps",
            [f for f in written if f.startswith(("curves-", "heatmap-", "art-"))],
        ),
    ]
    out = []
    for title, names in groups:
        names = sorted(n for n in set(names) if n in written)
        if names:
            out.append(f"**{title}.**\n")
            out += [f"![{n.removesuffix('.png')}](reproduction/{n})" for n in names]
            out.append("")
    return "\n".join(out).strip() or "No figure yet."


def facts(figures: Path | None = None) -> dict[str, str]:
    """Every value the template names, from the stores; with ``figures``, the figures are
    drawn there too (the same report)."""
    report = build_report(STORE)
    f: dict[str, str] = {}
    f.update(status_facts(report, STORE, "study", planned_trials(SUITE_FILE)))
    written: list[str] = []
    if figures is not None:
        figures.mkdir(parents=True, exist_ok=True)
        for name in ("claims.png", *BUDGET_FIGURES):  # drawn again, if at all
            (figures / name).unlink(missing_ok=True)
        written = [p.name for p in write_report_files(report, figures, with_paper=True)]
    notes = "".join(f"> {n}\n\n" for n in report.notes)
    f["tables"] = (notes + tables_markdown(report, with_paper=True, level="###")).strip()
    f["across"] = strip_heading(aggregate_markdown(report, level="###")) or "No statistics yet."
    f["claims"], summary = claims_block(report)
    f.update(summary)
    f.update(mended_block(report))
    f["claims_blind_half"] = blind_half_sentence(report)
    f["eight_x"], eight = eight_x_block(figures)
    f.update(eight)
    f.update(eight_x_status(EIGHT_X_STORE, EIGHT_X_SUITE))
    without = {"the study at 10⁶": STORE, "its budget arm": BUDGET_STORE,
               "its round-size arm": ROUND_STORE}  # fmt: skip
    kept = {"budget-8x": EIGHT_X_STORE, "tuned-hopper": TUNED_STORE}
    f["policies_kept"] = policies_sentence(without, kept)
    f["tuned"], tuned = tuned_block()
    f.update(tuned)
    f["curves"] = curves_block(report)
    f["curves_across"] = curves_across_block(report)
    f["diagnostics"] = strip_heading(diagnostics_markdown(report, level="###"))
    f["learned"] = learned_markdown(report).strip()
    f["own_target"], own = own_target_block(report)
    f.update(own)
    envs = report.provenance.get("environments", {})
    f["study_environment"] = (
        "simulator " + "; ".join(f"{e} ({n} trials)" for e, n in envs.items())
        if envs
        else "no simulator version recorded"
    )
    budget = build_report(BUDGET_STORE) if list(BUDGET_STORE.glob("*/DONE")) else None
    round_ = build_report(ROUND_STORE) if list(ROUND_STORE.glob("*/DONE")) else None
    arms_ = (("budget", budget, BUDGET_STORE, "reduced-budget.yaml"),
             ("round", round_, ROUND_STORE, "reduced-round.yaml"))  # fmt: skip
    for name, arm, store, suite_file in arms_:
        planned = planned_trials(ROOT / "suites" / suite_file)
        if arm is not None:
            f.update(status_facts(arm, store, name, planned))
        else:
            f.update({f"{name}_state": f"not started: 0 of {planned} trials done"})
            f.update({f"{name}_{k}": "–" for k in ("worker_hours", "span", "env_steps", "rate")})
    f["budget"], extra = budget_block(budget, figures)
    f["budget_tests"] = arms.test_set_block(budget, "half-cheetah")
    f["round"], round_facts = arms.round_block(round_, report)
    f.update(round_facts)
    f["round_tests"] = arms.test_set_block(round_, "half-cheetah")
    f["selection"], selection = arms.selection_block(STORE)
    f.update(selection)
    complete = f["study_state"] == f["budget_state"] == f["round_state"] == "complete"
    f["status_reading"] = (
        "Every measured number of these three studies is of their finished trials"
        if complete
        else "While a study runs, every measured number of it is of the trials finished so far"
    ) + (
        "; the paper's values, the learning anchor and the advantage-rule table's other stores "
        "are the three exceptions named above. The eight-times-budget study and the tuned arm "
        "are stores of their own, and each section gives its state."
    )
    f["status_rerun"] = (
        "All three stores are complete: `robench run suites/reduced.yaml --results "
        "results/reference --dry-run` (and the same for `suites/reduced-round.yaml` and "
        "`suites/reduced-budget.yaml`) lists every trial as done, and `python "
        "benchmarks/update_reproduction.py` regenerates this page and its figures."
        if complete
        else "Resume them from a worktree at a fixed commit (finished trials are skipped, "
        "running ones resume from their committed checkpoints): `nohup "
        "benchmarks/run_reduced_3.sh > results/reduced-3-run.log 2>&1 &`. Then `python "
        "benchmarks/update_reproduction.py` regenerates this page and its figures."
    )
    if figures is not None:  # drawn by budget_block
        written += [n for n in BUDGET_FIGURES if (figures / n).exists()]
    f.update({k: v for k, v in extra.items() if k not in f})
    if figures is None:  # the page names the figures committed beside it
        written = sorted(p.name for p in FIGURES.glob("*.png")) if FIGURES.exists() else []
    f["figures"] = figures_block(written)
    f["claims_figure"] = (
        "![claims](reproduction/claims.png)" if "claims.png" in written else "(No figure yet.)"
    )
    gap = BUDGET_FIGURES[1]
    f["budget_figure"] = (
        f"DR-G's lead over each method at every point of the held-out curve, the second "
        f"edition's budget marked:\n\n![budget-gap](reproduction/{gap})"
        if gap in written
        else ""  # the block above already says that no trial has finished
    )
    k1, k21 = ess_limit(1), ess_limit(21)
    f["ess_limit_k1"], f["ess_limit_k21"] = f"{k1:.2f}", f"{k21:.3f}"
    return f


def eight_x_status(store: Path, suite_file: Path) -> dict[str, str]:
    """The eight-times-budget study's cost, as the status gives the reduced study's: its
    worker-hours, env steps and training rates (``eight_x_*``), of its finished trials."""
    names = ("worker_hours", "env_steps", "rate", "rates")
    if not list(store.glob("*/DONE")):
        return {f"eight_x_{k}": "–" for k in names}
    report = build_report(store, aggregate=False)
    return status_facts(report, store, "eight_x", planned_trials(suite_file))


def strip_heading(block: str) -> str:
    """A generated block without its own first heading (the page has one)."""
    block = block.strip()
    if block.startswith("#"):
        block = block.split("\n", 1)[1] if "\n" in block else ""
    return block.strip()


def ess_limit(k: float) -> float:
    """The ESS fraction E_k's rank weights tend to with many equal-mass episodes."""
    return (2 * k + 1) / (k + 1) ** 2


def render(values: dict[str, str], template: str | None = None) -> str:
    """The page: the template with every placeholder filled; an unknown name is an error."""
    text = TEMPLATE.read_text() if template is None else template
    missing = sorted({m for m in PLACEHOLDER.findall(text) if m not in values})
    if missing:
        raise KeyError(f"{TEMPLATE.name} names values facts() does not give: {missing}")
    page = PLACEHOLDER.sub(lambda m: values[m.group(1)], text)
    return re.sub(r"\n{3,}", "\n\n", page)  # an empty value leaves no gap


def page_with_figures_if(figures: bool) -> str:
    """The second edition's page text; with ``figures``, its figures drawn into FIGURES (a
    figure of an earlier store that this one does not draw is removed)."""
    if not figures:
        return render(facts())
    before = set(FIGURES.glob("*.png")) if FIGURES.exists() else set()
    page = render(facts(FIGURES))
    drawn = set(re.findall(r"\(reproduction/([^)]+\.png)\)", page))  # linked anywhere on it
    for path in before:
        if path.name not in drawn:
            path.unlink()
    return page


def replace_block(text: str, begin: str, end: str, block: str, where: str) -> str:
    pattern = re.compile(re.escape(begin) + ".*?" + re.escape(end), re.S)
    if not pattern.search(text):
        raise SystemExit(f"{where}: markers {begin} … {end} not found")
    return pattern.sub(lambda _: f"{begin}\n{block}\n{end}", text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--no-figures", action="store_true", help="Rewrite the pages only.")
    args = parser.parse_args(argv)
    DOC.write_text(page_with_figures_if(not args.no_figures))
    first = first_edition.FIRST_DOC
    text = first.read_text()
    text = replace_block(text, first_edition.BEGIN, first_edition.END,
                         first_edition.tables_block(), first.name)  # fmt: skip
    text = replace_block(text, first_edition.ERRATA_BEGIN, first_edition.ERRATA_END,
                         first_edition.errata_block(), first.name)  # fmt: skip
    first.write_text(text)  # its figures (docs/reproduction-first/) are a record: not redrawn
    print(f"updated {DOC.relative_to(ROOT)} and {first.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
