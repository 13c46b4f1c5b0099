"""Inference for claims: bootstrap p-values, Holm's correction, a bootstrap that resamples the
normalising reference too, the ART slope of the paper's Figures 5-6, and the coverage of an
interval at a given number of seeds, simulated rather than assumed.

Everything here is plain numpy on arrays of runs; :mod:`robench.report.claims` builds the
claims table from it. The conventions:

- A **comparison** is a statistic (an IQM difference, a slope) whose replicates come from a
  stratified bootstrap (runs resampled within each task). Its percentile interval is read at
  95%, and its two one-sided bootstrap p-values against a threshold ``t`` are
  ``p_above = (1 + #{d* <= t}) / (B + 1)`` (evidence that the statistic lies above ``t``) and
  ``p_below = (1 + #{d* >= t}) / (B + 1)``. ``p_above < 0.025`` is, up to the ``+ 1``, the
  interval's lower end lying above ``t``.
- **Holm** adjusts a family of such p-values (:func:`holm`); a verdict survives it when its
  adjusted p-value stays below the one-sided 0.025.
- **Normalisation with uncertainty.** A score is normalised per task as ``(x − low) / (high −
  low)``, where ``high`` (and ``low``) may be the mean of a method's runs (DR-G's). Treating that
  mean as exact understates the uncertainty; :func:`renormalised_replicates` resamples the
  reference's runs in every replicate too (with the same draws as the comparator's when the
  comparator *is* the reference).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from robench.stats.aggregate import Estimate, iqm_batched

__all__ = [
    "ALPHA",
    "Reference",
    "TaskRuns",
    "art_groups",
    "art_slope",
    "art_slope_replicates",
    "holm",
    "interval_coverage",
    "p_values",
    "percentile_interval",
    "renormalized_replicates",
]

ALPHA = 0.025
"""One-sided level of every test: a two-sided 95% interval's tail."""


