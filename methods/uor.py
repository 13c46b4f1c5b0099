"""UOR-RL (You et al., "User-Oriented Robust Reinforcement Learning", AAAI 2023).

Both algorithms maximise the UOR metric E_k = ∫ D(p) J(π, p) W_k(h(π, p)) dp with the
preference W_k(x) = (k+1)(1−x)^k (Eq. 1–3): environments are ranked by the policy's return and
weighted by the integral of W_k over their rank interval, and each episode's advantages are
scaled by its weight in the shared PPO update (the paper's Policy_Update on Ê).

- **DB-UOR-RL** (Algorithm 1) knows D. It divides the range into blocks (Set_Division,
  Algorithm 3), runs the policy once in each block at a point p_j of it ("arbitrarily chosen",
  line 4), sorts the blocks by return and gives block j the weight
  w_j = ∫_M^{M+m_j} W_k(x) dx, with m_j = ∫_{𝒫_j} D the block's mass and M the mass of the
  blocks ranked below it (lines 9–14). With ``jitter`` (default, as the authors' code does)
  p_j is redrawn uniformly inside its block every plan, so training covers the whole range
  rather than n fixed points; without it p_j is the block's centre.
- **DF-UOR-RL** (Algorithm 2) does not know D: it only observes the parameters the
  environment supplies, a stream of slowly drifting draws from D (Assumption 5). It forms n1
  clusters of n2 consecutive episodes, ranks the clusters by mean return Ĵ_j and gives the j-th
  worst the weight w_j = ∫_{(j−1)/n1}^{j/n1} W_k(x) dx (lines 8–13), shared by its episodes. It
  never reads D's density or CDF.

**How a group's weight reaches the PPO loss** (``loss_average``). ``"episode"`` (default): each
episode of group j gets w_j / (episodes of j), so the update follows the gradient of
Ê = Σ_j w_j Ĵ_j with Ĵ_j the group's mean return (a return's gradient sums over its steps).
``"group"``: each *sample* of group j gets w_j / (samples of j), i.e. the loss is Σ_j w_j times
the mean PPO loss over group j's samples, as in the authors' code; a group of long episodes
then counts no more than one of short ones.

**How the weighted advantages are standardised** (``advantage_norm``, default
``"weighted"``). The advantages are centred and scaled by the weights' mean and std, so that
Σ w (Â − μ_w) = 0: however concentrated the weights at a large k, the update never pushes
probability away from every sampled action at once. This is *not* the authors' rule. Their
code standardises within each block or cluster, which is ``ppo.advantage_norm: group`` here.
The choice comes from an ablation: both methods at k 1 and 21, on Hopper, Half Cheetah and
Reacher, 3 seeds each, with the reduced suite's settings (``benchmarks/uor_ablation.py``,
``benchmarks/results/uor_ablation.md``). Each rule's own-target mean was scored from 0 (the
worst rule in that task and k) to 1 (the best), then averaged:

- DB-UOR: weighted 0.66, batch 0.50, group 0.41;
- DF-UOR: weighted 0.71, group 0.61, batch 0.25.

Standardising without the weights (``batch``, version 0) let the policy's entropy rise at
k = 21 on Hopper and Half Cheetah. No rule made k = 21 beat k = 1 on the worst 10% except
``group``, on Hopper only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from robench.method import FieldError, Method, MethodConfig
from robench.metrics import rank_weights
from robench.params import blocks, grid_counts
from robench.words import plural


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


@dataclass
class UORConfig(MethodConfig):
    """Settings both UOR-RL algorithms share."""

    k: float = 1.0
    """Preference degree k of W_k (0: average return; larger: more weight on bad envs)."""
    loss_average: Literal["episode", "group"] = "episode"
    """How a group's weight is spread: per episode (the gradient of Ê) or per sample of the
    group (the authors' code: each block's PPO loss averaged over its samples)."""

    def validate(self) -> None:
        if not (self.k >= 0 and np.isfinite(self.k)):
            raise FieldError("k", f"must be a finite number >= 0, got {self.k}")
        if self.loss_average not in ("episode", "group"):
            raise FieldError(
                "loss_average", f"must be 'episode' or 'group', got {self.loss_average!r}"
            )


def spread_group_weights(group: np.ndarray, w: np.ndarray, episodes, how: str) -> np.ndarray:
    """Episode weights from group weights.

    Args:
        group: ``(E,)`` group index of each episode.
        w: ``(n,)`` weight of each group.
        episodes: The ``E`` episodes (their ``length`` is used with ``how="group"``).
        how: ``"episode"``: w_j / (episodes of group j); ``"group"``: w_j / (samples of j),
            which the core then applies to each of the episode's samples.

    Returns:
        ``(E,)`` weights.
    """
    if how == "group":
        size = np.bincount(group, weights=[e.length for e in episodes], minlength=len(w))
    else:
        size = np.bincount(group, minlength=len(w)).astype(float)
    return w[group] / size[group]


@dataclass
class DBUORConfig(UORConfig):
    """Settings of DB-UOR-RL."""

    blocks: int = 100
    """Number of blocks, a perfect d-th power (paper: 100 = 10×10; 256 for Walker 2d)."""
    episodes_per_block: int = 1
    """Episodes run in each block per plan; Ĵ_j is their mean return."""
    jitter: bool = True
    """Redraw each block's point uniformly inside the block every plan (the authors' code);
    False: always the block's centre."""

    def validate(self) -> None:
        super().validate()
        if self.blocks < 1:
            raise FieldError("blocks", f"must be >= 1, got {self.blocks}")
        if self.episodes_per_block < 1:
            raise FieldError("episodes_per_block", f"must be >= 1, got {self.episodes_per_block}")


