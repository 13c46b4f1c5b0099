"""EPOpt-ε (Rajeswaran et al., "EPOpt: Learning Robust Neural Network Policies Using Model
Ensembles", ICLR 2017, Algorithm 1).

Each iteration samples N environments uniformly over the range (the paper's Table 4 setting)
and keeps for the update only the episodes whose return is at or below the ε-percentile of the
iteration's returns, i.e. it maximises the CVaR_ε of the return. During the first
``warmup_iterations`` ε = 1 (every episode kept), as in the EPOpt paper's warm start.

robench budgets EPOpt by env steps *sampled*, kept or not; EPOpt's public code counts only the
kept episodes, which gives it roughly 1/ε times the simulation of plain PPO.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robench.method import Method, SampledConfig


@dataclass
class EPOptConfig(SampledConfig):
    """Settings of EPOpt-ε."""

    episodes_per_round: int = 100
    """N: environments sampled per plan (EPOpt paper: 100)."""
    epsilon: float = 0.1
    """ε: fraction of worst episodes kept after warm-up, in (0, 1]."""
    warmup_iterations: int = 10
    """Iterations at the start during which ε = 1 (all episodes kept)."""

    def validate(self) -> None:
        super().validate()
        if not 0.0 < self.epsilon <= 1.0:
            raise ValueError(f"epsilon: must be in (0, 1], got {self.epsilon}")
        if self.warmup_iterations < 0:
            raise ValueError(f"warmup_iterations: must be >= 0, got {self.warmup_iterations}")


class EPOpt(Method):
    """EPOpt-ε: train on the worst ε fraction of uniformly sampled environments."""

    Config = EPOptConfig
    trains_on = "uniform"

    @classmethod
    def search_space(cls, trial, task) -> dict:
        return {
            "epsilon": trial.suggest_float("epsilon", 0.05, 0.5),
            "warmup_iterations": trial.suggest_int("warmup_iterations", 0, 20),
        }

    def weigh(self, episodes: Sequence, iteration: int) -> np.ndarray:
        returns = np.array([e.ret for e in episodes])
        if iteration < self.config.warmup_iterations or self.config.epsilon >= 1.0:
            return np.ones(len(returns))
        # the ε-percentile as the smallest return whose empirical CDF reaches ε, so that
        # exactly ceil(ε N) episodes are kept when returns are distinct
        threshold = np.quantile(returns, self.config.epsilon, method="inverted_cdf")
        return (returns <= threshold).astype(float)
