"""A trial's spec, and the trial it resolves to once.

:class:`TrialSpec` is what a suite entry writes and what travels to a worker (plain data,
picklable, JSON-ready). :func:`resolve` turns it, once, into a :class:`Trial`: frozen, typed,
holding the task, the method, the PPO, evaluation and budget configs, the declared versions,
k and the content-hash id. Everything above reads the trial: the suite builds its trials when
it is expanded, and the runner, the executors, :func:`robench.trial.run_trial`, the estimate
and ``trial.json`` read them, so no name is looked up and no method built twice.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from robench.budget import Budget
from robench.task import IN_RANGE
from robench.versions import CORE_VERSION, Versions

if TYPE_CHECKING:
    from robench.method import Method
    from robench.ppo.config import PPOConfig
    from robench.task import Task

__all__ = [
    "CurveConfig",
    "EvalConfig",
    "Trial",
    "TrialSpec",
    "canonical_spec",
    "content_id",
    "resolve",
]

DEFAULT_TEST_SETS = (IN_RANGE,)
"""What a trial is evaluated on unless its suite says otherwise: the paper's test set."""


@dataclass
class CurveConfig:
    """A held-out learning curve: at fixed shares of the budget, the current policy runs on a
    validation set drawn from D with a stream of its own (never a test set), so every method's
    curve is measured on the same environments, whatever its own plan trains on."""

    every: float = 0.1
    """Share of the budget between two points (0.1: at 10%, 20%, …, 100%)."""
    size: int = 50
    """Validation environments (each run ``episodes`` times, as the test protocol's)."""

    def __post_init__(self) -> None:
        from robench._typing import FieldError, coerce, field_hints

        hints = field_hints(type(self))
        for f in dataclasses.fields(self):
            try:
                setattr(self, f.name, coerce(f.name, hints[f.name], getattr(self, f.name)))
            except FieldError as exc:
                raise exc.at("evaluation.curve") from None
        if not 0.0 < self.every <= 1.0:
            raise ValueError(f"evaluation.curve.every: must be in (0, 1], got {self.every:g}")
        if not 1 <= self.size <= 10_000:
            raise ValueError(f"evaluation.curve.size: must be in [1, 10000], got {self.size}")

    @property
    def shares(self) -> list[float]:
        """The budget shares of the points, the last one 1."""
        n = max(1, round(1.0 / self.every))
        points = [min(1.0, round((i + 1) * self.every, 12)) for i in range(n)]
        return points if points[-1] == 1.0 else [*points, 1.0]


