"""Rendering a :class:`~robench.report.Report`: rich tables, Markdown, LaTeX and tidy CSV.

A report of several test sets prints every table once per set, one set after another under a
heading; a report of the paper's test set alone (``in-range``) prints as it always has. The
published values (``--paper``) are the paper's in-range numbers and appear with that set only.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from robench.report.formats import md_table, print_fitted
from robench.report.names import method_label, task_label, without_uor
from robench.report.tables import Report, paper_tables, rank_agreement
from robench.stats import registry
from robench.task import IN_RANGE, OUT_OF_RANGE
from robench.words import plural

__all__ = [
    "TEST_SET_TITLES",
    "aggregate_explanation",
    "aggregate_markdown",
    "aggregate_title",
    "cell_text",
    "render_latex",
    "render_markdown",
    "render_rich",
]

TEST_SET_TITLES = {
    IN_RANGE: "test set in-range: drawn from D, the paper's test set",
    OUT_OF_RANGE: "test set out-of-range: each parameter uniform on two bands just outside "
    "its training range",
}
PAPER_NOTE = (
    "Published values are from Roboschool v0 (Bullet physics); robench runs Gymnasium MuJoCo v5, "
    "whose reward scales differ (Reacher-v5 returns are negative, for one), and usually a "
    "smaller budget. Absolute values do not compare; the orderings of methods do, which is what "
    "Kendall τ measures (1: same order, −1: reversed)."
)


def _when(iso: str) -> str:
    from datetime import datetime, timezone

    try:
        return datetime.fromisoformat(iso).astimezone(timezone.utc).strftime("%Y-%m-%d %H:%M")
    except ValueError:
        return iso


def _counted(counts: dict[str, int], total: int) -> str:
    names = list(counts)
    if len(counts) == 1:
        return names[0]
    return ", ".join(f"{n} ({c} of {total})" for n, c in zip(names, counts.values()))


def provenance_text(report: Report) -> str | None:
    """One sentence on what computed the report's finished trials (their core version and
    source hash, robench version, dates and git commits), from the store alone; None without
    trials."""
    prov = report.provenance
    done = prov.get("done", 0)
    if not done:
        return None
    cores = prov["core_versions"]
    if list(cores) == ["unknown"]:
        by = "code whose versions were not recorded"
    elif len(cores) == 1:
        by = f"core {_counted(cores, done)}"
    else:
        by = f"{len(cores)} core versions: {_counted(cores, done)}"
    sources = {s: n for s, n in prov.get("source_hashes", {}).items() if s != "unrecorded"}
    if len(sources) == 1:
        by += f", source {next(iter(sources))}"
    elif sources:
        by += f", {len(sources)} sources"
    text = f"{done} of {prov['planned']} planned trials done, computed by {by}"
    if list(prov["robench"]) != ["unrecorded"]:
        text += f" (robench {_counted(prov['robench'], done)})"
    if prov.get("first"):
        first, last = _when(prov["first"]), _when(prov["last"])
        text += f", finished {first} UTC" if first == last else f", finished {first} – {last} UTC"
    commits = {c: n for c, n in prov["git_commits"].items() if c != "unrecorded"}
    if len(commits) == 1:
        text += f", at git commit {next(iter(commits))[:12]}"
    elif commits:
        text += f", at {len(commits)} git commits (e.g. {next(iter(commits))[:12]})"
    envs = {e: n for e, n in prov.get("environments", {}).items() if e != "unrecorded"}
    if len(envs) == 1:
        text += f", under {next(iter(envs))}"
    elif envs:
        text += f", under {len(envs)} sets of simulator versions: {_counted(envs, done)}"
    if prov.get("plugins"):
        text += "; with plugins " + ", ".join(
            n if c == done else f"{n} in {c} of {done}" for n, c in prov["plugins"].items()
        )
    return text + "."


def _title(metric: str, uor: bool = True) -> str:
    """A metric table's title (the metric registry's); ``uor=False``: without the k of UOR
    methods (there are none)."""
    from robench.stats.registry import metric as registered

    title = registered(metric).title
    return title if uor else without_uor(title)


def _fmt(x: float) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.2f}"


def cell_text(row: pd.Series | None) -> str:
    """``mean ± std`` (``(n=2/3)`` when fewer seeds than planned; ``—`` for none)."""
    if row is None:
        return ""
    if row["n"] == 0:
        return f"— (0/{row['planned']})"
    text = _fmt(row["mean"])
    if not math.isnan(row["std"]):
        text += f" ± {_fmt(row['std'])}"
    if row["n"] < row["planned"]:
        text += f" (n={row['n']}/{row['planned']})"
    return text


def _method_label(report: Report, metric: str, method: str) -> str:
    label = method_label(method)
    t = report.table
    ks = t[(t.metric == metric) & (t.method == method)]["train_k"].dropna().unique()
    if len(ks) == 1 and metric != f"E{ks[0]:g}":  # trained at another k than the metric's
        label += f" (k={ks[0]:g})"
    return label


def _paper_cell(paper: pd.DataFrame, metric: str, method: str, task: str) -> str:
    hit = paper[(paper.metric == metric) & (paper.method == method) & (paper.task == task)]
    if hit.empty:
        return ""
    r = hit.iloc[0]
    return f"{_fmt(r['mean'])} ± {_fmt(r['std'])}"


def _rows(report: Report, metric: str, with_paper: bool, bold) -> tuple[list[str], list[list[str]]]:
    paper = paper_tables() if with_paper else None
    header = ["method", *[task_label(t) for t in report.tasks]]
    body = []
    best = {task: report.best_methods(metric, task, same=_fmt) for task in report.tasks}
    for method in report.methods:
        row = [_method_label(report, metric, method)]
        for task in report.tasks:
            cell = report.cell(metric, method, task)
            text = cell_text(cell)
            if text and method in best[task]:  # every tied best, as the cells read
                text = bold(text)
            if paper is not None:
                p = _paper_cell(paper, metric, method, task)
                if p:
                    text = f"{text} / paper {p}" if text else f"paper {p}"
            row.append(text)
        body.append(row)
    published = set() if paper is None else set(paper[paper.metric == metric]["task"])
    if with_paper and published:  # no row where the paper has no such table (E_21)
        taus = rank_agreement(report, metric)  # a cell without τ says why, never blank
        why = {
            t: "– (not in the paper)" if t not in published else "– (< 2 methods)"
            for t in report.tasks
        }
        cells = [f"{taus[t]:+.2f}" if t in taus else why.get(t, "") for t in report.tasks]
        body.append(["Kendall τ vs paper", *cells])
    return header, body


def _stats_rows(report: Report, metric: str) -> tuple[list[str], list[list[str]]]:
    header = ["method", *[task_label(t) for t in report.tasks]]
    body = []
    s = report.stats[report.stats.metric == metric]
    for method in report.methods:
        row = [method_label(method)]
        for task in report.tasks:
            hit = s[(s.method == method) & (s.task == task)]
            if hit.empty:
                row.append("")
                continue
            r = hit.iloc[0]
            if getattr(r, "n", 2) < 2:  # one seed: a bootstrap of it has no spread
                text = f"{_fmt(r.iqm)} ({NO_CI})"
            else:
                text = f"{_fmt(r.iqm)} [{_fmt(r.ci_low)}, {_fmt(r.ci_high)}]"
            if not math.isnan(r.p_improve):
                text += f" P>DR-G {r.p_improve:.2f}"
            row.append(text)
        body.append(row)
    return header, body


def _stat_name(report: Report) -> str:
    """What the per-task statistic is: ``IQM``, ``mean`` (fewer than 4 seeds everywhere) or
    ``IQM (mean below 4 seeds)``."""
    names = set(report.stats["statistic"]) if "statistic" in report.stats else {"IQM"}
    if names <= {"IQM"}:
        return "IQM"
    return "mean" if names == {"mean"} else "IQM (mean below 4 seeds)"


def _stat_words(report: Report) -> str:
    return {
        "IQM": "interquartile mean over seeds",
        "mean": "mean over seeds (with fewer than 4 seeds the IQM trims none: it is the mean)",
    }.get(_stat_name(report), "interquartile mean over seeds (their mean below 4 seeds)")


def _set_title(name: str) -> str:
    return TEST_SET_TITLES.get(name, f"test set {name}")


def _per_set(report: Report):
    """``(name, the report of that set alone)`` per test set, and whether to head each."""
    headed = report.test_sets != [IN_RANGE]
    return [(name, report.for_test_set(name)) for name in report.test_sets], headed


def render_rich(report: Report, console, with_paper: bool = False, full: bool = True) -> None:
    """Print the report to a rich Console, per test set: every table and its statistics, or,
    with ``full=False``, the compact report (the paper's tables, the statistics across tasks,
    the notes and the provenance; no per-task IQM table, no diagnostics)."""
    sets, headed = _per_set(report)
    for name, sub in sets:
        if headed:
            console.rule(f"[bold]{_set_title(name)}[/]")
        _render_rich_one(sub, console, with_paper and name == IN_RANGE, full)
    if not report.claims.empty:
        from robench.report.claims_render import print_claims

        print_claims(report, console, full)
    from robench.report.worst_cases import WORST_EXPLANATION, worst_case_table, worst_rows

    worst = worst_case_table(report)
    if not worst.empty:
        header, body = worst_rows(worst)
        print_fitted(console, header, body, "Worst case found", keys=3,
                     caption=WORST_EXPLANATION)  # fmt: skip
    if full and not report.diagnostics.empty:
        header, body = _diagnostic_rows(report)
        print_fitted(
            console,
            header,
            body,
            "What each method did in training",
            keys=2,
            caption=DIAGNOSTICS_EXPLANATION,
        )
    for note in report.notes + ([PAPER_NOTE] if with_paper else []):
        console.print(f"[yellow]note:[/] {note}")
    provenance = provenance_text(report)
    if provenance:
        console.print(f"[dim]provenance:[/] {provenance}", highlight=False)


def _render_rich_one(report: Report, console, with_paper: bool, full: bool = True) -> None:
    for metric in report.metrics:
        header, body = _rows(report, metric, with_paper, lambda s: f"[bold green]{s}[/]")
        print_fitted(console, header, body, _title(metric, report.has_uor))
    if full:
        header, body = _stats_rows(report, "E1")
        title = f"E_1: {_stat_name(report)} over seeds [95% bootstrap CI], P(improvement over DR-G)"
        print_fitted(console, header, body, title)
    _render_rich_aggregate(report, console)


def _render_rich_aggregate(report: Report, console) -> None:
    """The statistics across tasks of one test set: what they are, the references, a table
    per metric."""
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    if report.aggregate.empty:  # why not: the notes say
        for note in report.aggregate_notes:
            console.print(f"[yellow]note:[/] {escape(note)}", highlight=False)
        return
    console.print()
    console.print(f"[bold]Across tasks[/] ({escape(report.test_sets[0])})")
    console.print(escape(aggregate_explanation(report)), highlight=False)
    header, body = _reference_rows(report)
    console.print()
    # fitted: split into tables of as many metrics as fit, a task's name never broken
    print_fitted(
        console,
        header,
        body,
        "References per task (score mapped to 0 → score mapped to 1)",
        justify=["left"] + ["right"] * (len(header) - 1),
        box=box.SIMPLE_HEAD,
        show_edge=False,
        pad_edge=False,
        collapse_padding=True,
    )
    for metric in _aggregate_metrics(report):
        header, body = _aggregate_rows(report, metric)
        table = Table(
            title=_aggregate_title(report, metric),
            title_justify="left",
            box=box.SIMPLE_HEAD,
            show_edge=False,
            pad_edge=False,
            collapse_padding=True,
        )
        for i, h in enumerate(header):  # an interval never breaks: 75 columns in all
            table.add_column(h, justify="left" if i == 0 else "right", no_wrap=True)
        for row in body:
            table.add_row(*row)
        console.print()
        console.print(table)
    for note in report.aggregate_notes:
        console.print(f"[yellow]note:[/] {escape(note)}", highlight=False)


def aggregate_title(metric: str) -> str:
    """A metric's title in the statistics across tasks (the registry's ``short``: ``E_1 (UOR
    at k = 1)``, ``E_2.5 (UOR at the closest k)``)."""
    return registry.metric(metric).short


def _aggregate_metrics(report: Report) -> list[str]:
    present = set(report.aggregate["metric"])
    return [m for m in report.metrics if m in present]


def _aggregate_title(report: Report, metric: str) -> str:
    name = aggregate_title(metric)
    name = name if report.has_uor else without_uor(name)
    a = report.aggregate[report.aggregate.metric == metric]
    tasks = int(a["n_tasks"].max())
    return f"Across tasks: {name}, {tasks} task{'s' if tasks != 1 else ''}"


def aggregate_explanation(report: Report) -> str:
    """What the statistics across tasks are, in words: the normalisation, the estimators, the
    bootstrap and where the random policy's returns come from."""
    info = report.aggregate_info
    pct = f"{info.get('confidence', 0.95):.0%}"
    text = (
        f"Scores normalised per task: {info['normalisation']}. IQM and mean over every run "
        "(seed) of every task, each task weighing the same; P(>DR-G): the probability that a "
        "run of the method scores above a run of DR-G, averaged over tasks. "
        f"{pct} stratified-bootstrap CIs ({info['reps']} reps, seed {info['seed']}; seeds "
        "resampled within each task)."
    )
    agg = report.aggregate
    if "min_runs" in agg and (agg["min_runs"] < 2).any():
        text += (
            f' "{NO_CI}": a task with a single run adds no spread to the resamples, so the '
            "interval would understate the uncertainty and is not printed."
        )
    random = info.get("random")
    if random:
        protocol = "; ".join(
            f"{plural(p['test_size'], 'test environment')} × {plural(p['episodes'], 'episode')}, "
            f"seed {p['seed']}"
            for p in random["protocol"]
        )
        # the same words whether measured now or read back, and the path within the store,
        # so that a document embedding this text does not change from one report to the next
        cache = Path(random["path"])
        text += (
            " Random policy: uniform actions on the trials' own test environments and initial "
            f"states ({protocol}), scored on each metric; its returns are cached in the "
            f"store's {cache.parent.name}/{cache.name}."
        )
    return text


