"""Aggregate statistics across tasks: per-task normalisation, the interquartile mean (IQM)
and mean over tasks and seeds, the average probability of improvement, performance
profiles, and stratified-bootstrap confidence intervals of each. numpy only.

These are the estimators of rliable (Agarwal et al., "Deep RL at the Edge of the Statistical
Precipice", NeurIPS 2021), computed here because rliable does not import beside pandas ≥ 3.

**Scores.** One method's scores are a mapping ``task → (runs,)`` array: one number per run
(seed) of each task, for example each trial's E_1 after :func:`normalize_scores`. Tasks may
have different numbers of runs. rliable takes a ``runs × tasks`` matrix instead; with the same
number of runs on every task, every function here equals rliable's on that matrix.

**Each task weighs the same** (a choice rliable never has to make, its matrix being
rectangular): a run of task t carries weight 1 / (T · n_t), T tasks, n_t runs of task t. The
mean is the mean of the task means, the IQM trims a quarter of the *weight* from each end,
and a performance profile averages the per-task fractions. So a task with ten seeds does not
outvote a task that lost two of its five trials.

**Stratified bootstrap.** Each replicate resamples, for every task on its own, n_t runs with
replacement from that task's n_t runs (independently for each method compared), recomputes
the statistic, and the interval is the percentile interval of the replicates (rliable's
default). The runs are resampled, the tasks are not: the interval is the uncertainty of a
rerun with other seeds on the same tasks. Draws go task by task in sorted task-name order,
so a result depends on the seed and the data, not on the order of a dict.

**Cost.** The module's own statistics are vectorised over replicates. With 6 tasks × 10 runs
and the default 2000 replicates, one interval takes ~7 ms (IQM), ~1 ms (mean), ~5 ms
(probability of improvement), ~25 ms (a 101-point profile), and :func:`aggregate_table` ~10 ms
per method (measured on one core of the development machine). A statistic of your own is
called once per replicate (~75 ms per 2000 for the mean).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping, Sequence
from typing import NamedTuple

import numpy as np
import pandas as pd

from robench import metrics
from robench._typing import is_integer

__all__ = [
    "Estimate",
    "aggregate_iqm",
    "aggregate_mean",
    "aggregate_table",
    "average_probability_of_improvement",
    "bootstrap_replicates",
    "iqm_difference",
    "iqm_difference_interval",
    "iqm_interval",
    "mean_interval",
    "normalize_scores",
    "performance_profile",
    "performance_profile_interval",
    "probability_of_improvement_interval",
    "stratified_bootstrap",
]

Scores = Mapping[str, Sequence[float] | np.ndarray]
"""One method's scores: task → ``(runs,)`` scores (runs may differ between tasks)."""

Seed = int | Sequence[int] | np.random.SeedSequence | np.random.Generator

# A run sits inside the quarter cut off by the IQM when the weight up to it is within this
# relative tolerance of 1/4: float sums such as 3 × (1/12) then count as exactly 1/4.
_QUARTER = 0.25 * (1.0 + 1e-9)
# Largest boolean comparison block (elements) built at once for the probability of improvement.
_BLOCK = 4_000_000


class Estimate(NamedTuple):
    """A point estimate and its confidence interval (floats, or arrays for a profile)."""

    point: float | np.ndarray
    low: float | np.ndarray
    high: float | np.ndarray


# ---------------------------------------------------------------------------------------------
# validation


def _runs(scores: Scores, who: str = "scores") -> dict[str, np.ndarray]:
    """``scores`` as {task: finite float (runs,) array}, tasks in sorted order."""
    if not isinstance(scores, Mapping):
        raise TypeError(
            f"{who} must be a mapping task -> (runs,) scores, got {type(scores).__name__}"
        )
    if not scores:
        raise ValueError(f"{who}: no tasks")
    out = {}
    for task in sorted(scores, key=str):
        a = np.asarray(scores[task], dtype=float)
        if a.ndim != 1:
            raise ValueError(
                f"{who}: task {task!r} must hold a 1-D array of runs, got shape {a.shape}"
            )
        if a.size == 0:
            raise ValueError(f"{who}: task {task!r} has no runs")
        if not np.isfinite(a).all():
            raise ValueError(f"{who}: task {task!r} has a non-finite score (NaN or inf)")
        out[task] = a
    return out


