"""The weighted PPO update: clipped surrogate with each sample's advantage multiplied by its
episode's weight, and a critic fitted on the kept samples."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from robench.ppo.config import ADVANTAGE_RULES, AdvantageRule, PPOConfig
from robench.ppo.network import ActorCritic

if TYPE_CHECKING:
    from robench.ppo.optim import Optimizer

__all__ = [
    "UpdateStats",
    "clip_gradient",
    "make_optimizer",
    "prepare",
    "sample_weights",
    "update",
]


@dataclass
class UpdateStats:
    """Averages over the gradient steps of one update."""

    policy_loss: float
    value_loss: float
    entropy: float
    approx_kl: float
    clip_fraction: float
    gradient_steps: int


def make_optimizer(net: ActorCritic, config: PPOConfig) -> Optimizer:
    """``config.optimizer`` (Adam by default) over all parameters, with the actor's and the
    critic's learning rates."""
    from robench.ppo import optim

    lr = np.where(net.is_actor(), config.actor_lr, config.critic_lr)
    return optim.make(config.optimizer, net.flat, lr)


def sample_weights(batch, episode_weights: np.ndarray) -> np.ndarray:
    """Broadcast per-episode weights to samples. ``episode_weights``: ``(E,)`` → ``(T,)``."""
    w = np.asarray(episode_weights, dtype=np.float64)
    if w.shape != (len(batch.episodes),):
        raise ValueError(
            f"weigh() returned {w.shape[0] if w.ndim else 'a scalar'} weights for "
            f"{len(batch.episodes)} episodes"
        )
    if not np.isfinite(w).all() or (w < 0).any():
        raise ValueError("episode weights must be finite and >= 0")
    if not (w > 0).any():
        raise ValueError("every episode has weight 0: nothing to learn from")
    return w[batch.episode_id]


def _standardise(adv: np.ndarray) -> np.ndarray:
    return (adv - adv.mean()) / (adv.std() + 1e-8)