def _fmt_ref(x: float) -> str:
    return "–" if math.isnan(x) else f"{x:.0f}" if abs(x) >= 100 else f"{x:.3g}"


def _fmt_ci(point: float, lo: float, hi: float) -> str:
    if any(isinstance(x, float) and math.isnan(x) for x in (point, lo, hi)):
        return "–"
    return f"{point:.2f} [{lo:.2f}, {hi:.2f}]"


NO_CI = "no CI"
"""What an interval cell says when a task has a single run: a stratified bootstrap then
resamples that run alone, and its interval would understate the uncertainty."""


def _fmt_ci_runs(point: float, lo: float, hi: float, enough: bool) -> str:
    if not enough and not (isinstance(point, float) and math.isnan(point)):
        return f"{point:.2f} ({NO_CI})"
    return _fmt_ci(point, lo, hi)


def _aggregate_rows(report: Report, metric: str) -> tuple[list[str], list[list[str]]]:
    header = ["method", "IQM [95% CI]", "mean [95% CI]", "P(>DR-G) [95% CI]", "tasks", "runs"]
    a = report.aggregate[report.aggregate.metric == metric]
    few = dict(zip(a["method"], a["min_runs"] if "min_runs" in a else [2] * len(a)))
    reference = report.aggregate_info.get("reference")
    body = []
    for r in a.itertuples():
        own = few.get(r.method, 2) >= 2
        both = own and few.get(reference, 2) >= 2
        body.append(
            [
                method_label(r.method),
                _fmt_ci_runs(r.iqm, r.iqm_lo, r.iqm_hi, own),
                _fmt_ci_runs(r.mean, r.mean_lo, r.mean_hi, own),
                _fmt_ci_runs(r.p_improve, r.p_lo, r.p_hi, both),
                str(int(r.n_tasks)),
                str(int(r.n_runs)),
            ]
        )
    return header, body


