"""UOR-RL (You et al., "User-Oriented Robust Reinforcement Learning", AAAI 2023).

Both algorithms maximise the UOR metric E_k = ∫ D(p) J(π, p) W_k(h(π, p)) dp with the
preference W_k(x) = (k+1)(1−x)^k (Eq. 1–3): environments are ranked by the policy's return and
weighted by the integral of W_k over their rank interval, and each episode's advantages are
scaled by its weight in the shared PPO update (the paper's Policy_Update on Ê).

- **DB-UOR-RL** (Algorithm 1) knows D. It divides the range into blocks (Set_Division,
  Algorithm 3), runs the policy once per block at its centre p_j, sorts the blocks by return and
  gives block j the weight w_j = ∫_M^{M+m_j} W_k(x) dx, with m_j = ∫_{𝒫_j} D the block's mass
  and M the mass of the blocks ranked below it (lines 9–14).
- **DF-UOR-RL** (Algorithm 2) does not know D: it only observes the parameters the
  environment supplies, a stream of slowly drifting draws from D (Assumption 5). It forms n1
  clusters of n2 consecutive episodes, ranks the clusters by mean return Ĵ_j and gives the j-th
  worst the weight w_j = ∫_{(j−1)/n1}^{j/n1} W_k(x) dx (lines 8–13), shared equally by its n2
  episodes. It never reads D's density or CDF.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robench.method import Method, MethodConfig
from robench.metrics import rank_weights
from robench.params import blocks


def weights_by_rank(group_returns: np.ndarray, group_masses: np.ndarray, k: float) -> np.ndarray:
    """W_k rank weights of groups, returned in the groups' own order.

    Args:
        group_returns: ``(n,)`` estimated return Ĵ of each group (block or cluster).
        group_masses: ``(n,)`` probability mass of each group.
        k: Preference degree.

    Returns:
        ``(n,)`` weights: group j gets ``metrics.rank_weights`` of the masses sorted by return.
    """
    order = np.argsort(group_returns, kind="stable")
    w = np.empty(len(group_returns))
    w[order] = rank_weights(np.asarray(group_masses, dtype=float)[order], k)
    return w


def _check_k(k: float) -> None:
    if not k >= 0:
        raise ValueError(f"k: must be >= 0, got {k}")


@dataclass
class DBUORConfig(MethodConfig):
    """Settings of DB-UOR-RL."""

    k: float = 1.0
    """Preference degree k of W_k (0: average return; larger: more weight on bad envs)."""
    blocks: int = 100
    """Number of blocks, a perfect d-th power (paper: 100 = 10×10; 256 for Walker 2d)."""
    episodes_per_block: int = 1
    """Episodes run at each block's centre per plan; Ĵ_j is their mean return."""

    def validate(self) -> None:
        _check_k(self.k)
        if self.blocks < 1:
            raise ValueError(f"blocks: must be >= 1, got {self.blocks}")
        if self.episodes_per_block < 1:
            raise ValueError(f"episodes_per_block: must be >= 1, got {self.episodes_per_block}")


class DBUOR(Method):
    """DB-UOR-RL: rank the blocks of the range by return, weight them by W_k and their mass."""

    Config = DBUORConfig
    trains_on = "dist"
    uses_k = True

    @classmethod
    def search_space(cls, trial, task) -> dict:
        per_dim = trial.suggest_int("blocks_per_parameter", 3, 10)
        return {"blocks": per_dim**task.space.dim}

    def setup(self, task, rng: np.random.Generator) -> None:
        super().setup(task, rng)
        self.blocks = blocks(task.space, self.config.blocks, task.dist)

    def plan(self, rng: np.random.Generator, iteration: int) -> list[dict[str, float]]:
        centers = np.repeat(self.blocks.centers, self.config.episodes_per_block, axis=0)
        return self.task.space.to_dicts(centers)

    def block_weights(self, episodes: Sequence) -> tuple[np.ndarray, np.ndarray]:
        """Block index of each episode ``(E,)`` and the weight w_j of each block ``(n,)``."""
        x = np.array([self.task.space.to_array(e.params) for e in episodes])
        block = self.blocks.index_of(x)
        count = np.bincount(block, minlength=self.blocks.n)
        if (count == 0).any():
            raise ValueError("DB-UOR: every block needs at least one episode per iteration")
        mean_return = np.bincount(block, weights=[e.ret for e in episodes]) / count
        return block, weights_by_rank(mean_return, self.blocks.masses, self.config.k)

    def weigh(self, episodes: Sequence, iteration: int) -> np.ndarray:
        block, w = self.block_weights(episodes)
        count = np.bincount(block, minlength=self.blocks.n)
        return w[block] / count[block]  # a block's episodes share its weight


@dataclass
class DFUORConfig(MethodConfig):
    """Settings of DF-UOR-RL."""

    k: float = 1.0
    """Preference degree k of W_k."""
    n1: int = 10
    """Number of clusters per plan."""
    n2: int = 10
    """Consecutive episodes per cluster."""
    correlation: float = 0.9
    """Lag-1 correlation of the environment's parameter stream (Assumption 5), in [0, 1)."""

    def validate(self) -> None:
        _check_k(self.k)
        if self.n1 < 1 or self.n2 < 1:
            raise ValueError(f"n1, n2: must be >= 1, got {self.n1}, {self.n2}")
        if not 0.0 <= self.correlation < 1.0:
            raise ValueError(f"correlation: must be in [0, 1), got {self.correlation}")


class DFUOR(Method):
    """DF-UOR-RL: rank clusters of consecutive observed environments, weight them by W_k."""

    Config = DFUORConfig
    trains_on = "dist"
    uses_k = True

    @classmethod
    def search_space(cls, trial, task) -> dict:
        return {
            "n1": trial.suggest_int("n1", 4, 20),
            "n2": trial.suggest_int("n2", 2, 10),
            "correlation": trial.suggest_float("correlation", 0.0, 0.95),
        }

    def setup(self, task, rng: np.random.Generator) -> None:
        super().setup(task, rng)
        self.stream = task.stream(self.config.correlation)

    def plan(self, rng: np.random.Generator, iteration: int) -> list[dict[str, float]]:
        # Observe the next n1·n2 parameters the environment supplies (Algorithm 2, line 5).
        return self.task.space.to_dicts(self.stream.draw(rng, self.config.n1 * self.config.n2))

    def cluster_weights(self, episodes: Sequence) -> tuple[np.ndarray, np.ndarray]:
        """Cluster index of each episode ``(E,)`` and the weight w_j of each cluster ``(n,)``."""
        n2 = self.config.n2
        if len(episodes) % n2:
            raise ValueError(f"DF-UOR: {len(episodes)} episodes do not form clusters of {n2}")
        n_clusters = len(episodes) // n2
        cluster = np.arange(len(episodes)) // n2
        mean_return = np.array([e.ret for e in episodes]).reshape(n_clusters, n2).mean(axis=1)
        return cluster, weights_by_rank(mean_return, np.ones(n_clusters), self.config.k)

    def weigh(self, episodes: Sequence, iteration: int) -> np.ndarray:
        cluster, w = self.cluster_weights(episodes)
        return w[cluster] / self.config.n2
