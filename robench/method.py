"""The Method base: a parameter plan and a weighting rule on the shared PPO core.

A method decides *which environments* each iteration runs (:meth:`Method.plan`) and *how much
each collected episode counts* in the update (:meth:`Method.weigh`); the PPO loop itself lives
once, in :mod:`robench.ppo`. A new method is a subclass with a typed ``Config`` dataclass and
one or both hooks, registered under a name by an entry point (group ``robench.methods``) or the
``robench.registry.methods.register`` decorator.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np

from robench._typing import FieldError
from robench.episode import Episode  # what the rollout makes and a method weighs
from robench.registry import did_you_mean

if TYPE_CHECKING:
    from robench.params import Distribution
    from robench.ppo.config import AdvantageNorm
    from robench.task import Task

__all__ = ["Episode", "FieldError", "Method", "MethodConfig", "SampledConfig", "make_method"]


@dataclass
class MethodConfig:
    """Settings of a method; subclasses add their own fields, each with a docstring."""

    def validate(self) -> None:
        """Raise :class:`FieldError` ``(field, "must be …, got …")`` for an invalid setting."""

    def __post_init__(self) -> None:
        self.validate()


@dataclass
class SampledConfig(MethodConfig):
    """Settings of a method whose plan draws i.i.d. environments (the default plan)."""

    episodes_per_round: int = 8
    """Environments drawn per plan; the core repeats the plan until ``ppo.steps_per_iteration``."""

    def validate(self) -> None:
        if self.episodes_per_round < 1:
            raise ValueError(f"episodes_per_round: must be >= 1, got {self.episodes_per_round}")


class Method:
    """Base class of every training method.

    Class attributes:
        Config: The method's config dataclass.
        trains_on: ``"uniform"`` (the task's uniform distribution, Table 4) or ``"dist"`` (the
            environment distribution D, Table 1): what the default :meth:`plan` samples.
        uses_k: Whether the method optimises a preference degree k (``config.k``).
        label: Its display name in reports (None: the registered name).
        version: The method's declared version (:mod:`robench.versions`): bumped when its plan,
            its weighting rule or a default of its Config changes the numbers a fixed spec
            produces, never for a refactor. A version other than 0 enters the trial id.
    """

    Config: ClassVar[type[MethodConfig]] = MethodConfig
    trains_on: ClassVar[Literal["uniform", "dist"]] = "dist"
    uses_k: ClassVar[bool] = False
    version: ClassVar[int] = 0
    advantage_norm: ClassVar[AdvantageNorm] = "batch"
    """How the core standardises this method's advantages unless the suite's
    ``ppo.advantage_norm`` says otherwise (:func:`robench.ppo.update.prepare`)."""
    label: ClassVar[str | None] = None
    """The method's name in reports and figures (``DB-UOR``); None: its registered name."""

    progress: float = 0.0
    """Fraction of the training budget spent before the current iteration, in [0, 1]; the
    core sets it before each iteration. Schedules (a warm-up, a growing κ) read it instead of
    counting iterations, so that they mean the same in every suite and under every budget."""

    def __init__(self, config: MethodConfig | Mapping[str, Any] | None = None) -> None:
        if config is None:
            config = self.Config()
        elif isinstance(config, Mapping):
            config = self.make_config(config)
        elif not isinstance(config, self.Config):
            raise TypeError(f"{type(self).__name__} needs a {self.Config.__name__}")
        self.config = config
        self.task: Task | None = None

    @classmethod
    def make_config(cls, values: Mapping[str, Any]) -> MethodConfig:
        """Build the config from a dict; unknown keys get a did-you-mean error."""
        names = [f.name for f in dataclasses.fields(cls.Config)]
        for key in values:
            if key not in names:
                hint = did_you_mean(key, names)
                raise FieldError(
                    key, f"unknown setting{hint}", f"{cls.__name__} has no setting {key!r}{hint}"
                )
        from robench._typing import coerce_fields

        return cls.Config(**coerce_fields(cls.Config, dict(values)))

    @property
    def k(self) -> float | None:
        """The preference degree the method optimises, or None for a baseline."""
        return float(self.config.k) if self.uses_k else None

    @classmethod
    def search_space(cls, trial, task: Task) -> dict[str, Any]:
        """The method's own settings to tune (``trial`` is an ``optuna.Trial``; the shared PPO
        knobs are searched by :func:`robench.study.tune.ppo_search_space`). Default: none."""
        return {}

    @property
    def episodes_per_plan(self) -> int:
        """Episodes one :meth:`plan` call returns (what ``robench check`` compares across the
        methods of a suite). Default: ``config.episodes_per_round``."""
        return int(self.config.episodes_per_round)

    def state_dict(self) -> dict[str, Any]:
        """What the method keeps across iterations, as JSON-ready data, for checkpoints.
        Default: nothing (state derived from the config, the task or :attr:`progress`, such
        as DB-UOR's blocks, EPOpt's warm-up or MRPO's κ, needs no saving)."""
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state_dict` returned (after :meth:`setup`). Default: nothing."""

    def check_task(self, task: Task) -> None:
        """Raise ``ValueError("field: …")`` if the settings cannot work on ``task`` (called by
        suite validation, before anything runs). Default: every task is fine."""

    def explain(self, iterations: float | None) -> list[str]:
        """Plain-language notes on what the method will do in a run of about ``iterations``
        iterations (``None``: unknown), for ``robench check``. Default: none."""
        return []

    # --- hooks -----------------------------------------------------------------------------
    def setup(self, task: Task, rng: np.random.Generator) -> None:
        """Called once before training; keep what the method needs from the task."""
        self.task = task

    @property
    def training_distribution(self) -> Distribution:
        """The distribution the default plan samples (per :attr:`trains_on`)."""
        assert self.task is not None, "setup() was not called"
        return self.task.uniform if self.trains_on == "uniform" else self.task.dist

    def plan(self, rng: np.random.Generator, iteration: int) -> list[dict[str, float]]:
        """Parameters of this round's episodes. Default: ``episodes_per_round`` i.i.d. draws
        from :attr:`training_distribution` (methods using it take a :class:`SampledConfig`)."""
        assert self.task is not None, "setup() was not called"
        n = int(self.config.episodes_per_round)
        return self.task.space.to_dicts(self.training_distribution.sample(rng, n))

    def weigh(self, episodes: Sequence[Episode], iteration: int) -> np.ndarray:
        """One weight ≥ 0 per episode, in plan order (0 drops the episode). Default: all 1."""
        return np.ones(len(episodes))

    def groups(self, episodes: Sequence[Episode]) -> np.ndarray | None:
        """The group of each episode ``(E,)`` (integers), within which the ``group`` advantage
        rule standardises: a block, a cluster. Default: None (no groups; ``group`` then acts
        as ``batch``)."""
        return None


def make_method(name: str, config: Mapping[str, Any] | MethodConfig | None = None) -> Method:
    """Instantiate the registered method ``name`` with ``config`` (a dict or its Config)."""
    from robench.registry import methods

    cls = methods.get(name)
    if not (isinstance(cls, type) and issubclass(cls, Method)):
        raise TypeError(f"method plugin {name!r} is not a robench.Method subclass")
    return cls(config)