def _reference_rows(report: Report) -> tuple[list[str], list[list[str]]]:
    metrics = _aggregate_metrics(report)
    header = ["task", *metrics]
    refs = report.references
    body = []
    for task in report.tasks:
        row = [task_label(task)]
        for metric in metrics:
            hit = refs[(refs.task == task) & (refs.metric == metric)]
            if hit.empty:
                row.append("")
                continue
            r = hit.iloc[0]
            text = f"{_fmt_ref(r.low)} → {_fmt_ref(r.high)}"
            row.append(text if r.used else f"({text}: left out)")
        body.append(row)
    return header, body


def tables_markdown(report: Report, with_paper: bool = False, level: str = "##") -> str:
    """The metric tables and their statistics as Markdown (what docs/REPRODUCTION.md embeds),
    per test set: under a ``{level} Test set …`` heading each, one level deeper, unless the
    paper's test set is the only one."""
    sets, headed = _per_set(report)
    if not headed:
        return _tables_markdown_one(report, with_paper, level)
    out = []
    for name, sub in sets:
        title = _set_title(name)
        out += [f"{level} {title[0].upper()}{title[1:]}", ""]
        out.append(_tables_markdown_one(sub, with_paper and name == IN_RANGE, level + "#"))
    return "\n".join(out)


