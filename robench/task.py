"""The Task base: a family of environments indexed by physical parameters.

A task declares its parameter ``space`` (the paper's range 𝒫), the ``uniform`` distribution over
it (what DR-U, EPOpt and MRPO train on, paper Table 4) and ``dist``, the environment
distribution D (paper Table 1) that the test set is drawn from and that DR-G, DB-UOR and DF-UOR
train on. ``make_env(params)`` builds a Gymnasium env; the parameters of an episode are set at
``reset(options={"params": {...}})`` and reported in ``info["params"]``.

A task also names its **test sets** (:meth:`Task.test_sets`), the distributions a suite's
``evaluation.test_sets`` picks from: ``in-range`` is D itself (the paper's test set) and
``out-of-range`` is uniform on two bands just outside each parameter's range
(:meth:`robench.params.UniformBands.outside`). A task may add its own.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from robench._typing import short
from robench.params import Box, Distribution, DriftingStream, UniformBands
from robench.registry import UnknownNameError, did_you_mean

if TYPE_CHECKING:
    import gymnasium

    from robench.stepping import Stepper

__all__ = ["IN_RANGE", "OUT_OF_RANGE", "REQUIRED_HOOKS", "LearningNote", "Task"]

IN_RANGE = "in-range"
"""The paper's test set: drawn from the task's D (``task.dist``)."""
OUT_OF_RANGE = "out-of-range"
"""Each parameter uniform on two bands just outside its range (sunblaze's convention)."""


REQUIRED_HOOKS = ("make_unwrapped",)
"""The hooks of :class:`Task` a task must implement: the core steps ``make_unwrapped``'s envs
(the rollout, the evaluation, Gymnasium's registration and the contract kit). The others have
defaults: :meth:`Task.make_env` wraps it in the step limit, :meth:`Task.make_stepper` offers
no batched stepper, :meth:`Task.test_sets` gives ``in-range`` and ``out-of-range``."""


@dataclass(frozen=True)
class LearningNote:
    """What a committed learning check measured one task to learn at one budget, so that
    ``robench check`` can say what a suite's budget buys before a cluster is sized for it."""

    env_steps: int
    """The budget the check trained for."""
    score: str
    """What it scored, with its spread and seeds (``"505 ± 20 (3 seeds)"``)."""
    means: str
    """What that score is, in words (``"a policy that stands, then falls"``)."""
    source: str
    """The committed result file it comes from."""


class Task:
    """Base class of a parametric task. Subclasses implement :meth:`make_unwrapped`; every
    other hook the core calls is declared here with a default (:data:`REQUIRED_HOOKS`).

    Args:
        name: Registry name (``"hopper"``).
        version: Bumped whenever dynamics, ranges or reward change; part of every trial id.
        space: The parameter box 𝒫.
        uniform: Uniform distribution over ``space``.
        dist: The environment distribution D over ``space``.
        max_episode_steps: Step limit at which an episode is truncated.
        description: One line for ``robench list``.
        terminates_early: Whether an episode can end before the step limit (a fall); False
            when every episode runs to the limit, so iteration counts are exact in advance.
        label: Its name in reports and figures (``"Hopper"``); default: ``name``.
    """

    def __init__(
        self,
        name: str,
        version: int,
        space: Box,
        uniform: Distribution,
        dist: Distribution,
        max_episode_steps: int,
        description: str = "",
        terminates_early: bool = True,
        label: str | None = None,
    ) -> None:
        for d, which in ((uniform, "uniform"), (dist, "dist")):
            if d.box != space:
                raise ValueError(f"task {name!r}: {which} is not defined on the task's space")
        self.name = name
        self.label = label or name
        self.version = int(version)
        self.space = space
        self.uniform = uniform
        self.dist = dist
        self.max_episode_steps = int(max_episode_steps)
        self.description = description
        self.terminates_early = bool(terminates_early)

    @property
    def id(self) -> str:
        """Versioned id, e.g. ``"hopper-v0"``; results are keyed by it."""
        return f"{self.name}-v{self.version}"

    def check_params(self, params: Mapping[str, Any] | None) -> dict[str, float]:
        """Validate a (possibly partial) params dict and return it as floats.

        Missing names keep the env's nominal value. Values outside the box are allowed (robustness
        studies test out-of-range environments) but must be finite and positive.

        Raises:
            KeyError: an unknown parameter name (with a did-you-mean).
            ValueError: a value that is not a finite positive number.
        """
        if params is None:
            return {}
        if not isinstance(params, Mapping):
            raise TypeError(
                f"{self.name}: params must be a dict like {self.space.center()}, got {params!r}"
            )
        out: dict[str, float] = {}
        for key, value in params.items():
            if key not in self.space.names:
                raise KeyError(
                    f"{self.name} has no parameter {key!r}{did_you_mean(key, self.space.names)}"
                )
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"{self.name}: {key} must be a number, got {value!r}") from None
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{self.name}: {key} must be finite and > 0, got {value!r}")
            out[key] = v
        return out

    def test_sets(self) -> dict[str, Distribution]:
        """The task's named test distributions, in the order ``robench list`` shows them.

        The base gives ``in-range``, D itself (``task.dist``: the paper's test set, whatever a
        subclass or a plugin sets ``dist`` to), and ``out-of-range``,
        :meth:`UniformBands.outside` of the space. A subclass may add sets of its own (extend
        ``super().test_sets()``) or replace ``out-of-range``; ``in-range`` must stay D. Each
        distribution names exactly the space's parameters; its support may leave the box.
        """
        return {IN_RANGE: self.dist, OUT_OF_RANGE: UniformBands.outside(self.space)}

    def test_set(self, name: str) -> Distribution:
        """The test distribution called ``name``.

        Raises:
            UnknownNameError: the task has no such set (the message names the close ones).
        """
        sets = self.test_sets()
        if name not in sets:
            raise UnknownNameError(
                f"task {self.name!r} has no test set {short(name)}{did_you_mean(name, sets)}"
            )
        dist = sets[name]
        if dist.box.names != self.space.names:
            raise ValueError(
                f"task {self.name!r}: test set {name!r} is over {list(dist.box.names)}, not the "
                f"task's parameters {list(self.space.names)}"
            )
        return dist

    def stream(self, correlation: float) -> DriftingStream:
        """The environment's own stream of parameters: consecutive draws from D that drift
        slowly (what DF-UOR-RL observes; it never reads D itself)."""
        return DriftingStream(self.dist, correlation)

    plain_gym_id: str | None = None
    """The Gymnasium id of the unmodified env the task wraps, if any: with no params the
    task's env must be that one (the contract kit checks it). None: it wraps none."""
    plain_gym_kwargs: Mapping[str, Any] = {}
    """The keywords that env is made with (``gymnasium.make(plain_gym_id, **these)``)."""

    def make_unwrapped(
        self, params: Mapping[str, float] | None = None, **kwargs: Any
    ) -> gymnasium.Env:
        """**Required.** A new env without a time limit, what the core steps: its episodes use
        ``params`` unless ``reset(options={"params": p})`` gives others, and ``reset`` reports
        the ones in use in ``info["params"]``. An empty ``params`` is the plain env.

        Raises:
            NotImplementedError: the task does not implement it (``robench check`` refuses
                such a task before anything trains: :meth:`contract_problem`).
        """
        raise NotImplementedError(self.contract_problem() or "make_unwrapped")

    def make_env(self, params: Mapping[str, float] | None = None, **kwargs: Any) -> gymnasium.Env:
        """A new env whose episodes use ``params`` unless ``reset`` is given others, truncated
        at :attr:`max_episode_steps`. Default: :meth:`make_unwrapped` in a ``TimeLimit``."""
        from gymnasium.wrappers import TimeLimit

        return TimeLimit(self.make_unwrapped(params, **kwargs), self.max_episode_steps)

    def make_stepper(self, n: int) -> Stepper | None:
        """``n`` envs stepped as one batch (:class:`robench.stepping.Stepper`), equal to
        stepping :meth:`make_unwrapped`'s envs one by one; None: the core steps those envs
        through Gymnasium's ``step`` (:class:`robench.stepping.GymStepper`). Default: None."""
        return None

    def contract_problem(self) -> str | None:
        """Why the core cannot run this task, as one line naming the hook it lacks; None when
        every hook of :data:`REQUIRED_HOOKS` is implemented."""
        for hook in REQUIRED_HOOKS:
            if getattr(type(self), hook) is getattr(Task, hook):
                return (
                    f"task {self.name!r} ({type(self).__module__}.{type(self).__name__}) does "
                    f"not implement {hook}(params) -> gymnasium.Env, which the core steps; "
                    "see docs/plugins.md"
                )
        return None

    def learning_notes(self) -> tuple[LearningNote, ...]:
        """What committed learning checks measured this task (this version) to learn, one
        note per budget (``robench check`` shows the one nearest a suite's). Default: none."""
        return ()

    def older_versions(self) -> tuple[Task, ...]:
        """Earlier versions of this task that robench still builds, so that a stored trial of
        one (``ant-v0``) is evaluated on what it trained on. Default: none."""
        return ()

    def at_version(self, version: int) -> Task:
        """This task at ``version``: itself, or one of :meth:`older_versions`.

        Raises:
            UnknownNameError: no such version here; the message names those there are.
        """
        for task in (self, *self.older_versions()):
            if task.version == int(version):
                return task
        have = ", ".join(t.id for t in (self, *self.older_versions()))
        raise UnknownNameError(
            f"task {self.name!r} has no version {version} here (it has {have}); a newer "
            "robench may be needed to read it"
        )

    def __repr__(self) -> str:
        return f"<Task {self.id}: {', '.join(self.space.names)}>"
