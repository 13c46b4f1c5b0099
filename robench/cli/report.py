"""``robench report``: the paper's tables and the statistics across tasks from a store, in
rich, markdown, LaTeX or CSV, and the figures with ``--out``."""

from __future__ import annotations

import sys
from enum import Enum
from pathlib import Path

import typer

from robench.cli.app import app, check_folder, console, err_console, fail
from robench.words import plural


class ReportFormat(str, Enum):
    rich = "rich"
    md = "md"
    latex = "latex"
    csv = "csv"


@app.command("report")
def report_command(
    results: Path = typer.Option(Path("results"), help="Results folder (the store)."),
    suite: str | None = typer.Option(None, help="Report one suite of the store."),
    fmt: ReportFormat = typer.Option(ReportFormat.rich, "--format", help="rich, md, latex, csv."),
    out: Path | None = typer.Option(
        None,
        help="Write report.md, tables.csv, stats.csv, aggregate.csv, references.csv, the "
        "claims (claims.csv, claims-per-task.csv; with the suite's report.claims) and the "
        "figures (PNG) here.",
    ),
    html: Path | None = typer.Option(
        None,
        "--html",
        help="Also write the whole report as one self-contained HTML page (figures inline; "
        "opens offline in any browser, prints to PDF).",
    ),
    k: str | None = typer.Option(None, "--k", help="Extra E_k tables, e.g. --k 2,5."),
    paper: bool = typer.Option(False, "--paper", help="Show the published values and Kendall τ."),
    seed: int = typer.Option(0, help="Seed of the bootstrap."),
    test_set: str | None = typer.Option(
        None,
        "--test-set",
        help="Report one test set (in-range, out-of-range, …); default: every set the trials "
        "were evaluated on, one after another.",
    ),
    ref: list[str] = typer.Option(
        [],
        "--ref",
        metavar="[TASK:]low|high=VALUE",
        help="What the statistics across tasks normalise by (VALUE: random, a method or a "
        "number; comma-separated or repeated), over the suite's report: block. Default: 0 = "
        "random policy, 1 = DR-G mean. E.g. --ref high=epopt --ref reacher:low=-45.",
    ),
    aggregate: bool = typer.Option(
        True,
        "--aggregate/--no-aggregate",
        help="The statistics across tasks (normalised IQM, mean, P(>DR-G), profiles).",
    ),
    full: bool = typer.Option(
        False,
        "--full",
        help="Print every table: also the per-task IQM with bootstrap CIs, what each "
        "method did in training (kept fraction, ESS, entropy) and every registered metric "
        "beyond the paper's (CVaR 5%), in the tables, CSVs and figures. By default: the "
        "paper's tables, the statistics across tasks, the notes and the provenance.",
    ),
) -> None:
    """Report a store: the paper's tables, statistics and figures. The tables give E0, E1,
    E21 and worst-10% (mean ± std over seeds) with IQM, bootstrap CIs and P(improvement over
    DR-G); the same across tasks on normalised scores; and the figures with --out; each per
    test set."""
    from robench.report import ReportError, build_report, parse_reference_options
    from robench.report.files import write_report_files
    from robench.report.render import (
        render_latex,
        render_markdown,
        render_rich,
        tidy_csv,
    )
    from robench.stats.registry import full_metrics

    try:
        ks = tuple(float(x) for x in k.split(",")) if k else ()
    except ValueError:
        fail(f"--k: expected numbers separated by commas, got {k!r}")
    if any(x < 0 for x in ks):
        fail(f"--k: k must be >= 0, got {k}")
    if out is not None:
        check_folder("--out", out)
    if html is not None:
        if html.is_dir():
            page = html / "report.html"
            fail(f"--html {html}: a folder, not a file; name the page, e.g. {page}")
        check_folder("--html", html, html.parent)
    try:
        references = parse_reference_options(ref)
        report = build_report(
            results,
            suite,
            ks,
            seed=seed,
            test_set=test_set,
            aggregate=aggregate,
            references=references,
            metrics=full_metrics() if full else (),
        )
    except ReportError as exc:
        fail(str(exc), code=exc.code)
    if fmt is ReportFormat.rich:
        render_rich(report, console, with_paper=paper, full=full)
        if not full:
            # within 80 columns (it was 128)
            err_console.print(
                "more: --full (per-task IQM, what each method did); --out DIR (with figures)",
                highlight=False,
            )
    elif fmt is ReportFormat.md:  # raw text: no wrapping at the terminal's width
        sys.stdout.write(render_markdown(report, paper) + "\n")
    elif fmt is ReportFormat.latex:
        sys.stdout.write(render_latex(report) + "\n")
    else:
        sys.stdout.write(tidy_csv(report))
    figures = None
    if out is not None:
        written = write_report_files(report, out, with_paper=paper)
        figures = [p for p in written if p.suffix == ".png"]
        err_console.print(f"wrote {len(written)} files to {out}/ (report.md and figures)")
    if html is not None:
        from robench.report.html import write_html

        write_html(report, html, with_paper=paper, figure_paths=figures)
        err_console.print(f"wrote {html} (one page, figures inline; open it in any browser)")
    _note_other_code(report.provenance.get("core_versions", {}))
    mixed = report.provenance.get("environment_mixed")
    if mixed:
        err_console.print(
            f"[yellow]warning:[/] {mixed} (docs/reproducibility.md)",
            highlight=False,
            soft_wrap=True,
        )
    platform = report.provenance.get("platform_note")
    if platform:
        err_console.print(f"[yellow]note:[/] {platform}", highlight=False, soft_wrap=True)


def _note_other_code(cores: dict[str, int]) -> None:
    """Say so when no finished trial ran under this checkout's core version."""
    from robench.versions import CORE_VERSION

    recorded = [v for v in cores if v != "unknown"]
    current = f"v{CORE_VERSION}"
    if recorded and current not in recorded:
        err_console.print(
            f"[yellow]note:[/] the trials ran under core {', '.join(recorded)}; this "
            f"checkout's core is {current}. The numbers are that core's; `robench run "
            "--rerun-stale` retrains them with this one.",
            highlight=False,
        )


@app.command("tensorboard")
def tensorboard_command(
    results: Path = typer.Argument(..., help="A results folder, or one suite's folder in it."),
    suite: str | None = typer.Option(
        None, help="The suite to export (when RESULTS holds several)."
    ),
    out: Path = typer.Option(
        Path("runs"), "--out", help="TensorBoard log folder (tensorboard --logdir OUT)."
    ),
) -> None:
    """Turn a store's finished trials into TensorBoard event files: one run per trial with its
    training curve, held-out curve and test metrics. Running it again replaces, never
    doubles, what it wrote."""
    from robench.report.tables import suites_in
    from robench.study.tracking import export_store

    folder = results if (results / "suite.json").exists() else None
    if folder is None:
        suites = [suite] if suite else suites_in(results)
        if len(suites) != 1:
            fail(
                f"{results} holds {len(suites)} suites ({', '.join(suites) or 'none'}); "
                "name one with --suite NAME"
            )
        folder = results / suites[0]
    if not folder.is_dir():
        fail(f"{folder}: no such suite folder")
    try:
        n = export_store(folder, out)
    except ImportError as exc:
        fail(str(exc))
    console.print(
        f"wrote {plural(n, 'trial')} of {folder.name} to {out}/ (tensorboard --logdir {out})"
    )
