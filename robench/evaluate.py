"""The test protocol: fixed sets of test environments (the paper's, drawn from D, and any other
test set the task names, such as ``out-of-range``), the policy (its mean action by default,
sampled actions as an option) run once per environment, and the 10×10 heat-map grid over
sub-ranges of the parameters.

Test sets are lists of params (not prebuilt envs); every method and seed of a suite sees the
same lists (a paired comparison), and every metric and any k is computed later from the one
table of returns that :func:`evaluate` produces.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from robench.params import blocks
from robench.ppo.policy import Policy
from robench.ppo.rollout import collect
from robench.stepping import make_stepper
from robench.task import IN_RANGE

__all__ = [
    "RANDOM_TAG",
    "ValidationCurve",
    "evaluate",
    "evaluate_grid",
    "grid_params",
    "random_policy_returns",
    "test_params",
    "test_set_params",
    "test_set_seed",
    "validation_params",
]


def test_params(task, n: int = 100, seed: int = 0) -> list[dict[str, float]]:
    """The fixed test set: ``n`` params drawn from the task's D with ``seed`` (paper: n=100)."""
    return test_set_params(task, IN_RANGE, n, seed)


def test_set_seed(seed: int, name: str) -> np.random.SeedSequence | int:
    """The seed of test set ``name`` under the evaluation seed ``seed``: ``seed`` itself for
    ``in-range`` (the draws robench always made), else ``SeedSequence([seed, h])`` with ``h``
    the first four bytes of the SHA-256 of the name, so each set has its own stream."""
    if name == IN_RANGE:
        return seed
    tag = int.from_bytes(hashlib.sha256(name.encode()).digest()[:4], "big")
    return np.random.SeedSequence([seed, tag])


def test_set_params(task, name: str, n: int = 100, seed: int = 0) -> list[dict[str, float]]:
    """The fixed test set ``name`` of a task (:meth:`robench.task.Task.test_sets`): ``n``
    params drawn from its distribution with the stream :func:`test_set_seed` gives."""
    if n < 1:
        raise ValueError(f"test set size must be >= 1, got {n}")
    dist = task.test_set(name)
    return dist.box.to_dicts(dist.sample(np.random.default_rng(test_set_seed(seed, name)), n))


# Not pytest tests, despite the names.
test_params.__test__ = False  # type: ignore[attr-defined]
test_set_seed.__test__ = False  # type: ignore[attr-defined]
test_set_params.__test__ = False  # type: ignore[attr-defined]


