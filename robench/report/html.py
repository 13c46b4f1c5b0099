"""The report as one self-contained HTML page (``robench report --html FILE``).

The page holds the tables of every test set (with the paper's values beside, given
``with_paper``), their per-task statistics, the statistics across tasks, the training
diagnostics, the notes and the provenance line, built from the same rows as the text tables
(so labels read the same), and every figure inline as a ``data:`` PNG. It needs no network,
no other file and no script to show (its one inline script only marks the images it loaded,
for tests), and it prints to PDF legibly. The template is ``templates/report.html.j2``
(Jinja2, autoescaped).
"""

from __future__ import annotations

import base64
import re
import tempfile
from collections.abc import Sequence
from pathlib import Path

from robench.report import render
from robench.report.tables import Report
from robench.task import IN_RANGE

__all__ = ["FIGURE_CAPTIONS", "render_html", "write_html"]

FIGURE_CAPTIONS = {  # file name prefix -> what the figure shows
    "heatmap": "E_1 over sub-ranges of the two parameters (the paper's heat maps)",
    "art": "effect of k on the average return per group of test trajectories (normalised ART)",
    "curves": "training curves: E_0, E_1 and worst 10% of the training episodes",
    "validation": "learning curves on held-out validation environments",
    "weights": "what the method kept and how concentrated its weights were",
    "ess-by-k": "effective sample size each k left the UOR methods",
    "profile": "performance profiles of normalised scores across tasks",
    "aggregate": "IQM and mean of normalised scores across tasks, with 95% CIs",
    "improvement": "probability of improvement over DR-G",
}


