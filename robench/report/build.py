"""``build_report``: a store's tables, statistics, diagnostics, provenance and statistics
across tasks, assembled in one :class:`~robench.report.tables.Report`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from robench.registry import did_you_mean
from robench.report.across_tasks import add_aggregates
from robench.report.diagnostics import entropy_warnings, training_diagnostics
from robench.report.names import METHOD_ORDER, TASK_ORDER, TEST_SET_ORDER, ordered
from robench.report.tables import Report, metric_specs, per_task_tables, trial_scores
from robench.study.provenance import trial_provenance
from robench.study.report_block import References, ReportError


def build_report(
    root: str | Path,
    suite: str | None = None,
    ks: tuple[float, ...] = (),
    seed: int = 0,
    n_resamples: int = 2000,
    test_set: str | None = None,
    *,
    aggregate: bool = True,
    references: References | None = None,
    tasks: Sequence[str] | None = None,
    metrics: tuple[str, ...] = (),
) -> Report:
    """Tables and statistics of a store (the matching rule: :mod:`robench.report.tables`).

    Args:
        root: The results folder.
        suite: Restrict to one suite.
        ks: Extra E_k metrics to report.
        seed: Seed of the bootstrap (reproducible CIs; each test set's bootstrap starts from
            it, so a set's statistics do not depend on which other sets are reported).
        n_resamples: Bootstrap replicates (per task and across tasks).
        test_set: Report this test set only; None: every set the finished trials have.
        aggregate: Also compute the statistics across tasks (normalised scores, IQM, mean,
            P(improvement over DR-G)); a ``random`` reference runs a random policy on each
            task's test sets once and caches its returns in ``<suite>/references.json``.
        references: The references that normalise the scores, over the suite file's
            ``report:`` block (:func:`~robench.report.references.suite_references`), over
            the defaults (``random`` = 0, ``dr-g`` = 1).
        tasks: Report these tasks only (e.g. those every method has finished, while a study
            is still running); None: all the suite's.

    Raises:
        ReportError: nothing to report, or no trial has ``test_set``, or the references
            name a method or task the report lacks or are equal (code 2).
    """
    scores, planned, notes = trial_scores(root, suite, ks, metrics)
    if tasks is not None:
        unknown = sorted(set(tasks) - set(planned["task"]))
        if unknown:
            raise ReportError(
                f"task {unknown[0]!r} is not in this suite"
                f"{did_you_mean(unknown[0], sorted(set(planned['task'])))}",
            )
        planned = planned[planned["task"].isin(tasks)]
        scores = scores[scores["task"].isin(tasks)] if len(scores) else scores
    test_sets = ordered(scores["test_set"], TEST_SET_ORDER)
    if test_set is not None:
        if test_set not in test_sets:
            raise ReportError(
                f"no finished trial was evaluated on test set {test_set!r}"
                f"{did_you_mean(test_set, test_sets)}",
            )
        test_sets = [test_set]
        scores = scores[scores["test_set"] == test_set]
    specs = metric_specs(ks, metrics)
    rows, stat_rows = [], []
    tasks = ordered(planned["task"], TASK_ORDER)
    method_names = ordered(planned["method"], METHOD_ORDER)
    for name in test_sets:
        rng = np.random.default_rng(seed)
        set_rows, set_stats = per_task_tables(
            scores[scores["test_set"] == name],
            planned,
            specs,
            tasks,
            method_names,
            rng,
            n_resamples,
        )
        rows += [{**r, "test_set": name} for r in set_rows]
        stat_rows += [{**r, "test_set": name} for r in set_stats]
    table = pd.DataFrame(rows)
    failed = int((planned["status"] == "failed").sum())
    missing = int(planned["status"].isin(["missing", "incomplete"]).sum())
    if failed or missing:
        notes.append(
            f"{failed} failed and {missing} missing or incomplete "
            f"{'trial' if failed + missing == 1 else 'trials'} of "
            f"{len(planned)} planned are left out of every mean (n shows what counts)."
        )
    report = Report(
        table,
        pd.DataFrame(stat_rows),
        scores,
        planned,
        list(specs),
        tasks,
        method_names,
        notes,
        test_sets,
    )
    report.diagnostics = training_diagnostics(planned)
    report.notes += entropy_warnings(report.diagnostics)
    report.provenance = trial_provenance(planned)
    if aggregate:
        add_aggregates(report, root, references, seed, n_resamples, build=build_report)
    return report
