"""Episode rollouts over a batch of environments in one process.

Every planned episode runs to completion (termination, or truncation at the task's step limit)
on one of ``num_envs`` envs stepped side by side; the policy is evaluated once per step for all
active envs. Samples are gathered in large per-step arrays and reordered once at the end so
that each episode's samples are contiguous and episodes appear in plan order.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from robench.episode import Episode  # re-exported: the rollout makes them
from robench.ppo.policy import LOG_2PI, Policy
from robench.stepping import GymStepper, Stepper

__all__ = ["Batch", "Episode", "collect"]

# ``np.clip`` is a Python function that ends in this ufunc (``numpy/_core/_methods.py``);
# calling the ufunc itself gives the same values without ~2 µs of dispatch per call.
_clip = getattr(getattr(np, "_core", None), "umath", np).clip


@dataclass
class Batch:
    """The samples of one iteration, episode by episode (``T`` samples, ``E`` episodes).

    Attributes:
        episodes: ``E`` episodes in plan order.
        obs: ``(T, obs_dim)`` observations *as the policy saw them* (normalised).
        raw_obs: ``(T, obs_dim)`` raw observations (for the normaliser's statistics).
        actions: ``(T, act_dim)`` sampled actions, before clipping to the bounds.
        logp: ``(T,)`` log-probability of each action under the rollout policy.
        values: ``(T,)`` critic values.
        rewards: ``(T,)`` rewards.
        episode_id: ``(T,)`` index of each sample's episode.
        last_values: ``(E,)`` value of the state after the last step (0 when terminated).
        last_obs: ``(E, obs_dim)`` that state as the policy saw it (normalised; zeros when
            terminated), so that values can be recomputed with a newer critic.
    """

    episodes: list[Episode]
    obs: np.ndarray
    raw_obs: np.ndarray
    actions: np.ndarray
    logp: np.ndarray
    values: np.ndarray
    rewards: np.ndarray
    episode_id: np.ndarray
    last_values: np.ndarray = field(repr=False)
    last_obs: np.ndarray | None = field(default=None, repr=False)

    @property
    def n_samples(self) -> int:
        return int(self.rewards.shape[0])

    @property
    def returns(self) -> np.ndarray:
        """``(E,)`` undiscounted return of each episode."""
        return np.array([e.ret for e in self.episodes])


def collect(
    envs: Stepper | Sequence,
    policy: Policy | None,
    plan: Sequence[dict[str, float]] | Callable[[], Sequence[dict[str, float]]],
    max_episode_steps: int,
    *,
    rng: np.random.Generator | None,
    reset_seeds: Sequence[int] | np.random.Generator,
    min_steps: int = 0,
    deterministic: bool = False,
    record: bool = True,
    actions: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
) -> Batch:
    """Run planned episodes to completion and return their samples.

    Args:
        envs: A :class:`~robench.stepping.Stepper` (``robench.stepping.make_stepper``), or a
            list of unwrapped parametric envs (no time limit of their own), stepped through
            Gymnasium; at most ``n`` episodes run at once.
        policy: The policy to run; its weights and normaliser are frozen for the rollout (None
            with ``actions``).
        plan: The parameters of each episode, in order; or a callable returning the next round
            of them, called again (when the queue runs dry) until ``min_steps`` steps have been
            sampled. A round once started always runs to its end, so that a method sees every
            episode it planned.
        max_episode_steps: Step limit; an episode that reaches it is truncated and bootstrapped.
        rng: Source of the action noise (unused when ``deterministic``).
        reset_seeds: Seed of each episode's ``reset`` (one per planned episode, so an episode's
            initial state does not depend on which env ran it), or a Generator to draw them.
        min_steps: With a callable ``plan``: keep pulling rounds until this many steps.
        deterministic: Take the mean action (evaluation).
        record: Keep the samples for an update; when False only episode returns and lengths are
            kept (evaluation), and the sample arrays are empty.
        actions: Acts instead of ``policy`` (which may then be None): receives the ``(n,)``
            plan indices of the active episodes and their ``(n, obs_dim)`` raw observations,
            returns their ``(n, act_dim)`` actions, clipped to the action box like the
            policy's. Evaluation only (``record`` False): the random policy of the normalised
            scores and any policy from another library run on this very loop.

    Returns:
        The :class:`Batch`, episodes in plan order.
    """
    stepper = envs if isinstance(envs, Stepper) else GymStepper(envs)
    next_round = plan if callable(plan) else None
    queue: list[dict[str, float]] = list(next_round() if next_round else plan)
    if not queue:
        raise ValueError("collect: empty plan")
    seed_rng = reset_seeds if isinstance(reset_seeds, np.random.Generator) else None
    if seed_rng is None and (next_round is not None or len(reset_seeds) != len(queue)):
        raise ValueError("collect: need one reset seed per planned episode (or a Generator)")
    # locals, not attributes: the loop below reads them at every step
    actor_mean, std, log_norm, low, high, normalizer, clip = _acting(
        stepper, policy, actions, rng=rng, deterministic=deterministic, record=record
    )

    def normalize(raw: np.ndarray) -> np.ndarray:
        if normalizer is None:
            return raw
        return _clip((raw - normalizer[0]) / normalizer[1], -clip, clip)

    n_slots = stepper.n
    every_slot = np.arange(n_slots, dtype=np.intp)
    slot_episode = np.full(n_slots, -1)
    slot_steps = np.zeros(n_slots, dtype=np.int64)
    slot_ret = np.zeros(n_slots)  # the running return of each slot's episode
    obs_dim = stepper.observation_space.shape[0]
    current_obs = np.zeros((n_slots, obs_dim))  # each slot's latest raw observation
    rets: list[float] = []
    lengths: list[int] = []
    terminated: list[bool] = []
    final_obs: dict[int, np.ndarray] = {}
    total_steps = 0

    def start(slot: int) -> bool:
        e = len(rets)
        if e >= len(queue):
            if next_round is None or total_steps >= min_steps:
                slot_episode[slot] = -1
                return False
            queue.extend(next_round())
        seed = int(seed_rng.integers(0, 2**31 - 1)) if seed_rng is not None else reset_seeds[e]
        current_obs[slot] = stepper.reset(slot, int(seed), queue[e])
        rets.append(0.0)
        lengths.append(0)
        terminated.append(False)
        slot_episode[slot] = e
        slot_steps[slot] = 0
        slot_ret[slot] = 0.0
        return True

    active = np.array([s for s in range(n_slots) if start(s)], dtype=np.intp)
    chunks: dict[str, list[np.ndarray]] = {k: [] for k in ("x", "raw", "a", "noise", "r", "e")}

    while active.size:
        # While every slot runs (most of a rollout), whole arrays stand in for the fancy
        # indexing by ``active``: the same values, without a gather and a scatter per array.
        full = active.size == n_slots
        raw = current_obs.copy() if full else current_obs[active]
        ids = slot_episode.copy() if full else slot_episode[active]
        if actions is not None:
            x = a = actions(ids, raw)
        else:
            x = normalize(raw)
            mean = actor_mean(x)
            if deterministic:
                a = mean
            else:
                noise = rng.standard_normal(mean.shape)
                a = mean + std * noise
        a_env = _clip(a, low, high)
        total_steps += len(active)
        next_obs, r, term = stepper.step(every_slot if full else active, a_env)
        # a slot whose episode ends gets its next reset below; the slots' returns and step
        # counts in one operation each (a return is still the sum of its rewards in time
        # order); the slots whose episodes end, one by one
        if full:
            current_obs[...] = next_obs
            slot_ret += r
            slot_steps += 1
            ending = np.flatnonzero(term | (slot_steps >= max_episode_steps))
        else:
            current_obs[active] = next_obs
            slot_ret[active] += r
            slot_steps[active] += 1
            ending = np.flatnonzero(term | (slot_steps[active] >= max_episode_steps))
        still = active
        if ending.size:
            idle = []
            for j in ending.tolist():
                s, e = int(active[j]), int(ids[j])
                rets[e] = float(slot_ret[s])
                lengths[e] = int(slot_steps[s])
                terminated[e] = bool(term[j])
                if not term[j] and record:
                    final_obs[e] = next_obs[j]
                if not start(s):
                    idle.append(j)
            if idle:
                still = np.delete(active, idle)
        if record:
            chunks["x"].append(x)
            chunks["raw"].append(raw)
            chunks["a"].append(a)
            if not deterministic:
                chunks["noise"].append(noise)
            chunks["r"].append(r)
            chunks["e"].append(ids)
        active = still

    return _assemble(
        queue[: len(rets)],
        rets,
        lengths,
        terminated,
        final_obs,
        chunks,
        policy=policy,
        normalize=normalize,
        log_norm=log_norm,
        record=record,
        deterministic=deterministic,
    )


def _acting(stepper: Stepper, policy: Policy | None, actions, *, rng, deterministic, record):
    """What the loop acts with: ``(actor_mean, std, log_norm, low, high, normalizer, clip)``,
    the policy's frozen for the rollout (the first three None with an ``actions`` callable,
    which acts instead, and the last two then None: raw observations)."""
    if actions is not None:
        if record:
            raise ValueError("collect: an actions callable is for evaluation (record=False)")
        low = np.asarray(stepper.action_space.low, dtype=np.float64)
        high = np.asarray(stepper.action_space.high, dtype=np.float64)
        return None, None, None, low, high, None, None
    if not deterministic and rng is None:
        raise ValueError("collect: stochastic rollouts need an rng")
    net = policy.net
    actor_mean = net.frozen_mean()  # the weights are frozen for the whole rollout
    log_std = net.params["log_std"]
    std = np.exp(log_std)
    log_norm = float(log_std.sum()) + 0.5 * log_std.shape[0] * LOG_2PI
    low, high = policy.action_low, policy.action_high
    return actor_mean, std, log_norm, low, high, policy.normalizer(), policy.obs_clip


def _assemble(
    queue, rets, lengths, terminated, final_obs, chunks, *, policy, normalize, log_norm, record,
    deterministic,
) -> Batch:  # fmt: skip
    """The loop's per-step chunks reordered once into a :class:`Batch`: each episode's samples
    contiguous, episodes in plan order; the critic's values in one forward pass."""
    episodes = []
    offset = 0
    for e in range(len(rets)):
        episodes.append(Episode(dict(queue[e]), rets[e], lengths[e], terminated[e], e, offset))
        offset += lengths[e]
    if not record:
        empty = np.zeros(0)
        return Batch(episodes, empty, empty, empty, empty, empty, empty, empty.astype(int), empty)

    episode_id = np.concatenate(chunks["e"])
    order = np.argsort(episode_id, kind="stable")  # contiguous episodes, time order kept

    def gather(key: str) -> np.ndarray:
        return np.concatenate(chunks[key])[order]

    if deterministic:
        logp = np.zeros(len(order))
    else:
        # each sample's log-density, row by row as the loop would have computed it per step
        noise = gather("noise")
        logp = -0.5 * (noise**2).sum(-1) - log_norm

    obs = gather("x")
    net = policy.net
    values = net.value(obs)  # one large forward pass instead of one per step

    last_values = np.zeros(len(episodes))
    last_obs = np.zeros((len(episodes), obs.shape[1]))
    if final_obs:
        idx = sorted(final_obs)
        last_obs[idx] = normalize(np.stack([final_obs[e] for e in idx]))
        last_values[idx] = net.value(last_obs[idx])
    return Batch(
        episodes,
        obs,
        gather("raw"),
        gather("a"),
        logp,
        values,
        gather("r"),
        episode_id[order],
        last_values,
        last_obs,
    )