def _anchor(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


_BOLD = ("\x02", "\x03")  # marks the best cell through the text tables' own row builder


def _bold(text: str) -> str:
    return f"{_BOLD[0]}{text}{_BOLD[1]}"


def _cell(text: str):
    """A table cell, escaped, its best-cell mark (:func:`_bold`) turned into ``<strong>``."""
    from markupsafe import Markup, escape

    html = str(escape(text))
    return Markup(html.replace(_BOLD[0], "<strong>").replace(_BOLD[1], "</strong>"))


def _table(header, body, title: str = "") -> dict:
    return {"title": title, "header": header, "body": [[_cell(c) for c in row] for row in body]}


def _caption(name: str, report: Report) -> str:
    from robench.report.names import task_label

    stem = name.removesuffix(".png")
    for prefix in sorted(FIGURE_CAPTIONS, key=len, reverse=True):
        if stem == prefix or stem.startswith(prefix + "-"):
            rest = stem[len(prefix) + 1 :]
            where = [task_label(t) for t in report.tasks if rest == t or rest.startswith(t + "-")]
            words = FIGURE_CAPTIONS[prefix]
            a = report.aggregate
            if prefix == "aggregate" and "min_runs" in a and len(a) and (a["min_runs"] < 2).all():
                # no interval is drawn: say why rather than promise one
                words = words.replace(
                    "with 95% CIs", "without CIs (a task with a single run adds no spread)"
                )
            return (
                words
                + (f", {where[0]}" if where else "")
                + (f" ({rest})" if rest and not where else "")
            )
    return stem


def _sections(report: Report, with_paper: bool) -> list[dict]:
    sets, headed = render._per_set(report)
    sections = []
    for name, sub in sets:
        title = render._set_title(name)
        title = f"{title[0].upper()}{title[1:]}" if headed else "The paper's tables"
        anchor = _anchor(f"tables {name}")
        paper = with_paper and name == IN_RANGE
        blocks = [
            {
                "heading": render._title(metric, sub.has_uor),
                "anchor": _anchor(f"{anchor} {metric}"),
                "tables": [_table(*render._rows(sub, metric, paper, _bold))],
            }
            for metric in sub.metrics
        ]
        blocks.append(
            {
                "heading": "Statistics per task",
                "anchor": _anchor(f"{anchor} statistics"),
                "explain": render._stat_words(sub)[0].upper()
                + render._stat_words(sub)[1:]
                + " with a 95% percentile-bootstrap CI, and P(improvement over DR-G): the "
                "probability that a random seed of the method scores above a random seed of "
                "DR-G.",
                "tables": [_table(*render._stats_rows(sub, m), title=m) for m in sub.metrics],
            }
        )
        sections.append({"title": title, "anchor": anchor, "blocks": blocks})
    if not report.aggregate.empty:
        blocks = []
        for name in report.test_sets:
            sub = report.for_test_set(name)
            if sub.aggregate.empty:
                continue
            tables = [_table(*render._reference_rows(sub), title="References per task")]
            tables += [
                _table(*render._aggregate_rows(sub, m), title=render._aggregate_title(sub, m))
                for m in render._aggregate_metrics(sub)
            ]
            title = render._set_title(name)
            blocks.append(
                {
                    "heading": f"{title[0].upper()}{title[1:]}",
                    "anchor": _anchor(f"across {name}"),
                    "tables": tables,
                }
            )
        sections.append(
            {
                "title": "Statistics across tasks",
                "anchor": "across-tasks",
                "explain": render.aggregate_explanation(report),
                "notes": report.aggregate_notes,
                "blocks": blocks,
            }
        )
    if not report.claims.empty:
        from robench.report.claims_render import (
            CLAIMS_EXPLANATION,
            claim_tables,
            coverage_sentence,
            per_task_rows,
        )

        coverage = report.claims.attrs.get("coverage")
        tables = [
            _table(header, body, f"{name}: {said}" if said else name)
            for name, said, header, body in claim_tables(report)
        ]
        header, body = per_task_rows(report)
        if body:
            tables.append(_table(header, body, "Claims per task"))
        sections.append(
            {
                "title": "Claims",
                "anchor": "claims",
                "explain": CLAIMS_EXPLANATION,
                "notes": [coverage_sentence(coverage)] if coverage else [],
                "blocks": [{"tables": tables}],
            }
        )
    if not report.diagnostics.empty:
        sections.append(
            {
                "title": "What each method did in training",
                "anchor": "diagnostics",
                "explain": render.DIAGNOSTICS_EXPLANATION,
                "blocks": [{"tables": [_table(*render._diagnostic_rows(report))]}],
            }
        )
    return sections


def render_html(
    report: Report, with_paper: bool = False, figure_paths: Sequence[Path] | None = None
) -> str:
    """The page as text. ``figure_paths``: the figures already drawn
    (:func:`robench.report.files.draw_figures`, in reading order); None: drawn here into a
    temporary folder. Either way they are inlined."""
    import jinja2

    from robench import __version__
    from robench.report.files import draw_figures

    with tempfile.TemporaryDirectory() as tmp:
        if figure_paths is None:
            figure_paths = [Path(tmp) / name for name in draw_figures(report, Path(tmp))]
        figures = [
            {
                "name": path.name,
                "caption": _caption(path.name, report),
                "src": "data:image/png;base64,"
                + base64.b64encode(Path(path).read_bytes()).decode("ascii"),
            }
            for path in map(Path, figure_paths)
        ]
    notes = list(report.notes) + ([render.PAPER_NOTE] if with_paper else [])
    sections = _sections(report, with_paper)
    contents = [
        {
            "anchor": s["anchor"],
            "title": s["title"],
            "children": [
                {"anchor": b["anchor"], "title": b["heading"]}
                for b in s["blocks"]
                if b.get("heading")
            ],
        }
        for s in sections
    ]
    if figures:
        contents.append({"anchor": "figures", "title": "Figures", "children": []})
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("robench.report", "templates"),
        autoescape=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    suite = report.planned["suite"].iloc[0] if len(report.planned) else "robench"
    return env.get_template("report.html.j2").render(
        title=f"robench report: {suite}",
        version=__version__,
        provenance=render.provenance_text(report),
        notes=notes,
        contents=contents,
        sections=sections,
        figures=figures,
    )


def write_html(
    report: Report,
    path: str | Path,
    with_paper: bool = False,
    figure_paths: Sequence[Path] | None = None,
) -> Path:
    """Write :func:`render_html` to ``path`` (atomically); returns the path."""
    from robench.trial import write_atomic

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, render_html(report, with_paper, figure_paths))
    return path
