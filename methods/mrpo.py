"""MRPO, Monotonic Robust Policy Optimization (Jiang et al., "Monotonic Robust Policy
Optimization with Model Discrepancy", ICML 2021), as its public code selects trajectories.

Each iteration samples N = 100 environments uniformly over the range. The worst 10% of
episodes W are kept, and every other episode j is kept when, for every w in W,

    R̃_j − κ · d(p_j, p_w) > R̃_w,

i.e. when j's return stays above each worst episode's even after a Lipschitz penalty for how
far apart their environments are; the kept episodes are trained on with equal weight.

**Units.** κ is a Lipschitz constant of the return in the parameters, so its value depends on
the units of both sides:

- R̃ is the return on the *normalised reward scale*: the sum of the episode's rewards divided
  by the running std of the discounted return (:mod:`robench.ppo.rewards`). MRPO's public code
  runs inside ``VecNormalize(ret=True)`` and compares exactly these returns; on raw returns
  (hundreds to thousands on MuJoCo) the penalty κ·d ≤ 2κ would remove almost nothing.
- d is the L1 distance between the parameters, each divided by its range, so d ∈ [0, dim].

κ is therefore "normalised return per range-normalised unit of parameter". The public code
starts at κ₀ = 1 and multiplies κ by 1.005 every iteration, uncapped. A per-iteration growth
means a different schedule in every suite, so robench grows κ geometrically with the share of
the budget spent, from ``kappa0`` to ``kappa_final``: κ = κ₀ (κ_final/κ₀)^progress. The default
κ_final = 12.1 ≈ 1.005⁵⁰⁰ is what the public rule reaches over the UOR paper's baseline budget
(5 × 10⁴ episodes = 500 iterations of 100).

Differences from the public code, deliberate: the code's "L1 norm" is the absolute value of
the *signed* sum of normalised differences (differences of opposite sign cancel) and divides
density by twice its range; robench uses the true L1 distance with every parameter divided by
its range. The code's worst set takes every episode at or below the 10th percentile (ties
included); robench takes the ⌈0.1 N⌉ lowest.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robench.method import FieldError, Method, SampledConfig


@dataclass
class MRPOConfig(SampledConfig):
    """Settings of MRPO."""

    episodes_per_round: int = 100
    """N: environments sampled per plan (MRPO code: 100)."""
    worst_fraction: float = 0.1
    """Fraction of episodes that form the worst set W, in (0, 1] (MRPO code: 0.1)."""
    kappa0: float = 1.0
    """κ at the start, > 0, in normalised return per range-normalised parameter unit."""
    kappa_final: float = 12.1
    """κ when the budget is spent, >= kappa0 (1.005⁵⁰⁰: the code's growth over 500 iterations)."""

    def validate(self) -> None:
        super().validate()
        if not 0.0 < self.worst_fraction <= 1.0:
            raise FieldError("worst_fraction", f"must be in (0, 1], got {self.worst_fraction}")
        if not (self.kappa0 > 0 and math.isfinite(self.kappa0)):
            raise FieldError("kappa0", f"must be > 0 and finite, got {self.kappa0}")
        if not (self.kappa_final >= self.kappa0 and math.isfinite(self.kappa_final)):
            raise FieldError("kappa_final", f"must be finite and >= kappa0, got {self.kappa_final}")


class MRPO(Method):
    """MRPO: keep the worst episodes and those that beat them by more than κ × distance."""

    label = "MRPO"
    version = 0
    Config = MRPOConfig
    trains_on = "uniform"

    @classmethod
    def search_space(cls, trial, task) -> dict:
        kappa0 = trial.suggest_float("kappa0", 0.1, 10.0, log=True)
        growth = trial.suggest_float("kappa_growth_over_run", 1.0, 50.0, log=True)
        return {"kappa0": kappa0, "kappa_final": kappa0 * growth}

    def kappa(self, progress: float | None = None) -> float:
        """κ at a share of the budget spent (default: the current :attr:`progress`)."""
        p = self.progress if progress is None else progress
        c = self.config
        return c.kappa0 * (c.kappa_final / c.kappa0) ** min(max(p, 0.0), 1.0)

    def weigh(self, episodes: Sequence, iteration: int) -> np.ndarray:
        assert self.task is not None
        returns = np.array([e.scaled_ret for e in episodes], dtype=float)
        if not np.isfinite(returns).all():
            raise ValueError(
                "MRPO compares returns on the normalised reward scale (Episode.scaled_ret), "
                "which the trainer sets before weigh(); these episodes have none"
            )
        p = self.task.space.normalize(
            np.array([self.task.space.to_array(e.params) for e in episodes])
        )
        n_worst = max(1, math.ceil(self.config.worst_fraction * len(returns) - 1e-9))
        worst = np.argsort(returns, kind="stable")[:n_worst]
        dist = np.abs(p[:, None, :] - p[None, worst, :]).sum(-1)  # (N, |W|) L1 distances
        keep = (returns[:, None] - self.kappa() * dist > returns[None, worst]).all(1)
        keep[worst] = True
        return keep.astype(float)

    def explain(self, iterations: float | None) -> list[str]:
        c = self.config
        return [
            f"keeps the worst {c.worst_fraction:.0%} and episodes beating each of them by more "
            f"than κ·d on the normalised return scale; κ grows from {c.kappa0:g} to "
            f"{c.kappa_final:g} over the budget"
        ]