def _tables_markdown_one(report: Report, with_paper: bool, level: str) -> str:
    out = []
    for metric in report.metrics:
        out += [
            f"{level} {_title(metric, report.has_uor)}",
            "",
            md_table(*_rows(report, metric, with_paper, lambda s: f"**{s}**")),
            "",
        ]
    out += [
        f"{level} Statistics",
        "",
        f"Per task: {_stat_words(report)} with a 95% percentile-bootstrap CI "
        "(seeds resampled, seeded), and P(improvement over DR-G): the probability that a "
        "random seed of the method scores above a random seed of DR-G.",
        "",
    ]
    for metric in report.metrics:
        out += [f"{level}# {metric}", "", md_table(*_stats_rows(report, metric)), ""]
    return "\n".join(out)


def aggregate_markdown(report: Report, level: str = "##") -> str:
    """The statistics across tasks as Markdown: what they are, then per test set the
    references and one table per metric ("" when there are none)."""
    if report.aggregate.empty:
        return ""
    out = [f"{level} Statistics across tasks", "", aggregate_explanation(report), ""]
    out += [f"> {n}" for n in report.aggregate_notes] + ([""] if report.aggregate_notes else [])
    for name in report.test_sets:
        sub = report.for_test_set(name)
        if sub.aggregate.empty:
            continue
        out += [f"{level}# {_set_title(name)[0].upper()}{_set_title(name)[1:]}", ""]
        out += [
            "References per task (score mapped to 0 → score mapped to 1):",
            "",
            md_table(*_reference_rows(sub)),
            "",
        ]
        for metric in _aggregate_metrics(sub):
            out += [
                f"{level}## {_aggregate_title(sub, metric)}",
                "",
                md_table(*_aggregate_rows(sub, metric)),
                "",
            ]
    return "\n".join(out)