@dataclass
class EvalConfig:
    """The test protocol of a trial."""

    test_size: int = 100
    """Number of test environments drawn for each test set (paper: 100, from D)."""
    episodes: int = 1
    """Episodes per test environment."""
    seed: int = 0
    """Seed of the test sets (shared by every trial, so comparisons are paired); each set
    draws from its own stream of it (:func:`robench.evaluate.test_set_seed`)."""
    grid_cells: int = 10
    """Heat-map sub-ranges per parameter (paper: 10×10); 0 disables the grid."""
    grid_per_cell: int = 2
    """Test environments per heat-map cell."""
    grid_seed: int = 1
    """Seed of the heat-map environments."""
    deterministic: bool = True
    """Run the policy's mean action (the usual protocol of SB3 and rl-zoo); False samples
    actions from the policy, as the UOR authors' public test script does (the action noise
    is seeded by ``seed``)."""
    test_sets: tuple[str, ...] = DEFAULT_TEST_SETS
    """Names of the test sets every trial is evaluated on, each ``test_size`` environments
    (:meth:`robench.task.Task.test_sets`: ``in-range``, the paper's, drawn from D;
    ``out-of-range``, bands just outside each parameter's range; a task may add its own)."""
    curve: CurveConfig | None = None
    """A held-out learning curve (``{every: 0.1, size: 50}``, :class:`CurveConfig`), written
    to ``validation.csv``; None: none. Training is the same to the bit with it or without."""

    def __post_init__(self) -> None:
        from robench._typing import FieldError, coerce, field_hints, short

        if isinstance(self.curve, dict):
            names = [f.name for f in dataclasses.fields(CurveConfig)]
            for key in self.curve:
                if key not in names:
                    from robench.registry import did_you_mean

                    raise ValueError(
                        f"evaluation.curve: unknown key {key!r}{did_you_mean(key, names)}"
                    )
            self.curve = CurveConfig(**self.curve)
        elif self.curve is not None and not isinstance(self.curve, CurveConfig):
            raise ValueError(
                "evaluation.curve: must be a mapping like {every: 0.1, size: 50}, got "
                f"{short(self.curve)}"
            )
        hints = field_hints(type(self))
        for f in dataclasses.fields(self):
            if f.name == "curve":
                continue
            try:
                setattr(self, f.name, coerce(f.name, hints[f.name], getattr(self, f.name)))
            except FieldError as exc:
                raise exc.at("evaluation") from None
        sets = self.test_sets
        if isinstance(sets, str):
            sets = [sets]  # a single name is a list of one
        if not (isinstance(sets, (list, tuple)) and sets and all(isinstance(n, str) for n in sets)):
            raise ValueError(
                "evaluation.test_sets: must be a list of test set names like "
                f"[in-range, out-of-range], got {short(self.test_sets)}"
            )
        if len(set(sets)) != len(sets):
            raise ValueError(f"evaluation.test_sets: a set is listed twice: {short(list(sets))}")
        self.test_sets = tuple(sets)
        if not 0 <= self.seed < 2**32 or not 0 <= self.grid_seed < 2**32:
            raise ValueError("evaluation: seed and grid_seed must be in [0, 2**32)")
        if self.test_size > 100_000 or self.episodes > 1_000 or self.grid_cells > 100:
            raise ValueError(
                "evaluation: test_size must be <= 100000, episodes <= 1000, grid_cells <= 100"
            )
        if self.test_size < 1 or self.episodes < 1:
            raise ValueError("evaluation: test_size and episodes must be >= 1")
        if self.grid_cells < 0 or self.grid_per_cell < 1:
            raise ValueError("evaluation: grid_cells must be >= 0 and grid_per_cell >= 1")

    def canonical(self) -> dict[str, Any]:
        """The fields as they enter the trial id: ``test_sets`` only when it is not the
        default, so that every trial id from before test sets existed stays the same."""
        out = dataclasses.asdict(self)
        if tuple(out["test_sets"]) == DEFAULT_TEST_SETS:
            del out["test_sets"]
        else:
            out["test_sets"] = list(out["test_sets"])
        if out["curve"] is None:  # likewise for trials without a held-out curve
            del out["curve"]
        return out

    def check_task(self, task) -> None:
        """Every test set must be one the task names.

        Raises:
            UnknownNameError: a set the task lacks, naming the close ones.
        """
        for name in self.test_sets:
            task.test_set(name)


@dataclass
class TrialSpec:
    """Everything that determines a trial's result."""

    method: str
    """Registered method name."""
    task: str
    """Registered task name."""
    seed: int
    """Seed of everything random in training."""
    budget: Budget
    """How long to train (:class:`~robench.budget.Budget`; an int means env steps, a dict
    ``{"episodes": 50000}`` another unit)."""
    method_config: dict[str, Any] = field(default_factory=dict)
    """Overrides of the method's Config (UOR methods: ``k`` lives here)."""
    ppo: dict[str, Any] = field(default_factory=dict)
    """Overrides of :class:`~robench.ppo.config.PPOConfig`."""
    evaluation: EvalConfig = field(default_factory=EvalConfig)
    """The test protocol."""
    report_k: float = 1.0
    """k of the training curve's E_k column for methods without a k."""
    plugins: list[dict[str, str]] = field(default_factory=list)
    """The suite's plugins with their source (:mod:`robench.plugins`), loaded wherever the
    trial is built, so that workers need no shared disk."""

    def __post_init__(self) -> None:
        if isinstance(self.budget, dict):
            self.budget = Budget.from_dict(self.budget)
        elif not isinstance(self.budget, Budget):
            self.budget = Budget("env_steps", self.budget)

    @property
    def resolved(self) -> dict[str, Any]:
        """The canonical, fully resolved spec (defaults filled in, task version included):
        :attr:`Trial.resolved` of :func:`resolve`."""
        return resolve(self).resolved

    @property
    def id(self) -> str:
        """12 hex digits of the SHA-256 of the canonical JSON of :attr:`resolved`:
        :attr:`Trial.id` of :func:`resolve`."""
        return resolve(self).id

    def versions(self) -> Versions:
        """The declared versions this spec runs under (:mod:`robench.versions`)."""
        return resolve(self).versions

    @property
    def k(self) -> float | None:
        """The method's preference degree, or None for a baseline."""
        return resolve(self).k

    def to_dict(self) -> dict[str, Any]:
        """A plain dict (picklable, JSON-ready) that :meth:`from_dict` turns back."""
        d = dataclasses.asdict(self)
        d["budget"] = self.budget.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrialSpec:
        d = dict(d)
        d["evaluation"] = EvalConfig(**d.get("evaluation", {}))  # curve: a dict again
        return cls(**d)