def validation_params(task, n: int = 100, seed: int = 0) -> list[dict[str, float]]:
    """A validation set for tuning, drawn from D with a stream that differs from the test set's
    for the same ``seed`` (so tuning never sees the test environments)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5EED]))
    return task.space.to_dicts(task.dist.sample(rng, n))


def _episode_seeds(seed: int, n_params: int, episodes: int) -> list[int]:
    """Reset seed of each (param, episode): fixed by their indices alone."""
    ss = np.random.SeedSequence(seed)
    return np.random.default_rng(ss).integers(0, 2**31 - 1, size=n_params * episodes).tolist()


def evaluate(
    policy: Policy | Callable[[np.ndarray], np.ndarray],
    task,
    params_list: Sequence[dict[str, float]],
    episodes: int = 1,
    seed: int = 0,
    num_envs: int = 8,
    *,
    deterministic: bool = True,
    stepping: str = "batched",
    reset_seeds: Sequence[int] | None = None,
) -> pd.DataFrame:
    """Run the policy on every test environment.

    Args:
        policy: The policy: a robench :class:`Policy`, or any callable from raw observations
            ``(n, obs_dim)`` to actions ``(n, act_dim)`` (:class:`robench.study.agents.Agent`'s
            ``runner``: a policy of another library), which acts as it chooses
            (``deterministic`` is then its own affair).
        task: The task the params belong to.
        params_list: The test environments.
        episodes: Episodes per environment (each from its own initial state).
        seed: Seeds the initial states; an episode's start depends only on its indices.
        num_envs: Envs stepped side by side.
        deterministic: The mean action (default); False samples actions, with noise drawn
            from a generator seeded by ``seed`` (the result then also depends on ``num_envs``,
            which fixes the order in which episodes draw it).
        stepping: ``batched`` (the task's batched stepper, equal to Gymnasium's ``step``) or
            ``gym`` (see :mod:`robench.stepping`).
        reset_seeds: The reset seed of each episode, environment by environment (``episodes``
            per environment); None: from ``seed`` and the indices. Giving every environment
            the same seeds is common random numbers: candidates then differ by their
            parameters alone (:mod:`robench.study.worst_case`).

    Returns:
        One row per episode: ``param_index``, ``episode``, one column per parameter,
        ``return`` and ``length``.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    plan = [p for p in params_list for _ in range(episodes)]
    stepper = make_stepper(task, max(1, min(num_envs, len(plan))), stepping)
    try:
        own = isinstance(policy, Policy)
        batch = collect(
            stepper,
            policy if own else None,
            plan,
            task.max_episode_steps,
            rng=None if deterministic or not own else np.random.default_rng([seed, 0xAC7]),
            reset_seeds=(
                _episode_seeds(seed, len(params_list), episodes)
                if reset_seeds is None
                else [int(s) for s in reset_seeds]
            ),
            deterministic=deterministic or not own,
            record=False,
            actions=None if own else lambda ids, raw: policy(raw),
        )
    finally:
        stepper.close()
    rows = []
    for i, ep in enumerate(batch.episodes):
        row = {"param_index": i // episodes, "episode": i % episodes}
        row.update(ep.params)
        row.update({"return": ep.ret, "length": ep.length})
        rows.append(row)
    return pd.DataFrame(rows)


class ValidationCurve:
    """The held-out learning curve of one trial (``evaluation.curve``).

    At each share of the budget in ``curve.shares`` the current policy runs on the validation
    set (:func:`validation_params`: drawn from D with a stream of its own, never a test set),
    each environment ``episodes`` times from the same seeded starts at every point, with the
    test protocol's action rule. Its rows travel in the trial's checkpoints, so a resumed
    trial's curve equals a straight run's.
    """

    COLUMNS = ("point", "share", "env_steps", "iteration", "param_index", "episode", "return")

    def __init__(self, task, evaluation, num_envs: int = 8) -> None:
        curve = evaluation.curve
        self.task = task
        self.shares = curve.shares
        self.episodes = evaluation.episodes
        self.deterministic = evaluation.deterministic
        self.num_envs = num_envs
        self.params = validation_params(task, curve.size, evaluation.seed)
        # resets and action noise of their own, apart from the test sets' and training's
        state = np.random.SeedSequence([evaluation.seed, 0x5EED, 1]).generate_state(1)
        self.seed = int(state[0])
        self.rows: list[dict] = []

    @property
    def measured(self) -> int:
        """Points measured so far."""
        return len({r["point"] for r in self.rows})

    def restore(self, rows: Sequence[dict]) -> None:
        """Continue from the rows a checkpoint carried."""
        self.rows = [dict(r) for r in rows]

    def observe(self, policy: Policy, progress: float, env_steps: int, iterations: int) -> None:
        """Measure the next point once ``progress`` reaches its share (one measurement when
        an iteration passes several shares, recorded at the last of them)."""
        point = self.measured
        if point >= len(self.shares) or progress < self.shares[point] - 1e-9:
            return
        while point + 1 < len(self.shares) and progress >= self.shares[point + 1] - 1e-9:
            point += 1  # a long iteration passed this share too: one policy, one point
        frame = evaluate(
            policy,
            self.task,
            self.params,
            self.episodes,
            self.seed,
            self.num_envs,
            deterministic=self.deterministic,
        )
        returns = frame["return"].to_numpy(dtype=np.float64)
        for i, (param, episode) in enumerate(zip(frame["param_index"], frame["episode"])):
            self.rows.append(
                {
                    "point": point,
                    "share": self.shares[point],
                    "env_steps": int(env_steps),
                    "iteration": int(iterations),
                    "param_index": int(param),
                    "episode": int(episode),
                    "return": float(returns[i]),
                }
            )

    def frame(self) -> pd.DataFrame:
        """``validation.csv``: one row per point and validation episode."""
        return pd.DataFrame(self.rows, columns=list(self.COLUMNS))


RANDOM_TAG = 0x52414E44
"""``"RAND"``: the random policy's action streams, apart from every other stream of a seed."""


def random_policy_returns(
    task,
    params_list: Sequence[dict[str, float]],
    episodes: int = 1,
    seed: int = 0,
    num_envs: int = 8,
) -> np.ndarray:
    """Test returns of a policy that acts uniformly at random in the action box: the low end
    of the normalised scores (0 = random policy).

    The episodes are the trials' own (:func:`evaluate`, on the same rollout loop): each test
    environment ``episodes`` times, from the same seeded initial states, on the same stepper.
    Episode ``e``'s actions come from its own generator, seeded by ``[seed, e, RANDOM_TAG]``,
    so the returns depend on the seed alone, not on ``num_envs``.

    Returns:
        ``(len(params_list) * episodes,)`` returns, environment by environment.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    plan = [p for p in params_list for _ in range(episodes)]
    if not plan:
        raise ValueError("random_policy_returns: no test environments")
    stepper = make_stepper(task, max(1, min(num_envs, len(plan))))
    low = np.asarray(stepper.action_space.low, dtype=np.float64)
    high = np.asarray(stepper.action_space.high, dtype=np.float64)
    streams: dict[int, np.random.Generator] = {}

    def uniform(episode_ids: np.ndarray, raw: np.ndarray) -> np.ndarray:
        out = []
        for e in episode_ids.tolist():
            if e not in streams:
                streams[e] = np.random.default_rng([seed, e, RANDOM_TAG])
            out.append(streams[e].uniform(low, high))
        return np.stack(out)

    try:
        batch = collect(
            stepper,
            None,
            plan,
            task.max_episode_steps,
            rng=None,
            reset_seeds=_episode_seeds(seed, len(params_list), episodes),
            deterministic=True,
            record=False,
            actions=uniform,
        )
    finally:
        stepper.close()
    return batch.returns


def grid_params(task, cells: int = 10, per_cell: int = 2, seed: int = 1) -> pd.DataFrame:
    """The heat-map grid: ``cells`` sub-ranges per parameter, ``per_cell`` params in each cell
    drawn from D restricted to the cell.

    Returns:
        One row per param: ``cell`` (flat index), ``cell_<name>`` (index along each parameter),
        and the parameter columns.
    """
    if cells < 1 or per_cell < 1:
        raise ValueError(f"grid needs cells >= 1 and per_cell >= 1, got {cells}, {per_cell}")
    grid = blocks(task.space, [cells] * task.space.dim, task.dist)
    rng = np.random.default_rng(seed)
    index = np.array(np.unravel_index(np.arange(grid.n), grid.counts)).T
    rows = []
    for j in range(grid.n):
        sub = task.dist.restrict(grid.low[j], grid.high[j])
        for x in sub.sample(rng, per_cell):
            row = {"cell": j}
            row.update({f"cell_{n}": int(index[j, i]) for i, n in enumerate(task.space.names)})
            row.update(task.space.to_dict(x))
            rows.append(row)
    return pd.DataFrame(rows)


def evaluate_grid(
    policy: Policy,
    task,
    cells: int = 10,
    per_cell: int = 2,
    seed: int = 1,
    num_envs: int = 8,
    *,
    deterministic: bool = True,
) -> pd.DataFrame:
    """:func:`grid_params` evaluated: its rows plus ``return`` and ``length``."""
    grid = grid_params(task, cells, per_cell, seed)
    params = [task.space.to_dict(row) for row in grid[list(task.space.names)].to_numpy()]
    result = evaluate(policy, task, params, 1, seed, num_envs, deterministic=deterministic)
    grid["return"] = result["return"].to_numpy()
    grid["length"] = result["length"].to_numpy()
    return grid
