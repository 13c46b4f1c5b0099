"""Environment parameters: their box, the distributions over it, the paper's Set_Division, and
the drifting parameter stream that DF-UOR-RL observes.

A parameter vector is handled in two forms: a ``dict`` ``{name: value}`` at the env boundary
(``reset(options={"params": ...})``) and a float array of shape ``(d,)`` or ``(n, d)`` in box
order everywhere else (:meth:`Box.to_dict`, :meth:`Box.to_array` convert). All randomness comes
from a :class:`numpy.random.Generator` that the caller passes in; nothing here seeds itself.

Every distribution here is a product of independent per-parameter marginals restricted to the
box, so the mass of any sub-box is a product of CDF differences (what Set_Division needs).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

__all__ = [
    "Blocks",
    "Box",
    "Distribution",
    "DriftingStream",
    "Param",
    "TruncatedNormal",
    "Uniform",
    "UniformBands",
    "blocks",
    "set_division",
]


@dataclass(frozen=True)
class Param:
    """One physical parameter of a task and its range.

    Attributes:
        name: Key used in ``reset(options={"params": {name: value}})`` and in result tables.
        low: Lower end of the range (inclusive).
        high: Upper end of the range (inclusive).
        unit: Physical unit, for axis labels (``"kg/m³"``; empty for dimensionless).
        description: One line a user reads in ``robench list``.
    """

    name: str
    low: float
    high: float
    unit: str = ""
    description: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ValueError(
                f"Param {self.name!r}: need finite low < high, got [{self.low}, {self.high}]"
            )

    @property
    def width(self) -> float:
        """``high - low``."""
        return self.high - self.low

    @property
    def mid(self) -> float:
        """Midpoint of the range."""
        return 0.5 * (self.low + self.high)

    @property
    def label(self) -> str:
        """``"name [unit]"`` for plot axes."""
        return f"{self.name} [{self.unit}]" if self.unit else self.name


@dataclass(frozen=True)
class Box:
    """An axis-aligned box of parameters, the paper's range 𝒫 ⊂ ℝᵈ."""

    params: tuple[Param, ...]

    def __post_init__(self) -> None:
        names = [p.name for p in self.params]
        if not names:
            raise ValueError("a Box needs at least one Param")
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate parameter names in Box: {names}")
        object.__setattr__(self, "params", tuple(self.params))

    @property
    def dim(self) -> int:
        """Number of parameters d."""
        return len(self.params)

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names in box order."""
        return tuple(p.name for p in self.params)

    @cached_property
    def low(self) -> np.ndarray:
        """Lower corner, shape ``(d,)``."""
        return np.array([p.low for p in self.params], dtype=float)

    @cached_property
    def high(self) -> np.ndarray:
        """Upper corner, shape ``(d,)``."""
        return np.array([p.high for p in self.params], dtype=float)

    @property
    def width(self) -> np.ndarray:
        """``high - low``, shape ``(d,)``."""
        return self.high - self.low

    def center(self) -> dict[str, float]:
        """The midpoint of the box as a params dict."""
        return self.to_dict(0.5 * (self.low + self.high))

    def corners(self) -> list[dict[str, float]]:
        """All 2ᵈ corners as params dicts."""
        return [self.to_dict(np.array(c)) for c in itertools.product(*zip(self.low, self.high))]

    def __getitem__(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        from robench.registry import did_you_mean

        raise KeyError(f"no parameter {name!r}{did_you_mean(name, self.names)}")

    def contains(self, x: np.ndarray, atol: float = 1e-12) -> np.ndarray:
        """Whether points lie in the box. ``x``: ``(d,)`` or ``(n, d)`` → bool or ``(n,)``."""
        x = np.asarray(x, dtype=float)
        return np.all((x >= self.low - atol) & (x <= self.high + atol), axis=-1)

    def normalize(self, x: np.ndarray) -> np.ndarray:
        """Map points to the unit cube: ``(x - low) / width``; shape preserved."""
        return (np.asarray(x, dtype=float) - self.low) / self.width

    def to_array(self, params: Mapping[str, float]) -> np.ndarray:
        """A params dict → array ``(d,)`` in box order. Every name must be present."""
        missing = [n for n in self.names if n not in params]
        extra = [n for n in params if n not in self.names]
        if missing or extra:
            raise KeyError(f"params {dict(params)} do not match the box {list(self.names)}")
        return np.array([float(params[n]) for n in self.names])

    def to_dict(self, x: np.ndarray | Sequence[float]) -> dict[str, float]:
        """An array ``(d,)`` in box order → params dict of Python floats."""
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.shape[0] != self.dim:
            raise ValueError(f"expected {self.dim} values for {list(self.names)}, got {x.shape[0]}")
        return {n: float(v) for n, v in zip(self.names, x)}

    def to_dicts(self, xs: np.ndarray) -> list[dict[str, float]]:
        """An array ``(n, d)`` → list of ``n`` params dicts."""
        return [self.to_dict(x) for x in np.atleast_2d(xs)]


class Distribution:
    """A product distribution over a :class:`Box`: independent per-parameter marginals.

    Subclasses provide ``_marginals()``: one frozen ``scipy.stats`` distribution per parameter,
    already restricted to the box. Sampling goes through the quantile function, so
    ``sample(rng, n)`` consumes exactly ``n * d`` uniforms from ``rng``.
    """

    box: Box

    def _marginals(self) -> list:  # pragma: no cover - abstract
        raise NotImplementedError

    @cached_property
    def marginals(self) -> list:
        """Frozen ``scipy.stats`` marginal of each parameter, in box order."""
        return self._marginals()

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Per-parameter quantile function. ``u``: ``(..., d)`` in (0, 1) → points ``(..., d)``."""
        u = np.asarray(u, dtype=float)
        out = np.empty_like(u)
        for i, m in enumerate(self.marginals):
            out[..., i] = m.ppf(u[..., i])
        return np.clip(out, self.box.low, self.box.high)

    def cdf(self, x: np.ndarray) -> np.ndarray:
        """Per-parameter marginal CDFs. ``x``: ``(..., d)`` → ``(..., d)`` in [0, 1]."""
        x = np.asarray(x, dtype=float)
        out = np.empty_like(x)
        for i, m in enumerate(self.marginals):
            out[..., i] = m.cdf(x[..., i])
        return out

    def pdf(self, x: np.ndarray) -> np.ndarray:
        """Joint density. ``x``: ``(..., d)`` → ``(...)``."""
        x = np.asarray(x, dtype=float)
        out = np.ones(x.shape[:-1])
        for i, m in enumerate(self.marginals):
            out = out * m.pdf(x[..., i])
        return out

    def mass(self, low: np.ndarray, high: np.ndarray) -> np.ndarray:
        """Probability of the sub-box ``[low, high]``: ``(..., d)`` corners → ``(...)``."""
        return np.prod(self.cdf(high) - self.cdf(low), axis=-1)

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` independent draws, shape ``(n, d)``."""
        return self.ppf(rng.random((n, self.box.dim)))

    def restrict(self, low: np.ndarray, high: np.ndarray) -> Distribution:
        """The same family conditioned on the sub-box ``[low, high]`` (for heat-map cells)."""
        raise NotImplementedError  # pragma: no cover - abstract

    def describe(self, name: str) -> str:  # pragma: no cover - abstract
        """Human-readable marginal of one parameter, for ``robench list``."""
        raise NotImplementedError


def _sub_box(box: Box, low: np.ndarray, high: np.ndarray) -> Box:
    return Box(
        tuple(
            Param(p.name, float(lo), float(hi), p.unit, p.description)
            for p, lo, hi in zip(box.params, low, high)
        )
    )


@dataclass(frozen=True, eq=False)
class Uniform(Distribution):
    """Uniform over the box (paper Table 4: what DR-U, EPOpt and MRPO train on)."""

    box: Box

    def _marginals(self) -> list:
        from scipy import stats

        return [stats.uniform(loc=p.low, scale=p.width) for p in self.box.params]

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return self.box.low + rng.random((n, self.box.dim)) * self.box.width

    def restrict(self, low: np.ndarray, high: np.ndarray) -> Uniform:
        return Uniform(_sub_box(self.box, low, high))

    def describe(self, name: str) -> str:
        p = self.box[name]
        return f"U[{p.low:g}, {p.high:g}]"


@dataclass(frozen=True, eq=False)
class TruncatedNormal(Distribution):
    """Independent Gaussians N(mean, std²) per parameter, truncated to the box and renormalised
    on it, so that the masses of a partition of the box sum to exactly 1 (paper Table 1).

    Attributes:
        box: The support.
        mean: Per-parameter mean, in box order (not necessarily inside the box).
        std: Per-parameter standard deviation of the untruncated Gaussian, > 0.
    """

    box: Box
    mean: tuple[float, ...]
    std: tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", tuple(float(m) for m in self.mean))
        object.__setattr__(self, "std", tuple(float(s) for s in self.std))
        if len(self.mean) != self.box.dim or len(self.std) != self.box.dim:
            raise ValueError(f"need {self.box.dim} means and stds for {list(self.box.names)}")
        if any(not s > 0 for s in self.std):
            raise ValueError(f"std must be > 0, got {self.std}")

    @classmethod
    def centred(cls, box: Box, sixths: float = 6.0) -> TruncatedNormal:
        """mean = midpoint, std = range / ``sixths``: the paper's rule for every task."""
        return cls(
            box, tuple(p.mid for p in box.params), tuple(p.width / sixths for p in box.params)
        )

    def _marginals(self) -> list:
        from scipy import stats

        return [
            stats.truncnorm((p.low - m) / s, (p.high - m) / s, loc=m, scale=s)
            for p, m, s in zip(self.box.params, self.mean, self.std)
        ]

    @cached_property
    def _standard(self) -> tuple[np.ndarray, ...]:
        """Per dimension: mean, std, a flip sign, and Φ at the (flipped) standardised bounds."""
        from scipy.special import ndtr

        mu, sd = np.array(self.mean), np.array(self.std)
        a, b = (self.box.low - mu) / sd, (self.box.high - mu) / sd
        # Work in the tail where Φ is accurate: reflect when the interval lies above 0.
        flip = np.where(a + b > 0, -1.0, 1.0)
        lo = np.where(flip < 0, -b, a)
        hi = np.where(flip < 0, -a, b)
        return mu, sd, flip, ndtr(lo), ndtr(hi)

    def ppf(self, u: np.ndarray) -> np.ndarray:
        # Closed form x = μ + σ Φ⁻¹(Φ(a) + u (Φ(b) − Φ(a))): ~50× faster than scipy's truncnorm
        # (which solves numerically); equal to it to ~1e-8 relative even 1e-12 into the tails.
        from scipy.special import ndtri

        mu, sd, flip, p_lo, p_hi = self._standard
        u = np.asarray(u, dtype=float)
        u = np.where(flip < 0, 1.0 - u, u)
        z = ndtri(p_lo + u * (p_hi - p_lo))
        return np.clip(mu + sd * flip * z, self.box.low, self.box.high)

    def restrict(self, low: np.ndarray, high: np.ndarray) -> TruncatedNormal:
        return TruncatedNormal(_sub_box(self.box, low, high), self.mean, self.std)

    def describe(self, name: str) -> str:
        i = self.box.names.index(name)
        p = self.box.params[i]
        return f"N({self.mean[i]:g}, {self.std[i]:.3g}²) on [{p.low:g}, {p.high:g}]"


class _BandsMarginal:
    """Uniform on a union of disjoint intervals: the ``ppf``/``cdf``/``pdf`` of one parameter of
    :class:`UniformBands` (the three calls :class:`Distribution` makes of a marginal)."""

    def __init__(self, bands: tuple[tuple[float, float], ...]) -> None:
        self.low = np.array([a for a, _ in bands])
        self.high = np.array([b for _, b in bands])
        lengths = self.high - self.low
        self.total = float(lengths.sum())
        self.before = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])  # length below each band

    def ppf(self, u: np.ndarray) -> np.ndarray:
        s = np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * self.total
        j = np.clip(np.searchsorted(self.before, s, side="right") - 1, 0, len(self.low) - 1)
        return np.minimum(self.low[j] + (s - self.before[j]), self.high[j])

    def cdf(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)[..., None]
        covered = np.clip(x - self.low, 0.0, self.high - self.low).sum(axis=-1)
        return covered / self.total

    def pdf(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)[..., None]
        inside = ((x >= self.low) & (x <= self.high)).any(axis=-1)
        return np.where(inside, 1.0 / self.total, 0.0)


def _tidy(x: float) -> float:
    """``x`` rounded to 12 significant digits: a band edge computed from decimal ranges is the
    decimal a reader expects (0.5 − 0.3 gives 0.2, not 0.19999999999999996)."""
    return float(f"{x:.12g}")


@dataclass(frozen=True, eq=False)
class UniformBands(Distribution):
    """Independent per parameter: uniform over the union of a few disjoint intervals (bands),
    each band weighted by its length (sunblaze's "exclude the inner range" rejection sampler,
    in closed form). Its ``box`` is the hull of the bands; the gaps between them have no mass.

    Attributes:
        box: The hull: each parameter spans its lowest band's low to its highest band's high.
        bands: Per parameter, in box order, its bands ``((low, high), ...)``: ascending, each
            with low < high, not overlapping, the outermost on the box's bounds.
    """

    box: Box
    bands: tuple[tuple[tuple[float, float], ...], ...]

    def __post_init__(self) -> None:
        bands = tuple(tuple((float(a), float(b)) for a, b in per) for per in self.bands)
        object.__setattr__(self, "bands", bands)
        if len(bands) != self.box.dim:
            raise ValueError(f"need bands for each of {list(self.box.names)}, got {len(bands)}")
        for p, per in zip(self.box.params, bands):
            ok = bool(per) and all(a < b for a, b in per)
            ok = ok and all(b <= a for (_, b), (a, _) in zip(per[:-1], per[1:]))
            if not ok or per[0][0] != p.low or per[-1][1] != p.high:
                raise ValueError(
                    f"{p.name}: bands must be ascending, disjoint intervals from {p.low:g} to "
                    f"{p.high:g}, got {list(per)}"
                )

    @classmethod
    def outside(cls, space: Box) -> UniformBands:
        """The out-of-range test distribution of ``space``: for each parameter with range
        [lo, hi] and width w = hi − lo, uniform over [lo − w/2, lo] ∪ [hi, hi + w/2] (two bands
        of half the range's width just outside it: sunblaze's density [500, 750] ∪ [1250, 1500]
        around [750, 1250], friction [0.2, 0.5] ∪ [1.1, 1.4] around [0.5, 1.1]). Where lo − w/2
        would not be positive but lo is (a physical size), the lower band is [lo/2, lo] instead:
        Reacher's body size [0.008, 0.05] gets [0.004, 0.008] ∪ [0.05, 0.071]. Band edges are
        rounded to 12 significant digits.
        """
        hull, bands = [], []
        for p in space.params:
            half = p.width / 2
            below = p.low - half if p.low - half > 0 or p.low <= 0 else p.low / 2
            lower, upper = (_tidy(below), p.low), (p.high, _tidy(p.high + half))
            hull.append(Param(p.name, lower[0], upper[1], p.unit, p.description))
            bands.append((lower, upper))
        return cls(Box(tuple(hull)), tuple(bands))

    def _marginals(self) -> list:
        return [_BandsMarginal(per) for per in self.bands]

    def restrict(self, low: np.ndarray, high: np.ndarray) -> UniformBands:
        """Conditioned on the sub-box ``[low, high]``: each parameter's bands cut to it.

        Raises:
            ValueError: a parameter's bands do not meet the sub-box (it has no mass there).
        """
        cut = []
        for p, per, lo, hi in zip(self.box.params, self.bands, low, high):
            kept = tuple((max(a, lo), min(b, hi)) for a, b in per if min(b, hi) > max(a, lo))
            if not kept:
                raise ValueError(f"{p.name}: [{lo:g}, {hi:g}] misses every band of {list(per)}")
            cut.append(kept)
        sub = _sub_box(self.box, [c[0][0] for c in cut], [c[-1][1] for c in cut])
        return UniformBands(sub, tuple(cut))

    def describe(self, name: str) -> str:
        per = self.bands[self.box.names.index(name)]
        return "U(" + " ∪ ".join(f"[{a:g}, {b:g}]" for a, b in per) + ")"


@dataclass(frozen=True)
class Blocks:
    """The output of Set_Division: ``n`` axis-aligned blocks that partition a box.

    Attributes:
        box: The divided box.
        counts: Blocks per dimension, ``(d,)``; ``n = prod(counts)``.
        low: Lower corners, ``(n, d)``, row-major (the first parameter varies slowest).
        high: Upper corners, ``(n, d)``.
        masses: Probability of each block under the distribution, ``(n,)``, summing to 1.
    """

    box: Box
    counts: tuple[int, ...]
    low: np.ndarray
    high: np.ndarray
    masses: np.ndarray = field(repr=False)

    @property
    def n(self) -> int:
        """Number of blocks."""
        return int(self.low.shape[0])

    @property
    def centers(self) -> np.ndarray:
        """Each block's representative element p_j (its centre), ``(n, d)``."""
        return 0.5 * (self.low + self.high)

    @property
    def diameters(self) -> np.ndarray:
        """Diameter of each block in range-normalised units (box → unit cube): ``(n,)``."""
        return np.linalg.norm((self.high - self.low) / self.box.width, axis=1)

    def index_of(self, x: np.ndarray) -> np.ndarray:
        """Block index of each point. ``x``: ``(m, d)`` inside the box → ``(m,)`` ints."""
        u = self.box.normalize(np.atleast_2d(x))
        counts = np.array(self.counts)
        cell = np.clip(np.floor(u * counts).astype(int), 0, counts - 1)
        return np.ravel_multi_index(tuple(cell.T), self.counts)


def set_division(box: Box, delta: float) -> tuple[int, ...]:
    """Blocks per dimension chosen by the paper's Set_Division (appendix Algorithm 3).

    The algorithm cuts each dimension into edges of ``δ' = δ/√d`` so that every block's diameter
    is at most ``δ``. robench applies it in range-normalised coordinates (each parameter's range
    mapped to [0, 1]): in raw units a density range of 500 and a friction range of 0.6 would get
    absurdly different counts.

    Args:
        box: The parameter range 𝒫.
        delta: Diameter upper bound δ in normalised units, > 0.

    Returns:
        ``n_i = ceil(1 / δ')`` for each of the d dimensions.
    """
    if not delta > 0:
        raise ValueError(f"delta must be > 0, got {delta}")
    edge = delta / math.sqrt(box.dim)
    return tuple(math.ceil(1.0 / edge - 1e-12) for _ in range(box.dim))


def grid_counts(box: Box, n: int) -> tuple[int, ...]:
    """Blocks per dimension of a regular grid of ``n`` blocks over ``box`` (``n`` must be a
    perfect d-th power, :func:`perfect_power`: 100 → (10, 10) in 2-D).

    Raises:
        ValueError: ``n`` is not a perfect power of the box's dimension; names the nearest ones.
    """
    per_dim = round(int(n) ** (1.0 / box.dim)) if n >= 1 else 0
    if int(n) < 1 or per_dim**box.dim != int(n):
        near = sorted({max(per_dim, 1) ** box.dim, (per_dim + 1) ** box.dim})
        from robench.words import perfect_power

        raise ValueError(
            f"blocks: n={n} is not {perfect_power(box.dim)}, so it cannot form a regular "
            f"grid over {box.dim} parameter{'s' * (box.dim != 1)}; use e.g. "
            f"{' or '.join(map(str, near))}"
        )
    return (per_dim,) * box.dim


def blocks(
    box: Box, n: int | Sequence[int] | None, dist: Distribution, *, delta: float | None = None
) -> Blocks:
    """Divide ``box`` into a grid of blocks and weigh each by its probability under ``dist``.

    This is Algorithm 1, lines 2–5 of the paper: Set_Division, a representative element per
    block (the centre) and the block mass ``m_j = ∫_{𝒫_j} D(p) dp``.

    Args:
        box: The parameter range.
        n: Total number of blocks, a perfect d-th power (``100`` → 10×10 in 2-D, ``256`` →
            16×16), or explicit per-dimension counts. ``None`` when ``delta`` is given.
        dist: Distribution that supplies the masses.
        delta: Alternatively, the paper's diameter bound δ (normalised units), see
            :func:`set_division`.

    Returns:
        The :class:`Blocks`, masses summing to 1.
    """
    if (n is None) == (delta is None):
        raise ValueError("give exactly one of n (number of blocks) or delta (diameter bound)")
    if delta is not None:
        counts = set_division(box, delta)
    elif isinstance(n, Iterable):
        counts = tuple(int(c) for c in n)
        if len(counts) != box.dim or min(counts) < 1:
            raise ValueError(f"need {box.dim} positive per-dimension counts, got {counts}")
    else:
        counts = grid_counts(box, int(n))
    edges = [np.linspace(lo, hi, c + 1) for lo, hi, c in zip(box.low, box.high, counts)]
    idx = np.array(list(itertools.product(*[range(c) for c in counts])))
    low = np.stack([edges[i][idx[:, i]] for i in range(box.dim)], axis=1)
    high = np.stack([edges[i][idx[:, i] + 1] for i in range(box.dim)], axis=1)
    masses = dist.mass(low, high)
    masses = masses / masses.sum()  # exact on a partition up to rounding
    return Blocks(box, counts, low, high, masses)


class DriftingStream:
    """A stationary stream of environment parameters whose consecutive draws are close.

    This is the environment that DF-UOR-RL observes (paper Assumption 5): a latent Gaussian
    AR(1) process ``z_t = ρ z_{t-1} + √(1-ρ²) ε_t`` per parameter, started from its stationary
    law N(0, 1), mapped through ``Φ`` and the marginal quantile function of ``dist``. Every draw
    is therefore *exactly* distributed as ``dist`` (a Gaussian copula), while consecutive draws
    have latent lag-1 correlation ``ρ``. The learner only calls :meth:`draw`; it never sees the
    density or the CDF.

    Both halves of the paper's Assumption 5 hold by construction: consecutive draws are close
    (the latent step is N(0, 2(1−ρ)), std 0.14 at ρ = 0.99), and the law of a draw given one
    ``t`` steps earlier converges to D geometrically (latent correlation ρ^t), so the total
    variation distances are summable. The spread of a window of n consecutive draws, as a
    share of D's std (root-mean-square, latent scale, :meth:`within_window_spread`): for
    n = 10, 0.95 i.i.d., 0.52 at ρ = 0.9, 0.39 at 0.95, 0.18 at 0.99. The price of a high ρ is a
    slow tour of D (about 1/(1−ρ) draws per decorrelation), which the run's length covers.

    Args:
        dist: The marginal law D of every draw.
        correlation: Latent lag-1 correlation ρ in [0, 1); 0 gives i.i.d. draws.
    """

    def __init__(self, dist: Distribution, correlation: float) -> None:
        if not 0.0 <= correlation < 1.0:
            raise ValueError(f"correlation must be in [0, 1), got {correlation}")
        self.dist = dist
        self.correlation = float(correlation)
        self._z: np.ndarray | None = None

    @staticmethod
    def within_window_spread(correlation: float, n: int) -> float:
        """Root-mean-square std of ``n`` consecutive latent draws, as a share of the
        stationary std: ``√(1 − Var(z̄))`` with ``Var(z̄) = Σ_i Σ_j ρ^|i−j| / n²``."""
        i = np.arange(n)
        mean_var = float((correlation ** np.abs(i[:, None] - i[None, :])).sum()) / n**2
        return math.sqrt(max(0.0, 1.0 - mean_var))

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """The next ``n`` consecutive parameters of the stream, shape ``(n, d)``."""
        from scipy.special import ndtr

        d = self.dist.box.dim
        eps = rng.standard_normal((n, d))
        rho, innov = self.correlation, math.sqrt(1.0 - self.correlation**2)
        z = np.empty((n, d))
        prev = self._z
        for t in range(n):
            prev = eps[t] if prev is None else rho * prev + innov * eps[t]
            z[t] = prev
        self._z = prev
        # ndtr(z) can round to exactly 0 or 1 in the far tails; keep the quantile finite.
        u = np.clip(ndtr(z), 1e-15, 1.0 - 1e-15)
        return self.dist.ppf(u)