DIAGNOSTICS_EXPLANATION = (
    "From each trial's curve.csv, averaged over its n seeds: kept, the fraction of "
    "episodes with weight > 0 over the whole run; in the last quarter of the budget (¼), "
    "the kept fraction, the effective sample size (Σw)²/Σw² as a fraction of the episodes "
    "and the largest episode's share of the weight; entropy, the policy's entropy in the "
    "first iteration → in the last quarter (a rise marks a failed optimisation); return, the "
    "training return over the last 10% of the iterations (± the sample std over seeds, "
    "ddof 1, as in the tables); steps, env "
    "steps sampled per trial."
)


def _diagnostic_rows(report: Report) -> tuple[list[str], list[list[str]]]:
    header = [
        "task",
        "method",
        "n",
        "kept",
        "kept ¼",
        "ESS ¼",
        "max w ¼",
        "entropy",
        "return",
        "steps",
    ]

    def frac(x: float) -> str:
        return "–" if pd.isna(x) else f"{x:.2f}"

    def num(x: float) -> str:
        return f"{x:.0f}" if abs(x) >= 100 else f"{x:.1f}"

    body = []
    for r in report.diagnostics.itertuples():
        k = "" if pd.isna(r.train_k) else f" k={r.train_k:g}"
        body.append(
            [
                r.task,
                f"{method_label(r.method)}{k}",
                str(r.trials),
                frac(r.kept),
                frac(r.kept_last),
                frac(r.ess_last),
                frac(r.max_share_last),
                "–"
                if pd.isna(r.entropy_start)
                else f"{r.entropy_start:.1f}→{r.entropy_last:.1f}"
                + ("!" if r.entropy_rose else ""),
                num(r.final_return)
                + ("" if pd.isna(r.final_return_std) else f" ± {num(r.final_return_std)}"),
                f"{r.env_steps / 1e6:.2f}M" if r.env_steps >= 1e5 else f"{r.env_steps:,.0f}",
            ]
        )
    return header, body