def _same_tasks(samples: Sequence[dict[str, np.ndarray]], names: Sequence[str]) -> None:
    first = set(samples[0])
    for sample, name in zip(samples[1:], names[1:]):
        if set(sample) != first:
            missing = sorted(first - set(sample), key=str)
            extra = sorted(set(sample) - first, key=str)
            raise ValueError(
                f"{name} and {names[0]} must cover the same tasks: {name} lacks {missing}, "
                f"has extra {extra}; compare methods on their common tasks only"
            )


def _reference(ref: Mapping[str, float] | float, task: str, name: str) -> float:
    if isinstance(ref, Mapping):
        if task not in ref:
            raise ValueError(
                f"normalize_scores: no {name} reference for task {task!r} "
                f"(references given for {sorted(ref, key=str)})"
            )
        value = ref[task]
    else:
        value = ref
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(
            f"normalize_scores: the {name} reference of task {task!r} must be a number, "
            f"got {value!r}"
        ) from None
    if not np.isfinite(value):
        raise ValueError(f"normalize_scores: the {name} reference of task {task!r} is {value}")
    return value


def normalize_scores(
    scores: Scores, low: Mapping[str, float] | float, high: Mapping[str, float] | float
) -> dict[str, np.ndarray]:
    """Scores normalised per task by two fixed references: (x − low_t) / (high_t − low_t).

    For example ``low`` = the random policy's mean score on each task and ``high`` = DR-G's
    mean, so that 0 reads "as good as acting at random" and 1 "as good as DR-G on average".
    Say which in every figure and table (:func:`robench.report.plots.plot_performance_profile` takes
    the sentence).

    Args:
        scores: task → ``(runs,)`` raw scores.
        low: The score mapped to 0: one number per task (a mapping), or one for all tasks.
        high: The score mapped to 1, likewise; must be above ``low`` on every task.

    Returns:
        task → ``(runs,)`` normalised scores, tasks in the order of ``scores``.

    Raises:
        ValueError: naming the task, when a reference is missing or not finite, when
            ``high <= low`` (the normalised scale would divide by zero or reverse the order
            of the methods), or when a score is not finite.
    """
    runs = _runs(scores)
    out = {}
    for task in scores:
        lo = _reference(low, task, "low")
        hi = _reference(high, task, "high")
        if not hi > lo:
            raise ValueError(
                f"normalize_scores: task {task!r}: the high reference ({hi:g}) must be above "
                f"the low reference ({lo:g}); "
                + (
                    "they are equal, so the normalised score would divide by zero"
                    if hi == lo
                    else "otherwise a better raw score would normalise lower"
                )
                + ". Choose other references for this task"
            )
        out[task] = (runs[task] - lo) / (hi - lo)
    return out


# ---------------------------------------------------------------------------------------------
# statistics, batched: each takes per-task arrays shaped (B, n_t) (B = replicates, tasks in
# sorted order) and returns (B,) or (B, K)


def _iqm_batched(tasks: list[np.ndarray]) -> np.ndarray:
    values = np.concatenate(tasks, axis=1)
    w = np.concatenate([np.full(a.shape[1], 1.0 / (len(tasks) * a.shape[1])) for a in tasks])
    weights = np.broadcast_to(w, values.shape)
    # Sort by value, ties by weight, so that which of two tied runs of unequal weight is cut
    # does not depend on the order of the input.
    order = np.lexsort((weights, values), axis=-1)
    v = np.take_along_axis(values, order, axis=-1)
    ws = np.take_along_axis(weights, order, axis=-1)
    up_to = np.cumsum(ws, axis=-1)  # weight of this run and all below it
    from_here = np.cumsum(ws[:, ::-1], axis=-1)[:, ::-1]  # this run and all above it
    kept = np.where((up_to > _QUARTER) & (from_here > _QUARTER), ws, 0.0)
    return (kept * v).sum(axis=-1) / kept.sum(axis=-1)