@dataclass(frozen=True)
class Trial:
    """A trial resolved once (:func:`resolve`): every typed piece its run and its record read.

    Nothing here is looked up again: the runner keys the store by :attr:`id`, the executors
    send :attr:`spec` to their workers (which resolve it once there), :func:`run_trial`
    trains :attr:`method` on :attr:`task`, and ``trial.json`` records :attr:`resolved`.
    """

    spec: TrialSpec
    """The spec it was resolved from (what travels to a worker, and the manifest's plan)."""
    task: Task
    """The task, built from the registry."""
    method: Method
    """The method with its resolved config (``setup`` resets what a run keeps)."""
    ppo: PPOConfig
    """The PPO core's settings."""
    evaluation: EvalConfig
    """The test protocol."""
    budget: Budget
    """How long to train."""
    versions: Versions
    """The declared versions it runs under (:mod:`robench.versions`)."""
    resolved: dict[str, Any]
    """The canonical resolved spec (defaults filled in, task version included), the text the
    id hashes and ``trial.json`` records as ``spec``."""
    id: str
    """12 hex digits of the SHA-256 of the canonical JSON of :attr:`resolved`."""

    @property
    def k(self) -> float | None:
        """The method's preference degree, or None for a baseline."""
        return self.method.k

    @property
    def seed(self) -> int:
        """The seed of everything random in training."""
        return int(self.spec.seed)

    def to_dict(self) -> dict[str, Any]:
        """The spec as plain data (:meth:`TrialSpec.to_dict`): what a worker resolves."""
        return self.spec.to_dict()


def resolve(
    spec: TrialSpec | Trial,
    *,
    task: Task | None = None,
    method: Method | None = None,
    ppo: PPOConfig | None = None,
) -> Trial:
    """The :class:`Trial` of ``spec``: its plugins loaded (once per process, per source), its
    task and method built, its configs checked and its id computed, once.

    Args:
        spec: The spec (a :class:`Trial` is returned as it is).
        task: The spec's task, when the caller has built it already (suite expansion).
        method: The spec's method with its config, likewise.
        ppo: The spec's PPO config, likewise.

    Raises:
        FieldError: a setting that is wrong, naming its field (:mod:`robench._typing`).
        UnknownNameError: a method, task or test set nobody registered.
    """
    if isinstance(spec, Trial):
        return spec
    from robench.api import make_task
    from robench.method import make_method
    from robench.plugins import ensure_loaded
    from robench.ppo.config import PPOConfig

    ensure_loaded(spec.plugins)
    task = task if task is not None else make_task(spec.task)
    method = method if method is not None else make_method(spec.method, spec.method_config)
    spec.evaluation.check_task(task)
    ppo = ppo if ppo is not None else PPOConfig.from_dict(dict(spec.ppo))
    versions = Versions(core=CORE_VERSION, method=int(type(method).version), task=int(task.version))
    resolved = canonical_spec(spec, task, method, ppo, versions)
    trial_id = content_id(resolved)
    return Trial(
        spec, task, method, ppo, spec.evaluation, spec.budget, versions, resolved, trial_id
    )