def diagnostics_markdown(report: Report, level: str = "##") -> str:
    """What each method did in training, as Markdown ("" when no curve has it)."""
    if report.diagnostics.empty:
        return ""
    return "\n".join(
        [
            f"{level} What each method did in training",
            "",
            DIAGNOSTICS_EXPLANATION,
            "",
            md_table(*_diagnostic_rows(report)),
            "",
        ]
    )


def render_markdown(report: Report, with_paper: bool = False, figures: list[str] = ()) -> str:
    """The whole report as Markdown (best mean per column in bold), then the statistics
    across tasks."""
    out = ["# robench report", ""]
    provenance = provenance_text(report)
    out += [f"Provenance: {provenance}", ""] if provenance else []
    out += [f"> {n}" for n in report.notes] + ([""] if report.notes else [])
    if with_paper:
        out += [f"> {PAPER_NOTE}", ""]
    out.append(tables_markdown(report, with_paper))
    agg = aggregate_markdown(report)
    if agg:
        out += ["", agg]
    from robench.report.claims_render import claims_markdown

    claims = claims_markdown(report)
    if claims:
        out += ["", claims]
    from robench.report.worst_cases import worst_markdown

    worst = worst_markdown(report)
    if worst:
        out += ["", worst]
    diagnostics = diagnostics_markdown(report)
    if diagnostics:
        out += ["", diagnostics]
    if figures:
        out += ["## Figures", ""]
        out += [f"![{f.rsplit('.', 1)[0]}]({f})" for f in figures]
        out.append("")
    return "\n".join(out)


def render_latex(report: Report) -> str:
    """One ``tabular`` per metric and test set, best mean per column in bold."""
    sets, headed = _per_set(report)
    out = []
    for name, sub in sets:
        if headed:
            out.append(f"% {_set_title(name)}")
        out += _latex_one(sub, f" ({name})" if headed else "")
    for name, sub in sets:
        for metric in _aggregate_metrics(sub) if not sub.aggregate.empty else []:
            header, body = _aggregate_rows(sub, metric)
            out.append(f"% {_aggregate_title(sub, metric)} ({name})")
            out.append(f"% {sub.aggregate_info['normalisation']}")
            out.append("\\begin{tabular}{lccccc}")
            out.append("\\hline")
            out.append(" & ".join(h.replace("%", "\\%") for h in header) + " \\\\ \\hline")
            for row in body:
                out.append(" & ".join(row) + " \\\\")
            out.append("\\hline\n\\end{tabular}\n")
    return "\n".join(out)


def _latex_one(report: Report, suffix: str) -> list[str]:
    out = []
    for metric in report.metrics:
        header, body = _rows(report, metric, False, lambda s: f"\\textbf{{{s}}}")
        out.append(f"% {_title(metric, report.has_uor)}{suffix}")
        out.append("\\begin{tabular}{l" + "c" * (len(header) - 1) + "}")
        out.append("\\hline")
        out.append(" & ".join(header) + " \\\\ \\hline")
        for row in body:
            out.append(" & ".join(c.replace("±", "$\\pm$") for c in row) + " \\\\")
        out.append("\\hline\n\\end{tabular}\n")
    return out


def tidy_csv(report: Report) -> str:
    """The tables as tidy CSV: task, method, train_k, metric, mean, std, n (+ planned, failed,
    and the test_set of the row, last so that older readers' column positions hold)."""
    cols = ["task", "method", "train_k", "metric", "mean", "std", "n", "planned", "failed"]
    return report.table[[*cols, "test_set"]].to_csv(index=False)