def iqm_batched(tasks: list[np.ndarray]) -> np.ndarray:
    """:func:`aggregate_iqm` per replicate: per-task ``(B, n_t)`` runs (tasks in sorted order)
    → ``(B,)``."""
    return _iqm_batched(tasks)


def _mean_batched(tasks: list[np.ndarray]) -> np.ndarray:
    return np.mean([a.mean(axis=1) for a in tasks], axis=0)


def _iqm_and_mean_batched(tasks: list[np.ndarray]) -> np.ndarray:
    return np.stack([_iqm_batched(tasks), _mean_batched(tasks)], axis=-1)


def _poi_task(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) + ½ P(X = Y) over all pairs of runs, per replicate: (B, n), (B, m) → (B,)."""
    out = np.empty(x.shape[0])
    step = max(1, _BLOCK // (x.shape[1] * y.shape[1]))
    for s in range(0, x.shape[0], step):
        a, b = x[s : s + step, :, None], y[s : s + step, None, :]
        out[s : s + step] = ((a > b).mean(axis=(1, 2))) + 0.5 * (a == b).mean(axis=(1, 2))
    return out


def _poi_batched(xs: list[np.ndarray], ys: list[np.ndarray]) -> np.ndarray:
    return np.mean([_poi_task(x, y) for x, y in zip(xs, ys)], axis=0)


def _profile_batched(tasks: list[np.ndarray], taus: np.ndarray) -> np.ndarray:
    return np.mean([(a[:, :, None] > taus).mean(axis=1) for a in tasks], axis=0)


def _taus(taus: Sequence[float] | np.ndarray) -> np.ndarray:
    t = np.asarray(taus, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.isfinite(t).all():
        raise ValueError("taus must be a non-empty 1-D sequence of finite thresholds")
    return t


def _one(samples: dict[str, np.ndarray]) -> list[np.ndarray]:
    return [a[None, :] for a in samples.values()]


# ---------------------------------------------------------------------------------------------
# point estimates


def aggregate_iqm(scores: Scores) -> float:
    """Interquartile mean over all runs of all tasks, each task weighing the same.

    The runs of all tasks are pooled and sorted, a run of task t weighing 1 / (T · n_t); whole
    runs are cut from each end while the weight cut stays ≤ 1/4, and the weighted mean of the
    rest is returned. With n runs on every task this is rliable's ``aggregate_iqm``,
    ``scipy.stats.trim_mean(matrix, 0.25, axis=None)``, i.e. :func:`robench.metrics.iqm` of the
    ``runs × tasks`` matrix: ``int(0.25 · N)`` values cut from each end of the N = n · T
    values, no fractional weights (N = 10 keeps the middle 6, not 5).

    Args:
        scores: task → ``(runs,)`` scores.

    Returns:
        The IQM as a float.
    """
    return float(_iqm_batched(_one(_runs(scores)))[0])


def aggregate_mean(scores: Scores) -> float:
    """Mean over tasks of each task's mean score (rliable's ``aggregate_mean``).

    Args:
        scores: task → ``(runs,)`` scores.

    Returns:
        (1/T) Σ_t mean(scores[t]) as a float.
    """
    return float(_mean_batched(_one(_runs(scores)))[0])


def average_probability_of_improvement(x: Scores, y: Scores) -> float:
    """P(X > Y) averaged over tasks (rliable's ``probability_of_improvement``).

    On each task, the probability that a random run of X scores above a random run of Y, ties
    counting one half: (#{(i, j): x_i > y_j} + ½ #{(i, j): x_i = y_j}) / (n · m), the
    Mann–Whitney U of X over (n · m); then the mean of that over the tasks.

    Args:
        x: task → ``(n_t,)`` scores of method X.
        y: task → ``(m_t,)`` scores of method Y, on the same tasks (run counts may differ).

    Returns:
        A float in [0, 1]; 0.5 means neither is better.
    """
    xs, ys = _runs(x, "x"), _runs(y, "y")
    _same_tasks([xs, ys], ["x", "y"])
    return float(np.mean([metrics.probability_of_improvement(xs[t], ys[t]) for t in xs]))


def performance_profile(scores: Scores, taus: Sequence[float] | np.ndarray) -> np.ndarray:
    """Score distribution: the fraction of runs whose score is strictly above each threshold.

    rliable's run-score distribution, with each task weighing the same:
    F(τ) = (1/T) Σ_t #{i: x_ti > τ} / n_t. With equal run counts this is the fraction of all
    runs × tasks above τ.

    Args:
        scores: task → ``(runs,)`` (normalised) scores.
        taus: ``(K,)`` thresholds.

    Returns:
        ``(K,)`` fractions in [0, 1], non-increasing in τ.
    """
    return _profile_batched(_one(_runs(scores)), _taus(taus))[0]


# ---------------------------------------------------------------------------------------------
# stratified bootstrap


def iqm_difference(x: Scores, y: Scores) -> float:
    """:func:`aggregate_iqm` of X minus that of Y (both on the same tasks): how far X's
    interquartile mean lies above Y's, in normalised score."""
    xs, ys = _runs(x, "x"), _runs(y, "y")
    _same_tasks([xs, ys], ["x", "y"])
    return float(_iqm_batched(_one(xs))[0] - _iqm_batched(_one(ys))[0])


def _iqm_difference_batched(xs: list[np.ndarray], ys: list[np.ndarray]) -> np.ndarray:
    return _iqm_batched(xs) - _iqm_batched(ys)


_BATCHED: dict[Callable, Callable] = {
    aggregate_iqm: _iqm_batched,
    iqm_difference: _iqm_difference_batched,
    aggregate_mean: _mean_batched,
    average_probability_of_improvement: _poi_batched,
}


def _resample(
    samples: Sequence[dict[str, np.ndarray]], reps: int, rng: np.random.Generator
) -> list[list[np.ndarray]]:
    """Per score mapping, per task (sorted): ``(reps, n_t)`` runs drawn with replacement."""
    return [
        [a[rng.integers(0, a.size, size=(reps, a.size))] for a in sample.values()]
        for sample in samples
    ]


def _check_reps(reps: int, confidence: float | None = None) -> None:
    if not is_integer(reps) or reps < 1:
        raise ValueError(f"reps must be a whole number >= 1, got {reps!r}")
    if confidence is not None and not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")


def _replicates(
    batched: Callable, samples: list[dict[str, np.ndarray]], reps: int, seed: Seed
) -> np.ndarray:
    return batched(*_resample(samples, reps, np.random.default_rng(seed)))


def _interval(
    batched: Callable,
    samples: list[dict[str, np.ndarray]],
    reps: int,
    seed: Seed,
    confidence: float,
) -> Estimate:
    _check_reps(reps, confidence)
    point = batched(*[_one(s) for s in samples])[0]
    boot = _replicates(batched, samples, reps, seed)
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(boot, [alpha, 1.0 - alpha], axis=0)
    if np.ndim(point) == 0:
        return Estimate(float(point), float(low), float(high))
    return Estimate(point, low, high)


def _prepare(statistic: Callable, scores: Sequence[Scores]):
    if not scores:
        raise ValueError("give the statistic at least one score mapping")
    names = ["scores"] if len(scores) == 1 else [f"scores[{i}]" for i in range(len(scores))]
    samples = [_runs(s, n) for s, n in zip(scores, names)]
    _same_tasks(samples, names)
    batched = _BATCHED.get(statistic)
    if batched is None:
        # Any other statistic of score mappings: called once per replicate.
        def batched(*resampled):
            tasks = list(samples[0])
            return np.array(
                [
                    statistic(*({t: r[k][b] for k, t in enumerate(tasks)} for r in resampled))
                    for b in range(resampled[0][0].shape[0])
                ]
            )

    return batched, samples


def bootstrap_replicates(
    statistic: Callable[..., float | np.ndarray],
    *scores: Scores,
    reps: int = 2000,
    seed: Seed = 0,
) -> np.ndarray:
    """The stratified-bootstrap distribution of a statistic (for checks or other intervals).

    Args:
        statistic: A function of one or more score mappings returning a float or a ``(K,)``
            array, e.g. :func:`aggregate_iqm`, :func:`aggregate_mean`,
            :func:`average_probability_of_improvement` (these three run vectorised; any other
            is called once per replicate with the resampled mappings).
        *scores: The score mappings, all on the same tasks; each is resampled on its own.
        reps: Number of replicates.
        seed: Seed (int, SeedSequence or Generator) of the resampling.

    Returns:
        ``(reps,)`` or ``(reps, K)`` replicates.
    """
    _check_reps(reps)
    batched, samples = _prepare(statistic, scores)
    return _replicates(batched, samples, reps, seed)


def stratified_bootstrap(
    statistic: Callable[..., float | np.ndarray],
    *scores: Scores,
    reps: int = 2000,
    seed: Seed = 0,
    confidence: float = 0.95,
) -> Estimate:
    """A statistic of score mappings with its stratified-bootstrap percentile interval.

    Args:
        statistic: As for :func:`bootstrap_replicates`.
        *scores: The score mappings, all on the same tasks.
        reps: Number of replicates (rliable uses 2000 for profiles, 50000 for intervals).
        seed: Seed (int, SeedSequence or Generator) of the resampling; the same seed gives
            the same interval.
        confidence: Coverage of the interval, in (0, 1).

    Returns:
        ``Estimate(point, low, high)``: the statistic of ``scores`` and the
        (1 − confidence)/2 and (1 + confidence)/2 quantiles of the replicates
        (``numpy.quantile``, linear interpolation).
    """
    _check_reps(reps, confidence)
    batched, samples = _prepare(statistic, scores)
    return _interval(batched, samples, reps, seed, confidence)


def iqm_interval(
    scores: Scores, *, reps: int = 2000, seed: Seed = 0, confidence: float = 0.95
) -> Estimate:
    """:func:`aggregate_iqm` with its stratified-bootstrap percentile interval."""
    return stratified_bootstrap(aggregate_iqm, scores, reps=reps, seed=seed, confidence=confidence)


def mean_interval(
    scores: Scores, *, reps: int = 2000, seed: Seed = 0, confidence: float = 0.95
) -> Estimate:
    """:func:`aggregate_mean` with its stratified-bootstrap percentile interval."""
    return stratified_bootstrap(aggregate_mean, scores, reps=reps, seed=seed, confidence=confidence)


def probability_of_improvement_interval(
    x: Scores, y: Scores, *, reps: int = 2000, seed: Seed = 0, confidence: float = 0.95
) -> Estimate:
    """:func:`average_probability_of_improvement` of X over Y with its interval; X's runs and
    Y's runs are resampled independently within each task (rliable's
    ``StratifiedIndependentBootstrap``)."""
    return stratified_bootstrap(
        average_probability_of_improvement, x, y, reps=reps, seed=seed, confidence=confidence
    )


def iqm_difference_interval(
    x: Scores, y: Scores, *, reps: int = 2000, seed: Seed = 0, confidence: float = 0.95
) -> Estimate:
    """:func:`iqm_difference` of X over Y with its interval; X's and Y's runs are resampled
    independently within each task, as for the probability of improvement."""
    return stratified_bootstrap(iqm_difference, x, y, reps=reps, seed=seed, confidence=confidence)


def performance_profile_interval(
    scores: Scores,
    taus: Sequence[float] | np.ndarray,
    *,
    reps: int = 2000,
    seed: Seed = 0,
    confidence: float = 0.95,
) -> Estimate:
    """:func:`performance_profile` with a pointwise percentile band: ``Estimate`` of three
    ``(K,)`` arrays (each threshold's interval on its own, not a simultaneous band)."""
    t = _taus(taus)
    samples = [_runs(scores)]
    return _interval(lambda tasks: _profile_batched(tasks, t), samples, reps, seed, confidence)


# ---------------------------------------------------------------------------------------------
# the report's table


def _stream(seed: int, *names: str) -> np.random.SeedSequence:
    """A seed of its own for each method (or pair), so that a row does not change when another
    method joins the table."""
    if not is_integer(seed) or seed < 0:
        raise ValueError(f"seed must be a whole number >= 0, got {seed!r}")
    keys = [int.from_bytes(hashlib.blake2b(n.encode()).digest()[:8], "little") for n in names]
    return np.random.SeedSequence([int(seed), *keys])


TABLE_COLUMNS = (
    "method",
    "iqm",
    "iqm_lo",
    "iqm_hi",
    "mean",
    "mean_lo",
    "mean_hi",
    "p_improve",
    "p_lo",
    "p_hi",
    "n_tasks",
    "n_runs",
    "min_runs",
)


def aggregate_table(
    scores_by_method: Mapping[str, Scores],
    reference: str,
    *,
    reps: int = 2000,
    seed: int = 0,
    confidence: float = 0.95,
) -> pd.DataFrame:
    """One row per method: IQM, mean and probability of improvement over ``reference``, each
    with its stratified-bootstrap percentile interval.

    Per method (scores normalised beforehand, e.g. with :func:`normalize_scores`):

    - ``iqm``: :func:`aggregate_iqm`; ``mean``: :func:`aggregate_mean`; both intervals from the
      same ``reps`` resamples of the method's runs.
    - ``p_improve``: :func:`average_probability_of_improvement` of the method over
      ``reference`` (the method's and the reference's runs resampled independently); NaN, as
      are ``p_lo`` and ``p_hi``, in the reference's own row.
    - ``n_tasks``: tasks; ``n_runs``: runs summed over the tasks; ``min_runs``: the fewest
      runs of a task (with one, that task adds no spread to the resamples: its intervals
      understate the uncertainty, and the report prints none).

    Each method's resampling has its own stream, derived from ``seed`` and the method's name
    (and the reference's for ``p_*``): a row is the same whichever other methods the table
    holds, and the same call gives the same table.

    Args:
        scores_by_method: method → (task → ``(runs,)`` normalised scores); every method on
            the same tasks.
        reference: The method the probability of improvement is taken against (e.g. ``dr-g``).
        reps: Bootstrap replicates per interval.
        seed: Whole number >= 0.
        confidence: Coverage of every interval.

    Returns:
        A DataFrame with the columns of ``TABLE_COLUMNS``, methods in the given order.

    Raises:
        ValueError: when ``reference`` is not among the methods, or a method's tasks differ
            from the reference's.
    """
    if reference not in scores_by_method:
        raise ValueError(
            f"aggregate_table: the reference {reference!r} has no scores "
            f"(methods: {list(scores_by_method)})"
        )
    _check_reps(reps, confidence)
    samples = {m: _runs(s, f"scores of {m!r}") for m, s in scores_by_method.items()}
    ref = samples[reference]
    for method, sample in samples.items():
        _same_tasks([ref, sample], [f"reference {reference!r}", f"method {method!r}"])
    rows = []
    for method, sample in samples.items():
        both = _interval(_iqm_and_mean_batched, [sample], reps, _stream(seed, method), confidence)
        row = {
            "method": method,
            "iqm": float(both.point[0]),
            "iqm_lo": float(both.low[0]),
            "iqm_hi": float(both.high[0]),
            "mean": float(both.point[1]),
            "mean_lo": float(both.low[1]),
            "mean_hi": float(both.high[1]),
            "p_improve": np.nan,
            "p_lo": np.nan,
            "p_hi": np.nan,
            "n_tasks": len(sample),
            "n_runs": int(sum(a.size for a in sample.values())),
            "min_runs": int(min(a.size for a in sample.values())),
        }
        if method != reference:
            p = _interval(
                _poi_batched, [sample, ref], reps, _stream(seed, method, reference), confidence
            )
            row.update(p_improve=p.point, p_lo=p.low, p_hi=p.high)
        rows.append(row)
    return pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
