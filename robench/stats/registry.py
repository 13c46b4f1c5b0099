"""The metric registry: every metric a report, a claim, a curve, a figure, TensorBoard or
``robench evaluate`` shows is registered here once, with its name, its function of a set of
test returns, its labels, the preference degree k it stands for, and its direction.

A metric is a fixed entry (``worst10``, ``cvar5``) or one of a family whose name carries its
parameter (``E<k>``: ``E0``, ``E1``, ``E2.5``). :func:`metric` resolves either. Adding a
metric is one :func:`register` call (or one entry in :data:`METRICS`): the report's tables
(``--full`` for one that is not among the paper's), its CSVs, its figures and ``claims`` take
it from here.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robench import metrics as m

__all__ = [
    "METRICS",
    "PAPER",
    "Metric",
    "curve_metrics",
    "full_metrics",
    "is_metric",
    "metric",
    "register",
]


@dataclass(frozen=True)
class Metric:
    """One metric of a set of test returns.

    Attributes:
        name: Its key in tables and CSVs (``E1``, ``worst10``).
        label: How it reads in a heading (``E_1``, ``worst 10%``).
        title: The title of its table in a report.
        short: Its title in the statistics across tasks.
        value: Returns ``(n,)`` to the metric.
        k: The preference degree of an E_k (None: not an E_k).
        train_k: The k of the UOR trials it judges (the paper: E_k's own k; the worst 10% at
            k = 21, Table 4).
        higher_is_better: Its direction (every return metric: True).
        full_only: Shown by ``robench report --full`` only (not one of the paper's).
        curve: ``(training curve column, panel title)`` when learning curves show it: a panel
            of the training and held-out curve figures, a ``validation/`` scalar in
            TensorBoard (None: tables only). The column is ``curve.csv``'s, which the
            trainer writes; a metric without one has no training panel.
    """

    name: str
    label: str
    title: str
    short: str
    value: Callable[[np.ndarray], float]
    k: float | None
    train_k: float
    higher_is_better: bool = True
    full_only: bool = False
    curve: tuple[str, str] | None = None

    def __call__(self, returns) -> float:
        return float(self.value(np.asarray(returns, dtype=np.float64)))


def _e(
    k: float,
    title: str | None = None,
    short: str | None = None,
    curve: tuple[str, str] | None = None,
) -> Metric:
    label = f"E_{k:g}"
    return Metric(
        name=f"E{k:g}",
        label=label,
        title=title or f"{label}: expected worst of {k + 1:g} environments (UOR at the closest k)",
        short=short or f"{label} (UOR at the closest k)",
        value=lambda r: m.uor(r, k),
        k=float(k),
        train_k=float(k),
        curve=curve,
    )


METRICS: dict[str, Metric] = {}
"""The fixed entries, in the order reports show them."""


def register(entry: Metric) -> Metric:
    """Add a metric (its name must be new); returns it."""
    if entry.name in METRICS:
        raise ValueError(f"metric {entry.name!r} is registered already")
    METRICS[entry.name] = entry
    return entry


_E = re.compile(r"E(\d+(?:\.\d+)?)")

register(_e(0, "E_0: average return (UOR methods trained at k = 0; paper Table 3)",
            "E_0 (UOR at k = 0)", curve=("mean_return", "E_0 (mean return)")))  # fmt: skip
register(_e(1, "E_1: expected worse of two environments (UOR at k = 1; paper Table 2)",
            "E_1 (UOR at k = 1)", curve=("e1", "E_1")))  # fmt: skip
register(_e(21, "E_21: expected worst of 22 environments (UOR at k = 21)", "E_21 (UOR at k = 21)"))
register(Metric(
    name="worst10", label="worst 10%",
    title="Worst 10% of test returns (UOR at k = 21; paper Table 4)",
    short="worst 10% (UOR at k = 21)",
    value=lambda r: m.worst_fraction(r, 0.1), k=None, train_k=21.0,
    curve=("worst10", "worst 10%"),
))  # fmt: skip
register(Metric(
    name="cvar5", label="CVaR 5%",
    title="CVaR 5%: mean of the worst 5% of test returns (UOR at k = 21)",
    short="CVaR 5% (UOR at k = 21)",
    value=lambda r: m.worst_fraction(r, 0.05), k=None, train_k=21.0, full_only=True,
))  # fmt: skip

PAPER = ("E0", "E1", "E21", "worst10")
"""The paper's metrics: every report shows them."""


def curve_metrics() -> tuple[Metric, ...]:
    """The metrics learning curves show, in registry order: each a panel of the training and
    held-out curve figures and a ``validation/`` scalar in TensorBoard."""
    return tuple(e for e in METRICS.values() if e.curve is not None)


def metric(name: str) -> Metric:
    """The metric called ``name``: a registered one, or ``E<k>`` for any k >= 0.

    Raises:
        KeyError: no such metric (the message names the registered ones).
    """
    if name in METRICS:
        return METRICS[name]
    found = _E.fullmatch(name)
    if found:
        return _e(float(found.group(1)))
    raise KeyError(f"no metric {name!r}: E<k> (E0, E1, E21, …) or one of {', '.join(METRICS)}")


def is_metric(name: str) -> bool:
    """Whether :func:`metric` knows ``name``."""
    try:
        metric(name)
    except KeyError:
        return False
    return True


def full_metrics() -> tuple[str, ...]:
    """The registered metrics a ``--full`` report adds to the paper's."""
    return tuple(n for n, e in METRICS.items() if e.full_only)