class DBUOR(Method):
    """DB-UOR-RL: rank the blocks of the range by return, weight them by W_k and their mass.

    Its advantages are centred and scaled under the episode weights (``weighted``; see the
    module docstring): version 1. Version 0 standardised them without the weights."""

    label = "DB-UOR"
    version = 1
    advantage_norm = "weighted"
    Config = DBUORConfig
    trains_on = "dist"
    uses_k = True

    @classmethod
    def search_space(cls, trial, task) -> dict:
        per_dim = trial.suggest_int("blocks_per_parameter", 3, 10)
        return {"blocks": per_dim**task.space.dim}

    def check_task(self, task) -> None:
        grid_counts(task.space, self.config.blocks)

    def setup(self, task, rng: np.random.Generator) -> None:
        super().setup(task, rng)
        self.blocks = blocks(task.space, self.config.blocks, task.dist)

    @property
    def episodes_per_plan(self) -> int:
        return int(self.config.blocks * self.config.episodes_per_block)

    def plan(self, rng: np.random.Generator, iteration: int) -> list[dict[str, float]]:
        b, per = self.blocks, self.config.episodes_per_block
        low, high = np.repeat(b.low, per, axis=0), np.repeat(b.high, per, axis=0)
        if self.config.jitter:
            points = low + rng.random(low.shape) * (high - low)
        else:
            points = 0.5 * (low + high)
        return self.task.space.to_dicts(points)

    def block_of(self, episodes: Sequence) -> np.ndarray:
        """Block index of each episode ``(E,)``, from its position in the plan (the core keeps
        plan order, one plan after another), so a jittered point near a block's edge can never
        be counted in its neighbour."""
        per = self.config.episodes_per_block
        index = np.array([e.index for e in episodes])
        return (index % self.episodes_per_plan) // per

    def block_weights(self, episodes: Sequence) -> tuple[np.ndarray, np.ndarray]:
        """Block index of each episode ``(E,)`` and the weight w_j of each block ``(n,)``."""
        block = self.block_of(episodes)
        count = np.bincount(block, minlength=self.blocks.n)
        if (count == 0).any():
            raise ValueError("DB-UOR: every block needs at least one episode per iteration")
        mean_return = np.bincount(block, weights=[e.ret for e in episodes]) / count
        return block, weights_by_rank(mean_return, self.blocks.masses, self.config.k)

    def groups(self, episodes: Sequence) -> np.ndarray:
        """Each episode's block."""
        return self.block_of(episodes)

    def weigh(self, episodes: Sequence, iteration: int) -> np.ndarray:
        block, w = self.block_weights(episodes)
        return spread_group_weights(block, w, episodes, self.config.loss_average)

    def explain(self, iterations: float | None) -> list[str]:
        c = self.config
        where = "a uniform point redrawn in each block" if c.jitter else "each block's centre"
        return [f"{c.blocks} blocks × {plural(c.episodes_per_block, 'episode')}, at {where}"]