def holm(pvalues: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjustment of a family of p-values (NaN stays NaN, and is left out of
    the family's size): the adjusted ``p_(i) = max_{j <= i} min(1, (m − j + 1) p_(j))`` in the
    order of the sorted p-values, returned in the input's order."""
    p = np.asarray(pvalues, dtype=float)
    out = np.full(p.shape, np.nan)
    ok = np.flatnonzero(np.isfinite(p))
    if ok.size == 0:
        return out
    order = ok[np.argsort(p[ok], kind="stable")]
    m = ok.size
    scaled = np.minimum(1.0, (m - np.arange(m)) * p[order])
    out[order] = np.maximum.accumulate(scaled)
    return out


def p_values(replicates: np.ndarray, threshold: float) -> tuple[float, float]:
    """``(p_above, p_below)``: the one-sided bootstrap p-values that the statistic lies above
    and below ``threshold`` (see the module's docstring)."""
    d = np.asarray(replicates, dtype=float)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return float("nan"), float("nan")
    b = d.size
    return (1 + np.sum(d <= threshold)) / (b + 1), (1 + np.sum(d >= threshold)) / (b + 1)


def percentile_interval(point: float, replicates: np.ndarray, confidence: float = 0.95) -> Estimate:
    """The point with the percentile interval of its replicates (NaN replicates dropped)."""
    d = np.asarray(replicates, dtype=float)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return Estimate(float(point), float("nan"), float("nan"))
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(d, [alpha, 1.0 - alpha])
    return Estimate(float(point), float(low), float(high))


@dataclass(frozen=True)
class Reference:
    """One end of a task's normalisation: a fixed number, or the mean of a method's runs.

    Attributes:
        value: The number (used when ``runs`` is None).
        runs: The raw runs whose mean it is; resampled in every replicate.
        shares: ``"x"`` or ``"y"`` when those runs *are* the compared method's or the
            comparator's (then they are resampled with the same draws); ``""`` otherwise.
    """

    value: float = 0.0
    runs: np.ndarray | None = None
    shares: str = ""

    def mean(self) -> float:
        return float(self.value if self.runs is None else np.mean(self.runs))


@dataclass(frozen=True)
class TaskRuns:
    """One task of a comparison: the raw runs of the method (``x``) and of the comparator
    (``y``), and the task's two references."""

    x: np.ndarray
    y: np.ndarray
    low: Reference
    high: Reference

    def normalized(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = self.low.mean(), self.high.mean()
        return (self.x - lo) / (hi - lo), (self.y - lo) / (hi - lo)


def _ref_replicates(ref: Reference, draws: dict[str, np.ndarray], rng, reps: int) -> np.ndarray:
    """``(reps, 1)``: the reference's value in each replicate."""
    if ref.runs is None:
        return np.full((reps, 1), float(ref.value))
    runs = np.asarray(ref.runs, dtype=float)
    idx = draws.get(ref.shares)
    if idx is None or idx.shape[1] != runs.size:
        idx = rng.integers(0, runs.size, size=(reps, runs.size))
    return runs[idx].mean(axis=1, keepdims=True)


def renormalized_replicates(
    tasks: Mapping[str, TaskRuns],
    statistic: Callable[[list[np.ndarray], list[np.ndarray]], np.ndarray],
    *,
    reps: int = 2000,
    seed: int | np.random.SeedSequence = 0,
) -> tuple[float, np.ndarray]:
    """A statistic of normalised scores and its stratified-bootstrap replicates, the
    references' runs resampled in every replicate.

    Args:
        tasks: Per task (sorted by name), its runs and references.
        statistic: Of the per-task ``(B, n_x)`` and ``(B, n_y)`` normalised scores, ``(B,)``
            (e.g. ``lambda xs, ys: iqm_batched(xs) - iqm_batched(ys)``).
        reps: Replicates.
        seed: Seed of the resampling.

    Returns:
        ``(point, replicates)``: the statistic on the data, normalised by the references'
        means, and its ``(reps,)`` replicates.
    """
    names = sorted(tasks)
    xs0, ys0 = zip(*(tasks[t].normalized() for t in names))
    point = float(statistic([x[None, :] for x in xs0], [y[None, :] for y in ys0])[0])
    rng = np.random.default_rng(seed)
    xs, ys = [], []
    for t in names:
        task = tasks[t]
        x, y = np.asarray(task.x, float), np.asarray(task.y, float)
        draws = {
            "x": rng.integers(0, x.size, size=(reps, x.size)),
            "y": rng.integers(0, y.size, size=(reps, y.size)),
        }
        lo = _ref_replicates(task.low, draws, rng, reps)
        hi = _ref_replicates(task.high, draws, rng, reps)
        with np.errstate(divide="ignore", invalid="ignore"):
            xs.append((x[draws["x"]] - lo) / (hi - lo))
            ys.append((y[draws["y"]] - lo) / (hi - lo))
    return point, np.asarray(statistic(xs, ys), dtype=float)


def iqm_difference_of(xs: list[np.ndarray], ys: list[np.ndarray]) -> np.ndarray:
    """The IQM difference across tasks, per replicate (a ``statistic`` for the above)."""
    return iqm_batched(xs) - iqm_batched(ys)


def mean_difference_of(xs: list[np.ndarray], ys: list[np.ndarray]) -> np.ndarray:
    """The difference of the means, averaged over tasks (one task: that task's), per replicate."""
    return np.mean([x.mean(axis=1) - y.mean(axis=1) for x, y in zip(xs, ys)], axis=0)


# ---------------------------------------------------------------------------------------------
# the effect of k: the paper's ART curves (Figures 5 and 6)


def art_groups(returns: np.ndarray, groups: int = 10) -> np.ndarray:
    """Average return of the trajectories (ART) in each of ``groups`` equal-size groups of the
    returns sorted ascending (group 1: the lowest). ``(n,)`` → ``(groups,)``."""
    r = np.sort(np.asarray(returns, dtype=float))
    if r.size < groups:
        raise ValueError(f"ART needs at least {groups} returns, got {r.size}")
    return np.array([chunk.mean() for chunk in np.array_split(r, groups)])


def art_slope(low_k: np.ndarray, high_k: np.ndarray, groups: int = 10) -> float:
    """The least-squares slope, over the group index 1..``groups``, of the normalised ART
    difference ``(ART_high − ART_low) / |ART_low|`` (the paper's curves): below 0 when the
    larger k gains most, or loses least, on the poorer trajectories."""
    a, b = art_groups(low_k, groups), art_groups(high_k, groups)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _slope_of((b - a) / np.abs(a))


def _slope_of(d: np.ndarray) -> float:
    g = np.arange(1, d.size + 1, dtype=float)
    return float(np.sum((g - g.mean()) * (d - d.mean())) / np.sum((g - g.mean()) ** 2))


def art_slope_per_seed(
    low_k: Sequence[np.ndarray], high_k: Sequence[np.ndarray], groups: int = 10
) -> float:
    """:func:`art_slope` with each seed's returns sorted into ``groups`` on their own, the
    group means then averaged over seeds, so that a group holds every seed's poorer
    trajectories rather than mostly the poor seeds' (pooled sorting puts a bimodal study's
    weak seeds in the low groups)."""
    a = np.mean([art_groups(r, groups) for r in low_k], axis=0)
    b = np.mean([art_groups(r, groups) for r in high_k], axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _slope_of((b - a) / np.abs(a))


def art_slope_replicates(
    low_k: Sequence[np.ndarray],
    high_k: Sequence[np.ndarray],
    groups: int = 10,
    *,
    reps: int = 2000,
    seed: int | np.random.SeedSequence = 0,
    per_seed: bool = False,
) -> tuple[float, np.ndarray]:
    """:func:`art_slope` of the test returns pooled over seeds (``per_seed``:
    :func:`art_slope_per_seed`), and its bootstrap replicates: the seeds (each an array of its
    test returns) of each k resampled with replacement, their returns pooled again (or
    grouped per seed again)."""
    rng = np.random.default_rng(seed)

    def slope(lo, hi) -> float:
        if per_seed:
            return art_slope_per_seed(lo, hi, groups)
        return art_slope(np.concatenate(lo), np.concatenate(hi), groups)

    point = slope(list(low_k), list(high_k))
    out = np.empty(reps)
    for b in range(reps):
        lo = [low_k[i] for i in rng.integers(0, len(low_k), len(low_k))]
        hi = [high_k[i] for i in rng.integers(0, len(high_k), len(high_k))]
        out[b] = slope(lo, hi)
    return point, out


# ---------------------------------------------------------------------------------------------
# coverage at this number of seeds


def interval_coverage(
    pools: Mapping[str, np.ndarray],
    n: int,
    statistic: Callable[[list[np.ndarray], list[np.ndarray]], np.ndarray],
    *,
    sims: int = 200,
    reps: int = 500,
    seed: int = 0,
    confidence: float = 0.95,
) -> float:
    """How often the nominal percentile interval of a difference covers the truth, simulated
    under no difference at ``n`` runs a side: in each simulation both sides draw ``n`` runs per
    task from the same pool (the task's own scores, centred), so the true difference is 0;
    the share of simulations whose bootstrap interval holds 0."""
    rng = np.random.default_rng(seed)
    names = sorted(pools)
    alpha = (1.0 - confidence) / 2.0
    hits = 0
    for _ in range(sims):
        xs, ys = [], []
        for t in names:
            pool = np.asarray(pools[t], dtype=float)
            x, y = pool[rng.integers(0, pool.size, n)], pool[rng.integers(0, pool.size, n)]
            xs.append(x[rng.integers(0, n, size=(reps, n))])
            ys.append(y[rng.integers(0, n, size=(reps, n))])
        low, high = np.quantile(statistic(xs, ys), [alpha, 1.0 - alpha])
        hits += bool(low <= 0.0 <= high)
    return hits / sims
