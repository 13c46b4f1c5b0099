"""The training loop every method shares: plan → roll out → weigh → weighted PPO update."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from robench import metrics
from robench.ppo.config import PPOConfig
from robench.ppo.gae import gae
from robench.ppo.policy import Policy
from robench.ppo.rollout import collect
from robench.ppo.update import make_optimizer, sample_weights, update

__all__ = ["TrainResult", "train"]

CURVE_COLUMNS = [
    "iteration",
    "env_steps",
    "episodes",
    "mean_return",
    "e_k",
    "worst10",
    "kept_fraction",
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
    budget_env_steps: int,
    seed: int,
    *,
    report_k: float = 1.0,
    callback: Callable[[dict[str, Any]], None] | None = None,
) -> TrainResult:
    """Train ``method`` on ``task`` until ``budget_env_steps`` env steps have been *sampled*.

    Steps of dropped episodes count too, so a selection method gets no hidden extra
    simulation; the last iteration may overshoot the budget (iterations are whole).

    Args:
        task: A :class:`~robench.task.Task` with ``make_unwrapped``.
        method: A :class:`~robench.method.Method` (``setup`` is called here).
        config: PPO settings.
        budget_env_steps: Env steps to sample in total.
        seed: Seeds the initial weights, the plan, the action noise, the env resets and the
            minibatches (independent streams of one ``SeedSequence``).
        report_k: k of the curve's E_k column when the method has none.
        callback: Called after each iteration with its curve row (progress bars).

    Returns:
        The :class:`TrainResult`.
    """
    if budget_env_steps <= 0:
        raise ValueError(f"budget_env_steps must be > 0, got {budget_env_steps}")
    init_rng, plan_rng, noise_rng, env_rng, mb_rng, setup_rng = (
        np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(6)
    )
    envs = [task.make_unwrapped() for _ in range(config.num_envs)]
    space = envs[0].observation_space
    act = envs[0].action_space
    policy = Policy.create(space.shape[0], act.shape[0], act.low, act.high, config, init_rng)
    optimizer = make_optimizer(policy.net, config)
    method.setup(task, setup_rng)
    k = method.k if method.k is not None else report_k

    rows: list[dict[str, Any]] = []
    steps, iteration, t0 = 0, 0, time.perf_counter()
    while steps < budget_env_steps:
        batch = collect(
            envs,
            policy,
            lambda: method.plan(plan_rng, iteration),  # noqa: B023 - called within this loop
            task.max_episode_steps,
            rng=noise_rng,
            reset_seeds=env_rng,
            min_steps=config.steps_per_iteration,
        )
        weights = sample_weights(batch, method.weigh(batch.episodes, iteration))
        adv, ret = gae(batch, config.gamma, config.gae_lambda)
        stats = update(policy.net, optimizer, batch, adv, ret, weights, config, mb_rng)
        if policy.obs_rms is not None:
            policy.obs_rms.update(batch.raw_obs)
        steps += batch.n_samples
        returns = batch.returns
        row = {
            "iteration": iteration,
            "env_steps": steps,
            "episodes": len(batch.episodes),
            "mean_return": float(returns.mean()),
            "e_k": metrics.uor(returns, k),
            "worst10": metrics.worst_fraction(returns, 0.1),
            "kept_fraction": float((weights > 0).mean()),
            "wall_s": time.perf_counter() - t0,
            "policy_loss": stats.policy_loss,
            "value_loss": stats.value_loss,
            "entropy": stats.entropy,
            "approx_kl": stats.approx_kl,
        }
        rows.append(row)
        if callback is not None:
            callback({**row, "budget_env_steps": budget_env_steps, "k": k})
        iteration += 1
    for env in envs:
        env.close()
    return TrainResult(policy, pd.DataFrame(rows, columns=CURVE_COLUMNS), steps)