def canonical_spec(
    spec: TrialSpec, task: Task, method: Method, ppo: PPOConfig, versions: Versions
) -> dict[str, Any]:
    """The one writer of what a trial id hashes and ``trial.json`` records as ``spec``:
    every setting with its default filled in, the task by its versioned id, and the keys
    that ids have always hashed (the PPO config as :func:`ppo_id_fields` writes it; plugins
    and versions only where there are any), so that every id stays the same. A record's
    ``spec`` is read back through :func:`robench.record.migrate_ppo`."""
    resolved: dict[str, Any] = {
        "method": spec.method,
        "method_config": dataclasses.asdict(method.config),
        "task": task.id,
        "seed": int(spec.seed),
        "budget": spec.budget.to_dict(),
        "ppo": ppo_id_fields(ppo),
        "evaluation": spec.evaluation.canonical(),
        "report_k": float(spec.report_k),
    }
    if spec.plugins:  # a changed plugin is a new trial
        resolved["plugins"] = [{"name": p["name"], "sha256": p["sha256"]} for p in spec.plugins]
    in_id = versions.in_id()
    if in_id:  # a bumped core or method version is a new trial; version 0 keeps old ids
        resolved["versions"] = in_id
    return resolved


def ppo_id_fields(ppo: PPOConfig) -> dict[str, Any]:
    """The PPO config as trial ids have always hashed it: :attr:`PPOConfig.advantage_norm`
    as the keys it replaced, ``normalize_advantage``, ``advantage_scope`` and, only for a
    rule set by name, ``advantage_norm``; ``optimizer`` only when it is not Adam (the
    default before the field existed)."""
    from robench.ppo.config import ADVANTAGE_RULES

    d = ppo.to_dict()
    norm = d.pop("advantage_norm")
    d["normalize_advantage"] = norm != "none"
    d["advantage_scope"] = "minibatch" if norm == "minibatch" else "batch"
    if norm in ADVANTAGE_RULES:
        d["advantage_norm"] = norm
    if d["optimizer"] == "adam":
        del d["optimizer"]
    return d


def content_id(data: Any) -> str:
    """12 hex digits of the SHA-256 of ``data``'s canonical JSON (keys sorted, no spaces):
    the id of a trial (:func:`canonical_spec`) and of a stored evaluation alike."""
    canonical = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:12]


SETTING_SCOPES = ("ppo", "method")
"""What ``robench train --set SCOPE.KEY=VALUE`` may set: a field of the PPO config, or of the
method's config (``k`` among them for a UOR method)."""


def settings_from_pairs(pairs: list[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``["ppo.ent_coef=0.01", "method.k=21"]`` as ``(ppo, method_config)`` overrides, each
    value read as YAML reads it (``0.01`` a number, ``true`` a flag, ``[64, 64]`` a list).
    The fields themselves are checked where the spec resolves, with the config's
    did-you-mean.

    Raises:
        ValueError: a pair that is not ``SCOPE.KEY=VALUE``, a scope other than ppo and method,
            or a key given twice; the message names the pair.
    """
    import yaml

    ppo: dict[str, Any] = {}
    method: dict[str, Any] = {}
    for pair in pairs:
        key, eq, text = pair.partition("=")
        scope, dot, name = key.strip().partition(".")
        if not eq or not dot or not name:
            raise ValueError(f"--set {pair}: write SCOPE.KEY=VALUE, e.g. ppo.ent_coef=0.01")
        if scope not in SETTING_SCOPES:
            raise ValueError(
                f"--set {pair}: {scope!r} is not a config; set ppo.KEY or method.KEY "
                "(`robench list methods` shows each method's settings)"
            )
        try:
            value = yaml.safe_load(text) if text.strip() else None
        except yaml.YAMLError:
            value = text
        target = ppo if scope == "ppo" else method
        if name in target:
            raise ValueError(f"--set {pair}: {scope}.{name} is set twice")
        target[name] = value
    return ppo, method
