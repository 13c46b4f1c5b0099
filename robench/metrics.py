"""The User-Oriented Robustness metric and the statistics the reports use. Pure numpy.

**E_k in a user's words.** Test a policy on environments drawn from the distribution D. For an
integer preference degree k, E_k is the expected return of the *worst of k + 1* environments
drawn independently from D: E_0 is the plain average return, E_1 the expected worse of two,
E_21 the expected worst of 22 (close to the worst 5%). Larger k means a more cautious user.

Formally (paper Eq. 1–3) the preference function is W_k(x) = (k+1)(1−x)^k on the rank
x ∈ [0, 1] of an environment among all environments, and E_k = ∫ D(p) J(p) W_k(h(p)) dp. On a
finite set of returns J_(1) ≤ … ≤ J_(n) with probability masses m_(1), …, m_(n) (1/n each when
the parameters were drawn from D), the rank weight of the j-th worst is

    w_j = ∫_{M_{j-1}}^{M_j} W_k(x) dx = (1 − M_{j-1})^{k+1} − (1 − M_j)^{k+1},

with M_j = m_(1) + … + m_(j) the cumulative mass, and E_k = Σ_j w_j J_(j).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = [
    "bootstrap_ci",
    "iqm",
    "preference",
    "probability_of_improvement",
    "rank_weights",
    "uor",
    "weight_diagnostics",
    "worst_fraction",
]


def _check_k(k: float) -> float:
    k = float(k)
    if not (k >= 0.0 and np.isfinite(k)):
        raise ValueError(f"the preference degree k must be a finite number >= 0, got {k}")
    return k


def preference(x: np.ndarray | float, k: float) -> np.ndarray:
    """The preference function W_k(x) = (k+1)(1−x)^k.

    Args:
        x: Ranks in [0, 1], any shape (0 = the worst environment).
        k: Preference degree, k ≥ 0 (k = 0 is indifference: W ≡ 1).

    Returns:
        W_k(x), same shape as ``x``.
    """
    k = _check_k(k)
    x = np.asarray(x, dtype=float)
    return (k + 1.0) * np.power(1.0 - x, k)


def _tail_masses(masses: np.ndarray) -> np.ndarray:
    """T_j = 1 − M_j for j = 0..n as an exact reverse cumulative sum (T_n = 0 exactly)."""
    m = np.asarray(masses, dtype=float)
    tail = np.zeros(m.shape[0] + 1)
    tail[:-1] = np.cumsum(m[::-1])[::-1]
    return tail


def _normalized(masses: np.ndarray | None, n: int) -> np.ndarray:
    if masses is None:
        return np.full(n, 1.0 / n)
    m = np.asarray(masses, dtype=float)
    if m.shape != (n,):
        raise ValueError(f"masses must have shape ({n},), got {m.shape}")
    if np.any(m < 0) or not np.isfinite(m).all() or m.sum() <= 0:
        raise ValueError("masses must be finite, non-negative and not all zero")
    return m / m.sum()


def rank_weights(masses: np.ndarray, k: float) -> np.ndarray:
    """Weight of each environment under W_k, given masses in ascending-return order.

    Args:
        masses: ``(n,)`` non-negative masses of the environments sorted from worst to best return;
            normalised to sum to 1 here.
        k: Preference degree, k ≥ 0.

    Returns:
        ``(n,)`` weights w_j = (1 − M_{j-1})^{k+1} − (1 − M_j)^{k+1}, summing to 1. With equal
        masses and k = 1: w_j = (2(n − j) + 1) / n².
    """
    k = _check_k(k)
    m = _normalized(masses, np.asarray(masses).shape[0])
    tail = np.power(_tail_masses(m), k + 1.0)
    return tail[:-1] - tail[1:]


def _tie_safe_sum(returns: np.ndarray, masses: np.ndarray, cumulative: Callable) -> float:
    """Σ_j (C(T_{j-1}) − C(T_j)) J_(j) over groups of tied returns, for a cumulative-weight
    function ``C`` of the tail mass T = 1 − M.

    Tied returns are merged into one group first, and every sum runs in a canonical order
    (sorted by return, then mass), so the result is bit-for-bit independent of the input order.
    """
    order = np.lexsort((masses, returns))
    r, m = returns[order], masses[order]
    m = m / m.sum()  # after sorting, so that the rounding of the sum is order-free too
    starts = np.flatnonzero(np.r_[True, r[1:] != r[:-1]])
    group_mass = np.add.reduceat(m, starts)
    cum = cumulative(_tail_masses(group_mass))
    return float(np.dot(cum[:-1] - cum[1:], r[starts]))


def uor(returns: np.ndarray, k: float, masses: np.ndarray | None = None) -> float:
    """The UOR metric E_k of a set of returns.

    For integer k this is the expected return of the worst of k + 1 environments drawn from the
    (mass-weighted) set: k = 0 is the mean, and E_k → min(returns) as k → ∞.

    Args:
        returns: ``(n,)`` returns, one per environment, in any order.
        k: Preference degree, k ≥ 0 (need not be an integer).
        masses: ``(n,)`` probability of each environment, aligned with ``returns``; ``None``
            means equal masses (parameters drawn from D, as in the test protocol).

    Returns:
        E_k as a float.
    """
    k = _check_k(k)
    r = np.asarray(returns, dtype=float).reshape(-1)
    if r.size == 0:
        raise ValueError("uor: no returns")
    if not np.isfinite(r).all():
        raise ValueError("uor: returns must be finite")
    m = _normalized(masses, r.shape[0])
    return _tie_safe_sum(r, m, lambda tail: np.power(tail, k + 1.0))


def worst_fraction(
    returns: np.ndarray, fraction: float = 0.1, masses: np.ndarray | None = None
) -> float:
    """Mean return of the worst ``fraction`` of environments (the paper's worst-10%).

    Computed as the lower-tail expectation (CVaR): the worst environments fill the first
    ``fraction`` of probability mass, the last one partially if needed. With n equal masses and
    ``fraction * n`` an integer, this is exactly the mean of the lowest ``fraction * n`` returns.

    Args:
        returns: ``(n,)`` returns.
        fraction: Tail mass in (0, 1].
        masses: Optional ``(n,)`` masses aligned with ``returns``.

    Returns:
        The tail mean as a float.
    """
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    r = np.asarray(returns, dtype=float).reshape(-1)
    if r.size == 0:
        raise ValueError("worst_fraction: no returns")
    m = _normalized(masses, r.shape[0])
    # Cumulative weight as a function of the tail mass T = 1 − M: min(1 − T, f) / f, written
    # as a decreasing function of T so that it plugs into the same tie-safe grouping.
    return _tie_safe_sum(r, m, lambda tail: 1.0 - np.minimum(1.0 - tail, fraction) / fraction)


def weight_diagnostics(weights: np.ndarray) -> dict[str, float]:
    """What a method's episode weights did: how many episodes it kept and how concentrated
    the weights of the kept ones are.

    Args:
        weights: ``(E,)`` episode weights, finite and >= 0, not all zero.

    Returns:
        ``kept_fraction``: share of episodes with weight > 0; ``ess``: the effective sample
        size (Σw)² / Σw² divided by E (1 for equal weights, 1/E when one episode carries all);
        ``max_weight_share``: max w / Σw (1/E for equal weights).
    """
    w = np.asarray(weights, dtype=float).reshape(-1)
    total = float(w.sum())
    if w.size == 0 or not np.isfinite(w).all() or (w < 0).any() or total <= 0:
        raise ValueError("weight_diagnostics: weights must be finite, >= 0 and not all zero")
    return {
        "kept_fraction": float((w > 0).mean()),
        "ess": total**2 / float(np.dot(w, w)) / w.size,
        "max_weight_share": float(w.max()) / total,
    }


def iqm(x: np.ndarray) -> float:
    """Interquartile mean: the mean of the middle 50% (``scipy.stats.trim_mean(x, 0.25)``).

    Args:
        x: Scores of any shape; flattened.

    Returns:
        The mean after cutting ``int(0.25 * n)`` values from each end: whole values, as scipy
        and rliable do, so n = 10 averages the middle 6 (not 5 with half weights at the ends).
        Across tasks with unequal run counts, see :func:`robench.stats.aggregate.aggregate_iqm`.
    """
    v = np.sort(np.asarray(x, dtype=float).reshape(-1))
    if v.size == 0:
        raise ValueError("iqm: no values")
    cut = int(0.25 * v.size)
    return float(v[cut : v.size - cut].mean())


def bootstrap_ci(
    scores: np.ndarray,
    statistic: Callable[[np.ndarray], float] = iqm,
    *,
    confidence: float = 0.95,
    n_resamples: int = 2000,
    rng: np.random.Generator,
) -> tuple[float, float, float]:
    """Stratified percentile-bootstrap confidence interval of a statistic over runs.

    Runs (seeds) are resampled with replacement *within each task column* independently
    (rliable's stratified bootstrap), then the statistic is applied to the whole resampled array.

    Args:
        scores: ``(runs,)`` or ``(runs, tasks)`` scores; NaN not allowed.
        statistic: Maps a ``(runs, tasks)`` array to a float (default :func:`iqm`).
        confidence: Coverage of the interval, in (0, 1).
        n_resamples: Bootstrap replicates.
        rng: Source of randomness (pass a seeded Generator for reproducible CIs).

    Returns:
        ``(point, low, high)``: the statistic on ``scores`` and the interval bounds.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    s = np.asarray(scores, dtype=float)
    if s.ndim == 1:
        s = s[:, None]
    if s.ndim != 2 or s.shape[0] == 0:
        raise ValueError(f"scores must be (runs,) or (runs, tasks), got shape {s.shape}")
    if not np.isfinite(s).all():
        raise ValueError("bootstrap_ci: scores must be finite")
    runs, tasks = s.shape
    idx = rng.integers(0, runs, size=(n_resamples, runs, tasks))
    cols = np.arange(tasks)[None, None, :]
    reps = np.array([statistic(s[idx[b], cols[0]]) for b in range(n_resamples)])
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(reps, [alpha, 1.0 - alpha])
    return float(statistic(s)), float(low), float(high)


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """P(X > Y): the probability that a random run of X scores above a random run of Y.

    The Mann–Whitney statistic normalised to [0, 1], ties counting one half (rliable's
    probability of improvement for one task).

    Args:
        x: ``(n,)`` scores of method X.
        y: ``(m,)`` scores of method Y.

    Returns:
        A float in [0, 1]; 0.5 means no difference.
    """
    a = np.asarray(x, dtype=float).reshape(-1, 1)
    b = np.asarray(y, dtype=float).reshape(1, -1)
    if a.size == 0 or b.size == 0:
        raise ValueError("probability_of_improvement: empty input")
    return float(np.mean((a > b) + 0.5 * (a == b)))