@dataclass
class DFUORConfig(UORConfig):
    """Settings of DF-UOR-RL."""

    n1: int = 10
    """Number of clusters per plan."""
    n2: int = 10
    """Consecutive episodes per cluster."""
    correlation: float = 0.99
    """Lag-1 correlation of the environment's parameter stream, in [0, 1). Assumption 5
    needs the n2 parameters of a cluster to be close: at 0.99 and n2 = 10 their spread is
    about 0.17 of D's std (0.9: 0.5; i.i.d.: 0.95), see ``DriftingStream``."""

    def validate(self) -> None:
        super().validate()
        if self.n1 < 1 or self.n2 < 1:
            raise FieldError("n1, n2", f"must be >= 1, got {self.n1}, {self.n2}")
        if not 0.0 <= self.correlation < 1.0:
            raise FieldError("correlation", f"must be in [0, 1), got {self.correlation}")


class DFUOR(Method):
    """DF-UOR-RL: rank clusters of consecutive observed environments, weight them by W_k.

    Its advantages are centred and scaled under the episode weights (``weighted``; see the
    module docstring): version 1. Version 0 standardised them without the weights."""

    label = "DF-UOR"
    version = 1
    advantage_norm = "weighted"
    Config = DFUORConfig
    trains_on = "dist"
    uses_k = True

    @classmethod
    def search_space(cls, trial, task) -> dict:
        return {
            "n1": trial.suggest_int("n1", 4, 20),
            "n2": trial.suggest_int("n2", 2, 10),
            "correlation": trial.suggest_float("correlation", 0.9, 0.995),
        }

    def setup(self, task, rng: np.random.Generator) -> None:
        super().setup(task, rng)
        self.stream = task.stream(self.config.correlation)

    @property
    def episodes_per_plan(self) -> int:
        return int(self.config.n1 * self.config.n2)

    def state_dict(self) -> dict:
        """The stream's position: its last latent draw."""
        z = self.stream._z
        return {"stream_z": None if z is None else z.tolist()}

    def load_state_dict(self, state: dict) -> None:
        z = state.get("stream_z")
        self.stream._z = None if z is None else np.asarray(z, dtype=np.float64)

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

    def groups(self, episodes: Sequence) -> np.ndarray:
        """Each episode's cluster of n2 consecutive episodes."""
        return np.arange(len(episodes)) // self.config.n2

    def weigh(self, episodes: Sequence, iteration: int) -> np.ndarray:
        cluster, w = self.cluster_weights(episodes)
        return spread_group_weights(cluster, w, episodes, self.config.loss_average)

    def explain(self, iterations: float | None) -> list[str]:
        from robench.params import DriftingStream

        c = self.config
        stream = f"a parameter stream at correlation {c.correlation:g}"
        if c.n2 == 1:  # "100 clusters × 1 consecutive episodes" was no English
            return [f"{c.n1} clusters of one episode each, in turn from {stream}"]
        spread = DriftingStream.within_window_spread(c.correlation, c.n2)
        return [
            f"{c.n1} clusters of {c.n2} consecutive episodes each, from {stream} (spread "
            f"within a cluster ≈ {spread:.2f} of D's std)"
        ]
