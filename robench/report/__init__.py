"""The report layer: from a results store to tables, statistics, figures and text.

- :mod:`~robench.report.tables`: the paper's tables from the trials' ``eval.csv`` (the
  matching rule of Tables 2–4), per test set, with per-task bootstrap statistics;
- :mod:`~robench.report.diagnostics`: what each method did in training (kept fraction, ESS,
  weight concentration, final training return);
- :mod:`~robench.report.references`: what normalises scores across tasks (the random policy,
  cached per store; a method's mean; a number);
- :mod:`~robench.report.across_tasks`: the statistics across tasks (IQM, mean, P(improvement),
  performance profiles) on the normalised scores;
- :mod:`~robench.report.build`: :func:`build_report`, which assembles all of the above;
- :mod:`~robench.report.names`: labels and order of methods, tasks and test sets;
- :mod:`~robench.report.render`: rich, Markdown, LaTeX and CSV; :mod:`~robench.report.plots`:
  the figures.

It reads the store through the study layer (:mod:`robench.study.store`, the trial records) and
never trains: nothing here changes a number a trial produced.
"""

from __future__ import annotations

from robench.evaluate import random_policy_returns
from robench.report.across_tasks import aggregate_profiles, aggregate_scores
from robench.report.build import build_report
from robench.report.diagnostics import training_diagnostics
from robench.report.names import method_label, task_label
from robench.report.references import (
    REFERENCES_FILE,
    normalization_sentence,
    random_reference_returns,
    suite_references,
)
from robench.report.tables import Report, paper_tables, rank_agreement, test_set_view, trial_scores
from robench.study.provenance import trial_provenance
from robench.study.report_block import (
    BASELINE,
    RANDOM,
    References,
    ReportError,
    parse_reference_options,
    parse_report_block,
)

__all__ = [
    "BASELINE",
    "RANDOM",
    "REFERENCES_FILE",
    "References",
    "Report",
    "ReportError",
    "aggregate_profiles",
    "aggregate_scores",
    "build_report",
    "method_label",
    "normalization_sentence",
    "paper_tables",
    "parse_reference_options",
    "parse_report_block",
    "random_policy_returns",
    "random_reference_returns",
    "rank_agreement",
    "suite_references",
    "task_label",
    "test_set_view",
    "training_diagnostics",
    "trial_provenance",
    "trial_scores",
]
