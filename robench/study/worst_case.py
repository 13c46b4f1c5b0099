"""The worst case over the uncertainty set: which parameters break a policy, and how badly.

The paper's worst 10% is a sample, the mean of the worst tenth of 100 random environments.
The robust-RL field's other number is the worst return over the whole box of parameters
(the task's ``space``: Table 1/4's ranges). Two estimates of it:

- :func:`mesh_worst`, the minimum over a mesh of ``points`` values of each parameter's range,
  ends included (the grid protocol of RRLS and of M2TD3-style papers);
- :func:`search_worst`, an adversarial search over the box with a fixed budget of episodes
  (Optuna's CMA-ES or TPE, seeded). It knows what the random test set found: its worst
  environment starts CMA-ES, and every test environment is a finished trial for TPE, so the
  worst return it reports is never above the test set's minimum.

Both compare candidates on **common random numbers**: every candidate runs its episodes from
the same initial states (and, with sampled actions, the same action noise), so two candidates
differ by their parameters alone. A minimum over many candidates is biased low by the
selection itself, so the worst parameters found are **re-evaluated on fresh episodes**
(initial states and noise that no candidate saw): that mean is the number to quote.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

__all__ = ["SAMPLERS", "WorstCase", "crn_returns", "mesh_worst", "search_worst"]

SAMPLERS = ("cmaes", "tpe")
"""The adversarial search's Optuna samplers."""

_CRN_TAG = 0x43524E  # "CRN": the candidates' shared episodes
_FRESH_TAG = 0x465245  # "FRE": the re-evaluation's episodes, which no candidate saw
_NOISE_TAG = 0x4E4F49  # "NOI": sampled actions' noise, per episode


@dataclass
class WorstCase:
    """The worst parameters one estimate found.

    Attributes:
        how: ``mesh`` or ``search``.
        params: The worst parameters found.
        value: Their mean return on the estimate's own episodes (biased low by selection).
        fresh: Their returns on fresh episodes; :attr:`fresh_mean` is the number to quote.
        found_by: ``mesh``, ``search`` or ``test set`` (the search's start was the worst).
        candidates: Parameters tried.
        episodes: Episodes spent on them (the fresh ones not counted).
        frame: Every candidate: its parameters, ``value`` and ``source``.
    """

    how: str
    params: dict[str, float]
    value: float
    fresh: list[float]
    found_by: str
    candidates: int
    episodes: int
    frame: pd.DataFrame = field(repr=False)

    @property
    def fresh_mean(self) -> float:
        return float(np.mean(self.fresh))

    @property
    def fresh_sd(self) -> float:
        return float(np.std(self.fresh, ddof=1)) if len(self.fresh) > 1 else 0.0

    def to_dict(self) -> dict:
        """The JSON record (the candidates go to a CSV of their own)."""
        return {
            "how": self.how,
            "params": self.params,
            "value": self.value,
            "fresh": self.fresh,
            "fresh_mean": self.fresh_mean,
            "fresh_sd": self.fresh_sd,
            "found_by": self.found_by,
            "candidates": self.candidates,
            "episodes": self.episodes,
        }


def _seeds(seed: int, tag: int, n: int) -> list[int]:
    rng = np.random.default_rng(np.random.SeedSequence([seed, tag]))
    return rng.integers(0, 2**31 - 1, size=n).tolist()


def crn_returns(
    agent,
    task,
    params: Sequence[dict[str, float]],
    episodes: int,
    seed: int,
    *,
    deterministic: bool = True,
    num_envs: int = 8,
    fresh: bool = False,
) -> np.ndarray:
    """``(len(params), episodes)`` returns, every candidate on the same episodes: episode
    ``j`` of each starts from the same state and, with sampled actions of a robench policy,
    draws the same noise (its own stream, seeded by ``[seed, j]``). ``fresh``: episodes of
    another stream, which the candidates never ran."""
    from robench.ppo.rollout import collect
    from robench.stepping import make_stepper

    tag = _FRESH_TAG if fresh else _CRN_TAG
    resets = _seeds(seed, tag, episodes) * len(params)
    plan = [p for p in params for _ in range(episodes)]
    if agent.policy is None or deterministic:  # the mean action, or another library's policy
        from robench.evaluate import evaluate

        acts = agent.runner if agent.policy is None else agent.policy
        frame = evaluate(acts, task, params, episodes, seed, num_envs,
                         deterministic=True, reset_seeds=resets)  # fmt: skip
        return frame["return"].to_numpy(np.float64).reshape(len(params), episodes)
    # a robench policy's sampled actions, each episode its own noise stream
    policy = agent.policy
    log_std = policy.net.params["log_std"]
    streams: dict[int, np.random.Generator] = {}

    def act(ids: np.ndarray, raw: np.ndarray) -> np.ndarray:
        mean = policy.net.mean(policy.normalize(raw))
        noise = []
        for e in ids.tolist():
            if e not in streams:
                streams[e] = np.random.default_rng([seed, tag, e % episodes, _NOISE_TAG])
            noise.append(streams[e].standard_normal(mean.shape[1]))
        return mean + np.exp(log_std) * np.stack(noise)

    stepper = make_stepper(task, max(1, min(num_envs, len(plan))))
    try:
        batch = collect(stepper, None, plan, task.max_episode_steps, rng=None,
                        reset_seeds=resets, deterministic=True, record=False,
                        actions=act)  # fmt: skip
    finally:
        stepper.close()
    return batch.returns.reshape(len(params), episodes)


