"""Hyperparameters of the shared PPO core."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any, Literal, get_args

__all__ = ["ADVANTAGE_NORMS", "ADVANTAGE_RULES", "AdvantageNorm", "AdvantageRule", "PPOConfig"]

AdvantageNorm = Literal["none", "batch", "weighted", "group", "minibatch"]
"""How advantages are standardised (:attr:`PPOConfig.advantage_norm`, ``Method.advantage_norm``):
the one place its values are written."""

ADVANTAGE_NORMS: tuple[str, ...] = get_args(AdvantageNorm)
"""Every value of :attr:`PPOConfig.advantage_norm` but None (the method's own rule)."""

ADVANTAGE_RULES: tuple[str, ...] = tuple(
    n for n in ADVANTAGE_NORMS if n not in ("none", "minibatch")
)
"""The rules that standardise the iteration's kept samples as a whole
(:func:`robench.ppo.update.prepare`): ``batch``, ``weighted`` and ``group``."""


@dataclass(frozen=True)
class AdvantageRule:
    """How one run standardises its advantages, decided once before its first iteration:
    the suite's ``ppo.advantage_norm``, else the method's own rule (:meth:`of`)."""

    norm: AdvantageNorm
    """The rule's name."""

    def __post_init__(self) -> None:
        if self.norm not in ADVANTAGE_NORMS:
            raise ValueError(f"advantage rule must be one of {', '.join(ADVANTAGE_NORMS)}")

    @classmethod
    def of(cls, config: PPOConfig, method_rule: str) -> AdvantageRule:
        """The rule of a run: ``config.advantage_norm`` where set, else ``method_rule``."""
        return cls(config.advantage_norm or method_rule)

    @property
    def per_minibatch(self) -> bool:
        """Each minibatch's advantages standardised apart (SB3, CleanRL)."""
        return self.norm == "minibatch"

    @property
    def whole_batch(self) -> str | None:
        """The rule that standardises the kept samples as a whole (:data:`ADVANTAGE_RULES`),
        or None when the advantages are not standardised as a whole (``none``, ``minibatch``)."""
        return self.norm if self.norm in ADVANTAGE_RULES else None

    @property
    def uses_groups(self) -> bool:
        """Whether the method's episode groups are needed (``group``)."""
        return self.norm == "group"


@dataclass
class PPOConfig:
    """Settings of the PPO core shared by every method (defaults follow SB3's MuJoCo PPO).

    The paper tunes the actor and critic learning rates apart (appendix Tables 5–6), so they
    are separate fields; both networks are trained by one Adam with two parameter groups.
    """

    hidden_sizes: tuple[int, ...] = (64, 64)
    """Widths of the hidden layers of both the actor and the critic MLP."""
    activation: Literal["tanh", "relu"] = "tanh"
    """Hidden-layer nonlinearity."""
    network_dtype: Literal["float32", "float64"] = "float32"
    """Precision of the networks' forward and backward passes. The weights, Adam's moments
    and the gradient clip stay float64 either way; float32 passes are ~2× faster here (float64
    ``tanh`` is not vectorised) and learn the same (``benchmarks/learning.py``)."""
    log_std_init: float = 0.0
    """Initial log standard deviation of the state-independent Gaussian policy."""
    actor_lr: float = 3e-4
    """Adam learning rate of the actor (policy mean and log-std)."""
    critic_lr: float = 3e-4
    """Adam learning rate of the critic (value network)."""
    gamma: float = 0.99
    """Discount factor."""
    gae_lambda: float = 0.95
    """GAE λ: bias–variance trade-off of the advantage estimate."""
    clip_range: float = 0.2
    """PPO ratio clip ε."""
    clip_range_vf: float | None = None
    """Value clipping, SB3's rule: V_clip = V_old + clip(V − V_old, ±clip_range_vf) and the
    value loss (R − V_clip)² (in the units the critic sees: scaled returns when
    ``normalize_reward``); None disables it."""
    ent_coef: float = 0.0
    """Entropy bonus coefficient."""
    vf_coef: float = 0.5
    """Weight of the value loss in the joint loss."""
    max_grad_norm: float = 0.5
    """Gradient-norm clip (see ``grad_clip``)."""
    grad_clip: Literal["global", "per_network"] = "global"
    """``global``: one norm over actor and critic together (SB3, CleanRL); ``per_network``:
    the actor's and the critic's gradients clipped apart, each to ``max_grad_norm`` (the UOR
    authors' code, which trains them with separate optimisers)."""
    lr_schedule: Literal["constant", "linear"] = "constant"
    """``linear``: both learning rates decay linearly to 0 over the budget (rl-zoo's MuJoCo
    setting); ``constant``: fixed."""
    optimizer: str = "adam"
    """The optimiser of both networks, a name of :data:`robench.ppo.optim.OPTIMIZERS`: ``adam``
    (as SB3's PPO) or ``sgd`` (momentum 0.9). Left out of the trial id while it is ``adam``,
    so every id from before it existed stays the same."""
    normalize_reward: bool = True
    """Divide rewards by the running std of the discounted return before the critic and the
    advantages see them (SB3 ``VecNormalize(norm_reward=True)``, Gymnasium
    ``NormalizeReward``). Episode returns that methods rank, curves and every reported number
    stay raw."""
    reward_clip: float = 10.0
    """Normalised rewards are clipped to ±reward_clip (SB3's default)."""
    recompute_advantages: bool = False
    """Recompute values and GAE advantages with the current critic before every epoch
    (Tianshou's ``recompute_advantage``) instead of once per iteration."""
    n_epochs: int = 10
    """Passes over the kept samples per iteration."""
    minibatch_size: int = 64
    """Samples per gradient step; 0 means the full batch (the paper's baselines)."""
    n_minibatches: int = 0
    """If > 0, split the kept samples into this many minibatches instead (paper Table 6:
    128 for Humanoid, 256 for Walker 2d); overrides ``minibatch_size``."""
    advantage_norm: AdvantageNorm | None = None
    """How advantages are standardised before the episode weights multiply them: ``none``,
    not at all; ``batch``, over the iteration's kept samples, unweighted; ``weighted``,
    centred and scaled by the weights' mean and std, so the weighted advantages have weighted
    mean 0; ``group``, within each group of episodes the method names (DB-UOR's blocks,
    DF-UOR's clusters, as the authors' code does; a method without groups: ``batch``);
    ``minibatch``, each minibatch apart, unweighted (SB3, CleanRL). None: the method's own
    rule (``Method.advantage_norm``). With equal or 0/1 weights ``batch``, ``weighted`` and
    ``group`` give the same numbers. The one knob replaces ``normalize_advantage`` and
    ``advantage_scope``; :meth:`from_dict` still reads them, and :meth:`to_dict`
    writes them, so every trial id stays the same."""
    target_kl: float | None = None
    """Stop the epochs of an iteration early once the approximate KL exceeds this."""
    normalize_obs: bool = True
    """Running mean/std observation normalisation, saved with the policy."""
    obs_clip: float = 10.0
    """Normalised observations are clipped to ±obs_clip."""
    num_envs: int = 8
    """Environments stepped side by side in one process (batched policy inference)."""
    stepping: Literal["batched", "gym"] = "batched"
    """How the envs are stepped: ``batched``, the task's batched stepper where it has one
    (observations, rewards and terminations equal to Gymnasium's ``step``, tested per task);
    ``gym``, each env through its Gymnasium ``step`` (the reference)."""
    steps_per_iteration: int = 2048
    """Minimum env steps sampled per iteration: the method's plan is repeated until reached
    (complete episodes only, so an iteration may exceed it). 0: one plan per iteration."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Free-form notes saved with the config (ignored by the core)."""

    def __post_init__(self) -> None:
        self.hidden_sizes = tuple(int(h) for h in self.hidden_sizes)
        checks = [
            (self.actor_lr > 0 and self.critic_lr > 0, "actor_lr", "learning rates must be > 0"),
            (0 < self.gamma <= 1, "gamma", "gamma must be in (0, 1]"),
            (0 <= self.gae_lambda <= 1, "gae_lambda", "gae_lambda must be in [0, 1]"),
            (self.clip_range > 0, "clip_range", "clip_range must be > 0"),
            (self.n_epochs >= 1, "n_epochs", "n_epochs must be >= 1"),
            (
                self.minibatch_size >= 0,
                "minibatch_size",
                "minibatch_size must be >= 0 (0 = full batch)",
            ),
            (self.n_minibatches >= 0, "n_minibatches", "n_minibatches must be >= 0"),
            (self.num_envs >= 1, "num_envs", "num_envs must be >= 1"),
            (
                self.steps_per_iteration >= 0,
                "steps_per_iteration",
                "steps_per_iteration must be >= 0",
            ),
            (
                all(h > 0 for h in self.hidden_sizes),
                "hidden_sizes",
                "hidden_sizes must be positive",
            ),
            (self.max_grad_norm > 0, "max_grad_norm", "max_grad_norm must be > 0"),
            (self.reward_clip > 0, "reward_clip", "reward_clip must be > 0"),
        ]
        from robench._typing import choice_words, choices, field_hints
        from robench.ppo.optim import OPTIMIZERS

        hints = field_hints(PPOConfig)
        for f in fields(self):  # a field of a few named values: its Literal annotation
            allowed = choices(hints[f.name])
            optional = type(None) in getattr(hints[f.name], "__args__", ())
            value = getattr(self, f.name)
            if allowed is not None and not (value in allowed or (optional and value is None)):
                words = choice_words(allowed, optional)
                checks.append((False, f.name, f"{f.name} must be {words}"))
        if self.optimizer not in OPTIMIZERS:
            checks.append(
                (False, "optimizer", f"optimizer must be {choice_words(tuple(OPTIMIZERS))}")
            )
        for ok, name, message in checks:
            if not ok:
                from robench._typing import FieldError

                # a message that opens with its field's name reads the same without it
                raise FieldError(name, message.removeprefix(f"{name} "), f"PPOConfig: {message}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of every field, one key per knob; :meth:`from_dict` turns it back.
        (A trial id hashes another form, :func:`robench.spec.ppo_id_fields`, which keeps the
        keys ids have always hashed.)"""
        d = asdict(self)
        d["hidden_sizes"] = list(self.hidden_sizes)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PPOConfig:
        """Inverse of :meth:`to_dict`; unknown keys are an error that names the valid ones.
        A stored record's PPO settings are read through :func:`robench.record.migrate_ppo`."""
        names = {f.name for f in fields(cls)}
        unknown = set(d) - names
        if unknown:
            key = sorted(unknown)[0]
            raise ValueError(f"ppo: unknown setting {key!r}{unknown_setting_hint(key, names)}")
        from robench._typing import coerce_fields

        return cls(**coerce_fields(cls, dict(d)))


REPLACED_KEYS = {
    "normalize_advantage": "advantage_norm: none (for false)",
    "advantage_scope": "advantage_norm: minibatch (for minibatch)",
}
"""Keys an older robench wrote that one knob replaced, and what to write instead."""


def unknown_setting_hint(key: str, names) -> str:
    """What follows "unknown setting 'key'": the replacement of a replaced key, else the
    closest valid names."""
    if key in REPLACED_KEYS:
        return f"; advantage_norm replaced it: write {REPLACED_KEYS[key]}"
    from robench.registry import did_you_mean

    return did_you_mean(key, names)
