"""MRPO, Monotonic Robust Policy Optimization (Jiang et al., "Monotonic Robust Policy
Optimization with Model Discrepancy", ICML 2021), as its public code selects trajectories.

Each iteration samples N environments uniformly over the range. The worst 10% of episodes W are
kept, and every other episode j is kept when, for every w in W,

    R_j − κ · d(p_j, p_w) > R_w,

with d the L1 distance between parameters normalised by their ranges, i.e. when j's return
stays above each worst episode's even after the Lipschitz penalty for how far apart their
environments are. κ starts at κ₀ and is multiplied by ``kappa_growth`` every iteration
(optionally capped at ``kappa_max``), so selection grows stricter as training proceeds.
(The public code normalises density by twice its range; robench uses the range for every
parameter.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robench.method import Method, SampledConfig


@dataclass
class MRPOConfig(SampledConfig):
    """Settings of MRPO."""

    episodes_per_round: int = 100
    """N: environments sampled per plan (MRPO code: 100)."""
    worst_fraction: float = 0.1
    """Fraction of episodes that form the worst set W, in (0, 1]."""
    kappa0: float = 1.0
    """κ at iteration 0, >= 0."""
    kappa_growth: float = 1.005
    """Factor by which κ grows each iteration, >= 1."""
    kappa_max: float | None = None
    """Cap on κ; None for no cap."""

    def validate(self) -> None:
        super().validate()
        if not 0.0 < self.worst_fraction <= 1.0:
            raise ValueError(f"worst_fraction: must be in (0, 1], got {self.worst_fraction}")
        if self.kappa0 < 0:
            raise ValueError(f"kappa0: must be >= 0, got {self.kappa0}")
        if self.kappa_growth < 1:
            raise ValueError(f"kappa_growth: must be >= 1, got {self.kappa_growth}")
        if self.kappa_max is not None and self.kappa_max < self.kappa0:
            raise ValueError(f"kappa_max: must be >= kappa0, got {self.kappa_max}")


class MRPO(Method):
    """MRPO: keep the worst episodes and those that beat them by more than κ × distance."""

    Config = MRPOConfig
    trains_on = "uniform"

    @classmethod
    def search_space(cls, trial, task) -> dict:
        return {
            "kappa0": trial.suggest_float("kappa0", 0.1, 10.0, log=True),
            "kappa_growth": trial.suggest_float("kappa_growth", 1.0, 1.02),
        }

    def kappa(self, iteration: int) -> float:
        """κ_i = min(κ₀ · growth^i, κ_max)."""
        k = self.config.kappa0 * self.config.kappa_growth**iteration
        return k if self.config.kappa_max is None else min(k, self.config.kappa_max)

    def weigh(self, episodes: Sequence, iteration: int) -> np.ndarray:
        assert self.task is not None
        returns = np.array([e.ret for e in episodes])
        p = self.task.space.normalise(
            np.array([self.task.space.to_array(e.params) for e in episodes])
        )
        n_worst = max(1, math.ceil(self.config.worst_fraction * len(returns) - 1e-9))
        worst = np.argsort(returns, kind="stable")[:n_worst]
        dist = np.abs(p[:, None, :] - p[None, worst, :]).sum(-1)  # (N, |W|) L1 distances
        beats_all = (returns[:, None] - self.kappa(iteration) * dist > returns[None, worst]).all(1)
        keep = beats_all
        keep[worst] = True
        return keep.astype(float)