def _fresh(agent, task, params, fresh: int, seed: int, deterministic: bool, num_envs: int):
    out = crn_returns(agent, task, [params], fresh, seed, deterministic=deterministic,
                      num_envs=num_envs, fresh=True)  # fmt: skip
    return [float(x) for x in out[0]]


def mesh_worst(
    agent,
    task,
    points: int = 10,
    episodes: int = 1,
    seed: int = 0,
    *,
    deterministic: bool = True,
    num_envs: int = 8,
    fresh: int = 10,
) -> WorstCase:
    """The minimum over a mesh of ``points`` values per parameter (``points ** dim``
    candidates, each ``episodes`` episodes), re-evaluated on ``fresh`` fresh episodes."""
    if points < 2 or episodes < 1 or fresh < 1:
        raise ValueError("mesh_worst: points must be >= 2, episodes and fresh >= 1")
    box = task.space
    axes = [np.linspace(lo, hi, points) for lo, hi in zip(box.low, box.high)]
    params = [dict(zip(box.names, map(float, x))) for x in itertools.product(*axes)]
    returns = crn_returns(agent, task, params, episodes, seed, deterministic=deterministic,
                          num_envs=num_envs)  # fmt: skip
    values = returns.mean(axis=1)
    frame = pd.DataFrame(params)
    frame["value"], frame["source"] = values, "mesh"
    worst = int(np.argmin(values))
    return WorstCase(
        "mesh", params[worst], float(values[worst]),
        _fresh(agent, task, params[worst], fresh, seed, deterministic, num_envs),
        "mesh", len(params), len(params) * episodes, frame,
    )  # fmt: skip


def search_worst(
    agent,
    task,
    budget: int = 200,
    episodes: int = 1,
    seed: int = 0,
    *,
    sampler: str = "cmaes",
    prior: pd.DataFrame | None = None,
    deterministic: bool = True,
    num_envs: int = 8,
    fresh: int = 10,
) -> WorstCase:
    """An adversarial search for the box's worst parameters: ``budget`` episodes in all,
    ``episodes`` per candidate on common random numbers, ``num_envs`` candidates at a time.

    Args:
        prior: What a test set already measured, one row per environment with the task's
            parameter columns and ``return`` (the mean over its episodes): its worst row
            starts CMA-ES; TPE gets every row as a finished trial. A prior row inside the box
            counts as a candidate (``source`` "test set"), so the worst found is at most the
            prior's minimum.
        sampler: ``cmaes`` or ``tpe`` (:data:`SAMPLERS`), seeded by ``seed``.
    """
    import optuna

    if sampler not in SAMPLERS:
        raise ValueError(f"search sampler must be one of {', '.join(SAMPLERS)}, got {sampler!r}")
    if episodes < 1 or fresh < 1 or budget < episodes:
        raise ValueError("search_worst: episodes and fresh must be >= 1, budget >= episodes")
    box = task.space
    names = list(box.names)
    dists = {n: optuna.distributions.FloatDistribution(float(lo), float(hi))
             for n, lo, hi in zip(names, box.low, box.high)}  # fmt: skip
    known = pd.DataFrame(columns=[*names, "value", "source"])
    if prior is not None and len(prior):
        inside = box.contains(prior[names].to_numpy(np.float64))
        known = prior.loc[inside, names].copy()
        known["value"], known["source"] = prior.loc[inside, "return"].to_numpy(), "test set"
    if sampler == "cmaes":
        chosen = optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    else:
        chosen = optuna.samplers.TPESampler(seed=seed, n_startup_trials=10)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=chosen)
    if sampler == "cmaes" and len(known):  # its first candidate: the test set's worst
        study.enqueue_trial({n: float(known.loc[known["value"].idxmin(), n]) for n in names})
    if sampler == "tpe":
        for row in known.itertuples(index=False):
            study.add_trial(optuna.trial.create_trial(
                params={n: float(getattr(row, n)) for n in names}, distributions=dists,
                value=float(row.value)))  # fmt: skip
    rows = []
    left = budget // episodes
    while left > 0:
        trials = [study.ask(dists) for _ in range(min(num_envs, left))]
        params = [{n: float(t.params[n]) for n in names} for t in trials]
        values = crn_returns(agent, task, params, episodes, seed, deterministic=deterministic,
                             num_envs=num_envs).mean(axis=1)  # fmt: skip
        for t, p, v in zip(trials, params, values):
            study.tell(t, float(v))
            rows.append({**p, "value": float(v), "source": "search"})
        left -= len(trials)
    frame = pd.concat([known, pd.DataFrame(rows)], ignore_index=True)
    worst = int(frame["value"].to_numpy(np.float64).argmin())
    params = {n: float(frame.loc[worst, n]) for n in names}
    return WorstCase(
        "search", params, float(frame.loc[worst, "value"]),
        _fresh(agent, task, params, fresh, seed, deterministic, num_envs),
        str(frame.loc[worst, "source"]), len(rows), len(rows) * episodes, frame,
    )  # fmt: skip
