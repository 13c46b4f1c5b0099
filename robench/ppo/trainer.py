"""The training loop every method shares: plan → roll out → weigh → weighted PPO update."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from robench import metrics
from robench._typing import is_integer
from robench.budget import Budget
from robench.ppo.config import AdvantageRule, PPOConfig
from robench.ppo.gae import gae
from robench.ppo.policy import Policy
from robench.ppo.rewards import RewardScale, scaled_rewards
from robench.ppo.rollout import collect
from robench.ppo.update import make_optimizer, sample_weights, update
from robench.stepping import make_stepper

__all__ = ["TrainResult", "train"]

CURVE_COLUMNS = [
    "iteration",
    "env_steps",
    "episodes",
    "mean_return",
    "e_k",
    "worst10",
    "e1",
    "kept_fraction",
    "ess",
    "max_weight_share",
    "progress",
    "wall_s",
    "policy_loss",
    "value_loss",
    "entropy",
    "approx_kl",
]


@dataclass
class TrainResult:
    """What training returns: the policy and one curve row per iteration."""

    policy: Policy
    curve: pd.DataFrame
    env_steps: int


def train(
    task,
    method,
    config: PPOConfig,
    budget: Budget | int,
    seed: int,
    *,
    report_k: float = 1.0,
    callback: Callable[[dict[str, Any]], None] | None = None,
    checkpoint: Callable[[dict[str, Any]], None] | None = None,
    checkpoint_every_s: float = 0.0,
    resume: dict[str, Any] | None = None,
    observer: Callable[[Policy, float, int, int], None] | None = None,
) -> TrainResult:
    """Train ``method`` on ``task`` until the ``budget`` is spent.

    An env-step budget counts steps *sampled*, dropped episodes' too, so a selection method
    gets no hidden extra simulation; the last iteration may overshoot it (iterations are
    whole). Before each iteration the method's ``progress`` is set to the fraction of the
    budget spent, so that a schedule (a warm-up, a κ growth) means the same in every suite.

    Args:
        task: A :class:`~robench.task.Task` with ``make_unwrapped``.
        method: A :class:`~robench.method.Method` (``setup`` is called here).
        config: PPO settings.
        budget: A :class:`~robench.budget.Budget`, or an int: env steps to sample in total.
        seed: Seeds the initial weights, the plan, the action noise, the env resets and the
            minibatches (independent streams of one ``SeedSequence``).
        report_k: k of the curve's E_k column when the method has none.
        callback: Called after each iteration with its curve row (progress bars), plus
            ``budget_unit``, ``budget_amount``, ``budget_used`` and ``k``.
        checkpoint: Called with the whole training state (see :mod:`robench.ppo.checkpoint`)
            at the end of an iteration once ``checkpoint_every_s`` seconds have passed since
            the last call (0: every iteration), unless the budget is spent.
        checkpoint_every_s: Seconds between checkpoints.
        resume: A state given to ``checkpoint`` earlier by the same trial: training goes on
            from it and ends exactly as the uninterrupted run would.
        observer: Called after each iteration with ``(policy, progress, env_steps,
            iterations)`` (the share of the budget spent so far): the held-out curve of
            :class:`robench.evaluate.ValidationCurve`. It must not change the policy, and
            draws on no stream of training, so training is the same with it or without.

    Returns:
        The :class:`TrainResult`. Its curve has one row per iteration, with the method's
        weight diagnostics (``kept_fraction``, ``ess``, ``max_weight_share``: see
        :func:`robench.metrics.weight_diagnostics`) beside the training returns.
    """
    if not isinstance(budget, Budget):
        if not is_integer(budget) or budget <= 0:
            raise ValueError(f"budget must be a Budget or env steps > 0, got {budget!r}")
        budget = Budget("env_steps", int(budget))
    stepper = make_stepper(task, config.num_envs, config.stepping)
    run = _start(task, method, config, seed, stepper)
    if resume is not None:
        _restore(run, resume)
    run.t0 = time.perf_counter() - run.wall0
    last_checkpoint = time.perf_counter()
    k = method.k if method.k is not None else report_k
    rule = AdvantageRule.of(config, method.advantage_norm)
    while not budget.exhausted(run.steps, run.iteration, run.episodes):
        method.progress = budget.progress(run.steps, run.iteration, run.episodes)
        row = _iterate(run, task, stepper, config, rule, k)
        steps, iteration, episodes = run.steps, run.iteration, run.episodes
        if callback is not None:
            callback(
                {
                    **row,
                    "budget_unit": budget.unit,
                    "budget_amount": budget.amount,
                    "budget_used": budget.used(steps, iteration, episodes),
                    "k": k,
                }
            )
        if observer is not None:  # before the checkpoint, which then holds what it measured
            observer(run.policy, budget.progress(steps, iteration, episodes), steps, iteration)
        due = time.perf_counter() - last_checkpoint >= checkpoint_every_s
        if checkpoint is not None and due and not budget.exhausted(steps, iteration, episodes):
            checkpoint(_state(run))
            last_checkpoint = time.perf_counter()
    stepper.close()
    return TrainResult(run.policy, pd.DataFrame(run.rows, columns=CURVE_COLUMNS), run.steps)


@dataclass
class _Run:
    """What training carries from one iteration to the next, and a checkpoint holds."""

    method: Any
    policy: Policy
    optimizer: Any
    reward_scale: RewardScale
    rngs: dict[str, np.random.Generator]
    rows: list[dict[str, Any]] = field(default_factory=list)
    steps: int = 0
    iteration: int = 0
    episodes: int = 0
    wall0: float = 0.0  # seconds trained before a resume
    t0: float = 0.0  # perf_counter at the (virtual) start, resumes included


def _start(task, method, config: PPOConfig, seed: int, stepper) -> _Run:
    """The initial state: the six streams of ``seed``, the policy, Adam, the reward scale,
    and the method set up on the task."""
    init_rng, plan_rng, noise_rng, env_rng, mb_rng, setup_rng = (
        np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(6)
    )
    space = stepper.observation_space
    act = stepper.action_space
    policy = Policy.create(space.shape[0], act.shape[0], act.low, act.high, config, init_rng)
    optimizer = make_optimizer(policy.net, config)
    reward_scale = RewardScale(config.gamma)
    method.setup(task, setup_rng)
    rngs = {
        "init": init_rng,
        "plan": plan_rng,
        "noise": noise_rng,
        "env": env_rng,
        "minibatch": mb_rng,
        "setup": setup_rng,
    }
    return _Run(method, policy, optimizer, reward_scale, rngs)


def _restore(run: _Run, resume: dict[str, Any]) -> None:
    """Training state from a checkpoint of the same trial (:func:`_state`'s)."""
    policy, optimizer = run.policy, run.optimizer
    meta, arrays = resume["meta"], resume["arrays"]
    policy.net.flat[...] = arrays["flat"]
    try:
        optimizer.load_state(arrays, meta)
    except KeyError as exc:
        from robench.ppo.checkpoint import CheckpointError

        raise CheckpointError(f"not a checkpoint of this optimiser (no {exc})") from None
    if policy.obs_rms is not None:
        policy.obs_rms.mean, policy.obs_rms.var = arrays["obs_mean"], arrays["obs_var"]
        policy.obs_rms.count = float(meta["obs_count"])
    rms = run.reward_scale.rms
    rms.mean, rms.var, rms.count = (np.float64(v) for v in meta["reward_rms"])
    for name, rng in run.rngs.items():
        rng.bit_generator.state = meta["rng"][name]
    run.method.load_state_dict(meta["method"])
    run.steps, run.iteration, run.episodes = meta["env_steps"], meta["iteration"], meta["episodes"]
    run.wall0 = float(meta["wall_s"])
    run.rows = [dict(r) for r in meta["rows"]]


def _state(run: _Run) -> dict[str, Any]:
    """The whole training state at an iteration boundary (:mod:`robench.ppo.checkpoint`)."""
    rms = run.reward_scale.rms
    obs = run.policy.obs_rms
    opt_arrays, opt_meta = run.optimizer.state()
    return {
        "meta": {
            "iteration": run.iteration,
            "env_steps": run.steps,
            "episodes": run.episodes,
            "wall_s": time.perf_counter() - run.t0,
            **opt_meta,
            "obs_count": None if obs is None else obs.count,
            "reward_rms": [float(rms.mean), float(rms.var), float(rms.count)],
            "rng": {name: rng.bit_generator.state for name, rng in run.rngs.items()},
            "method": run.method.state_dict(),
            "rows": run.rows,
        },
        "arrays": {
            "flat": run.policy.net.flat.copy(),
            **opt_arrays,
            "obs_mean": None if obs is None else obs.mean.copy(),
            "obs_var": None if obs is None else obs.var.copy(),
        },
    }


def _iterate(run: _Run, task, stepper, config: PPOConfig, rule: AdvantageRule, k: float) -> dict:
    """One iteration, plan → roll out → weigh → update, and its curve row (also appended to
    ``run.rows``); the counters move on."""
    method, policy, rngs = run.method, run.policy, run.rngs
    batch = collect(
        stepper,
        policy,
        lambda: method.plan(rngs["plan"], run.iteration),
        task.max_episode_steps,
        rng=rngs["noise"],
        reset_seeds=rngs["env"],
        min_steps=config.steps_per_iteration,
    )
    run.reward_scale.update(batch)
    scale = run.reward_scale.scale
    seen = [dataclasses.replace(e, scaled_ret=e.ret / scale) for e in batch.episodes]
    episode_weights = method.weigh(seen, run.iteration)
    weights = sample_weights(batch, episode_weights)
    groups = method.groups(seen) if rule.uses_groups else None
    rewards = batch.rewards
    if config.normalize_reward:  # what the critic and the advantages see; returns stay raw
        rewards = scaled_rewards(rewards, scale, config.reward_clip)
    adv, ret = gae(batch, config.gamma, config.gae_lambda, rewards=rewards)
    lr_factor = 1.0 - method.progress if config.lr_schedule == "linear" else 1.0
    stats = update(
        policy.net,
        run.optimizer,
        batch,
        adv,
        ret,
        weights,
        config,
        rngs["minibatch"],
        rewards=rewards,
        lr_factor=lr_factor,
        rule=rule,
        groups=None if groups is None else np.asarray(groups)[batch.episode_id],
    )
    if policy.obs_rms is not None:
        policy.obs_rms.update(batch.raw_obs)
    run.steps += batch.n_samples
    run.episodes += len(batch.episodes)
    returns = batch.returns
    row = {
        "iteration": run.iteration,
        "env_steps": run.steps,
        "episodes": len(batch.episodes),
        "mean_return": float(returns.mean()),
        "e_k": metrics.uor(returns, k),
        "worst10": metrics.worst_fraction(returns, 0.1),
        "e1": metrics.uor(returns, 1.0),
        **metrics.weight_diagnostics(episode_weights),
        "progress": method.progress,
        "wall_s": time.perf_counter() - run.t0,
        "policy_loss": stats.policy_loss,
        "value_loss": stats.value_loss,
        "entropy": stats.entropy,
        "approx_kl": stats.approx_kl,
    }
    run.rows.append(row)
    run.iteration += 1
    return row
