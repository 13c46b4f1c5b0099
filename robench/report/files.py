"""The report's files: every figure drawn once, and ``report.md``, the tables' CSVs, the
statistics across tasks and the figures written into one folder (``robench report --out``)."""

from __future__ import annotations

from pathlib import Path

from robench.report.render import aggregate_title, render_markdown, tidy_csv
from robench.report.tables import Report
from robench.task import IN_RANGE

__all__ = ["draw_figures", "write_report_files"]


def draw_figures(report: Report, out: Path) -> list[str]:
    """Draw every figure of the report into ``out``; their file names, in reading order.

    The ART figure, drawn from test returns, exists per test set (``art-<task>.png`` of the
    in-range set, ``art-<task>-<set>.png`` of another); heat maps are of the in-range grid,
    training curves and weights of training, so those exist once per task; with held-out
    curves (``evaluation.curve``), ``validation-<task>.png`` and ``validation-aggregate.png``;
    with the suite's ``report.claims``, their forest plot ``claims.png``.
    """
    import tempfile

    from robench.report import learning_curves, plots
    from robench.report.tables import test_set_view

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figures = []
    with tempfile.TemporaryDirectory() as tmp:
        # plot_art reads each trial's eval.csv: hand it one set's rows at a time
        views = {name: test_set_view(report, name, tmp) for name in report.test_sets}
        for task in report.tasks:
            drawn = [("heatmap", plots.plot_heatmaps, report, "")]
            for name, view in views.items():
                drawn.append(("art", plots.plot_art, view, "" if name == IN_RANGE else f"-{name}"))
            drawn += [
                ("curves", plots.plot_training_curves, report, ""),
                ("validation", learning_curves.plot_validation_curves, report, ""),
                ("weights", plots.plot_weight_diagnostics, report, ""),
            ]
            for kind, fn, source, suffix in drawn:
                path = out / f"{kind}-{task}{suffix}.png"
                if fn(source, task, path):
                    figures.append(path.name)
    if plots.plot_ess_by_k(report, out / "ess-by-k.png"):
        figures.append("ess-by-k.png")
    if learning_curves.plot_validation_aggregate(report, out / "validation-aggregate.png"):
        figures.append("validation-aggregate.png")
    figures += _aggregate_figures(report, out)
    if not report.claims.empty:
        from robench.report.claims_render import plot_claims
        from robench.report.names import method_label

        labels = {m: method_label(m) for m in report.methods}
        if plot_claims(report.claims, out / "claims.png", labels=labels):
            figures.append("claims.png")
    return figures


def write_report_files(report: Report, out, with_paper: bool = False) -> list:
    """Write ``report.md``, ``tables.csv``, ``stats.csv``, ``diagnostics.csv`` (what each
    method did in training), the statistics across tasks' CSVs, the claims' rows
    (``claims.csv``, one per comparison, :data:`robench.report.claims.CLAIM_COLUMNS`, and
    ``claims-per-task.csv``, and ``claims-k-per-seed.csv``, the k effect with each seed grouped
    on its own) and every figure (:func:`draw_figures`) into ``out``."""
    from robench.trial import write_atomic

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figures = draw_figures(report, out)
    write_atomic(out / "report.md", render_markdown(report, with_paper, figures))
    write_atomic(out / "tables.csv", tidy_csv(report))
    write_atomic(out / "stats.csv", report.stats.to_csv(index=False))
    written = [out / "report.md", out / "tables.csv", out / "stats.csv"]
    if not report.diagnostics.empty:
        write_atomic(out / "diagnostics.csv", report.diagnostics.to_csv(index=False))
        written.append(out / "diagnostics.csv")
    if not report.aggregate.empty:
        info = report.aggregate_info
        agg = report.aggregate.assign(
            reference=info["reference"], reps=info["reps"], seed=info["seed"]
        )
        write_atomic(out / "aggregate.csv", agg.to_csv(index=False))
        write_atomic(out / "references.csv", report.references.to_csv(index=False))
        write_atomic(out / "normalised.csv", report.normalized.to_csv(index=False))
        written += [out / "aggregate.csv", out / "references.csv", out / "normalised.csv"]
    if not report.claims.empty:
        write_atomic(out / "claims.csv", report.claims.to_csv(index=False))
        written.append(out / "claims.csv")
        per_task = report.claims.attrs.get("per_task")
        if per_task is not None and not per_task.empty:
            write_atomic(out / "claims-per-task.csv", per_task.to_csv(index=False))
            written.append(out / "claims-per-task.csv")
        per_seed = report.claims.attrs.get("k_effect_per_seed")
        if per_seed is not None and not per_seed.empty:  # the sensitivity analysis
            write_atomic(out / "claims-k-per-seed.csv", per_seed.to_csv(index=False))
            written.append(out / "claims-k-per-seed.csv")
    return [*written, *(out / f for f in figures)]


def _aggregate_figures(report: Report, out) -> list[str]:
    """Per test set and metric: ``profile-<metric>.png`` (performance profiles),
    ``aggregate-<metric>.png`` (IQM and mean with their CIs) and ``improvement-<metric>.png``
    (P(method > DR-G)); ``-<set>`` before ``.png`` for a set other than in-range."""
    from robench.report import plots
    from robench.report.across_tasks import aggregate_profiles

    if report.aggregate.empty:
        return []
    info = report.aggregate_info
    names = []
    for (test_set, metric), table in report.aggregate.groupby(["test_set", "metric"], sort=False):
        suffix = "" if test_set == IN_RANGE else f"-{test_set}"
        title = f"{aggregate_title(metric)}, test set {test_set}"
        normalization = info["normalisation"]
        taus, profiles = aggregate_profiles(report, test_set, metric)
        path = out / f"profile-{metric}{suffix}.png"
        plots.plot_performance_profile(
            {m: tuple(e) for m, e in profiles.items()},
            taus,
            path,
            normalization=normalization.removesuffix(", per task and test set"),
            title=f"performance profiles: {title}",
        )
        names.append(path.name)
        path = out / f"aggregate-{metric}{suffix}.png"
        plots.plot_aggregate_intervals(
            table, path, normalization=normalization, title=f"across tasks: {title}"
        )
        names.append(path.name)
        if len(table) > 1:
            path = out / f"improvement-{metric}{suffix}.png"
            plots.plot_probability_of_improvement(
                table,
                path,
                reference=info["reference"],
                title=f"P(method > DR-G): {title}",
            )
            names.append(path.name)
    return names