def prepare(
    advantages: np.ndarray,
    weights: np.ndarray,
    normalize: bool,
    rule: str = "batch",
    groups: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the kept samples and their weighted advantages.

    With ``normalize``, the advantages of the kept samples are standardised by ``rule``, then
    multiplied by the sample weights rescaled to mean 1 over the kept samples:

    - ``batch``: over all kept samples, unweighted (SB3's rule for a batch of equal weights);
    - ``weighted``: centred and scaled by the weighted mean μ_w = Σ w a / Σ w and std
      σ_w = (Σ w (a − μ_w)² / Σ w)^½, so that Σ w (a − μ_w) = 0: the weighted update never
      pushes probability away from every sampled action at once;
    - ``group``: within each group of ``groups`` (one label per sample), so each block or
      cluster has mean 0 on its own, as in the UOR authors' code.

    With equal weights among the kept samples (DR, and EPOpt's and MRPO's 0/1 weights),
    ``weighted`` takes the ``batch`` arithmetic itself, and ``group`` does without groups, so
    their numbers are the same to the bit.

    Args:
        advantages: ``(T,)`` advantages.
        weights: ``(T,)`` sample weights (0 drops a sample).
        normalize: Standardise at all.
        rule: ``batch``, ``weighted`` or ``group``.
        groups: ``(T,)`` integer group of each sample (``group`` only; None: one group).

    Returns:
        ``(kept, weighted_advantages)``: ``(K,)`` indices and ``(K,)`` values.
    """
    kept = np.flatnonzero(weights > 0)
    adv = advantages[kept]
    w = weights[kept]
    if normalize and kept.size > 1:
        if rule == "weighted" and w.min() != w.max():
            mean = np.dot(w, adv) / w.sum()
            centred = adv - mean
            adv = centred / (np.sqrt(np.dot(w, centred * centred) / w.sum()) + 1e-8)
        elif rule == "group" and groups is not None:
            labels = groups[kept]
            out = np.empty_like(adv)
            for g in np.unique(labels):
                members = labels == g
                out[members] = _standardise(adv[members]) if members.sum() > 1 else 0.0
            adv = out
        elif rule in ADVANTAGE_RULES:
            adv = _standardise(adv)
        else:
            names = f"{', '.join(ADVANTAGE_RULES[:-1])} or {ADVANTAGE_RULES[-1]}"
            raise ValueError(f"advantage rule must be {names}, got {rule!r}")
    return kept, adv * (w / w.mean())


def clip_gradient(grad: np.ndarray, max_norm: float, actor_mask: np.ndarray | None) -> None:
    """Scale ``grad`` ``(P,)`` in place to a norm of at most ``max_norm`` (SB3's rule, with
    its 1e-6): over all entries, or, with ``actor_mask``, over the actor's and the critic's
    entries apart."""
    parts = [slice(None)] if actor_mask is None else [actor_mask, ~actor_mask]
    for part in parts:
        g = grad[part]
        norm = float(np.sqrt(np.dot(g, g)))
        if norm > max_norm:
            grad[part] = g * (max_norm / (norm + 1e-6))


def update(
    net: ActorCritic,
    optimizer: Optimizer,
    batch,
    advantages: np.ndarray,
    returns: np.ndarray,
    weights: np.ndarray,
    config: PPOConfig,
    rng: np.random.Generator,
    *,
    rewards: np.ndarray | None = None,
    lr_factor: float = 1.0,
    rule: AdvantageRule,
    groups: np.ndarray | None = None,
) -> UpdateStats:
    """Several epochs of minibatch PPO on the samples of weight > 0.

    Args:
        net: The actor-critic, updated in place.
        optimizer: Its optimiser (see :func:`make_optimizer`).
        batch: The iteration's :class:`~robench.ppo.rollout.Batch`.
        advantages: ``(T,)`` GAE advantages.
        returns: ``(T,)`` value targets.
        weights: ``(T,)`` per-sample weights (the episode's weight); 0 drops a sample from both
            the actor and the critic loss.
        config: PPO settings.
        rng: Source of the minibatch permutations.
        rewards: ``(T,)`` the rewards the advantages were computed from (scaled or raw),
            needed when ``config.recompute_advantages``.
        lr_factor: Multiplies both learning rates for this update (the schedule).
        rule: How advantages are standardised, decided once by the trainer
            (:meth:`AdvantageRule.of`; :func:`prepare` for the whole-batch rules).
        groups: ``(T,)`` group of each sample, for the ``group`` rule.
    """
    from robench.ppo.gae import gae

    optimizer.lr_factor = lr_factor
    actor_mask = net.is_actor() if config.grad_clip == "per_network" else None
    per_minibatch = rule.per_minibatch
    whole = rule.whole_batch
    kept, adv = prepare(advantages, weights, whole is not None, whole or "batch", groups)
    if per_minibatch:  # standardise each minibatch's raw advantages, then weigh them
        w = weights[kept]
        w_factor = w / w.mean()
        raw_adv = advantages[kept]
    dt = net.dtype  # cast once here rather than in every minibatch
    obs, actions = batch.obs[kept].astype(dt), batch.actions[kept].astype(dt)
    old_logp, old_values = batch.logp[kept].astype(dt), batch.values[kept].astype(dt)
    ret = returns[kept].astype(dt)
    adv = adv.astype(dt)
    n = kept.size
    if config.n_minibatches > 0:
        size = max(1, -(-n // config.n_minibatches))  # ceil: exactly n_minibatches (or fewer)
    else:
        size = n if config.minibatch_size == 0 else min(config.minibatch_size, n)
    grad = np.zeros_like(net.flat)
    sums = np.zeros(5)
    steps = 0
    for epoch in range(config.n_epochs):
        if config.recompute_advantages and epoch > 0:
            # Tianshou: the advantages of every epoch from the critic as it is now; the ratio
            # and the value clip still refer to the rollout's policy and values
            truncated = np.array([not e.terminated for e in batch.episodes])
            last = np.zeros(len(batch.episodes))
            if truncated.any():
                last[truncated] = net.value(batch.last_obs[truncated])
            full_adv, full_ret = gae(
                batch,
                config.gamma,
                config.gae_lambda,
                rewards=rewards,
                values=net.value(batch.obs),
                last_values=last,
            )
            _, adv = prepare(full_adv, weights, whole is not None, whole or "batch", groups)
            adv = adv.astype(dt)
            if per_minibatch:
                raw_adv = full_adv[kept]
            ret = full_ret[kept].astype(dt)
        perm = rng.permutation(n)
        # the epoch's samples in its order, gathered once: each minibatch is then a slice
        # (the same values as gathering per minibatch, in a sixth of the calls)
        e_obs, e_act, e_logp = obs[perm], actions[perm], old_logp[perm]
        e_val, e_ret = old_values[perm], ret[perm]
        if per_minibatch:
            e_raw, e_w = raw_adv[perm], w_factor[perm]
        else:
            e_adv = adv[perm]
        epoch_kl = 0.0
        epoch_steps = 0
        for lo in range(0, n, size):
            mb = slice(lo, lo + size)
            if per_minibatch:
                a = e_raw[mb]
                if a.size > 1:
                    a = (a - a.mean()) / (a.std() + 1e-8)
                mb_adv = a * e_w[mb]
            else:
                mb_adv = e_adv[mb]
            terms = net.ppo_loss_and_grad(
                e_obs[mb],
                e_act[mb],
                e_logp[mb],
                e_val[mb],
                mb_adv,
                e_ret[mb],
                config.clip_range,
                config.clip_range_vf,
                config.ent_coef,
                config.vf_coef,
                grad,
            )
            clip_gradient(grad, config.max_grad_norm, actor_mask)
            optimizer.step(grad)
            sums += (
                terms.policy_loss,
                terms.value_loss,
                terms.entropy,
                terms.approx_kl,
                terms.clip_fraction,
            )
            epoch_kl += terms.approx_kl
            epoch_steps += 1
            steps += 1
        if config.target_kl is not None and epoch_kl / epoch_steps > 1.5 * config.target_kl:
            break
    avg = sums / max(steps, 1)
    return UpdateStats(*map(float, avg), gradient_steps=steps)
