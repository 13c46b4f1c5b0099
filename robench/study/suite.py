"""Suite YAML: schema, validation and expansion into trials.

A suite crosses tasks × methods (× each UOR method's k values) × seeds; each entry is resolved
once into a typed trial with its content-hash id (:func:`robench.spec.resolve`). The whole file
is validated before a single step is simulated: every problem is reported as one line that
names its YAML path (raised where the field is read, :class:`robench._typing.FieldError`) and
what is allowed, e.g. ``methods.epopt.epsilon: must be in (0, 1], got 1.5``.
See ``docs/suites.md`` for the reference.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from robench._typing import MAX_INTEGER, FieldError, is_integer, is_number, short
from robench.registry import UnknownNameError, did_you_mean
from robench.spec import EvalConfig, Trial, TrialSpec, resolve
from robench.study.report_block import (
    References,
    ReportError,
    check_report_names,
    parse_report_block,
)
from robench.study.suite_file import SuiteError, load_with_includes

if TYPE_CHECKING:
    from robench.ppo.config import PPOConfig
    from robench.task import Task

__all__ = ["Suite", "SuiteError", "load_suite", "parse_seeds"]


# --- schema --------------------------------------------------------------------------------
_SEED_RANGE = re.compile(r"^\s*(-?\d+)\s*\.\.\s*(-?\d+)\s*(?::\s*(\d+))?\s*$")


MAX_SEEDS = 1000
"""Seeds one suite may list (a range of 10⁸ is a typo, not a study)."""
MAX_SEED = 2**32 - 1


def parse_seeds(value: Any) -> list[int]:
    """``[2, 4]``, ``"2..12"`` (inclusive) or ``"2..12:2"`` (with a step) → a list of ints in
    [0, 2³²), at most :data:`MAX_SEEDS` of them, none repeated."""
    if is_integer(value):
        seeds = [value]
    elif isinstance(value, str):
        m = _SEED_RANGE.match(value)
        if not m:
            raise ValueError(
                f"must be a list of ints or a range like '2..12:2', got {short(value)}"
            )
        lo, hi, step = int(m.group(1)), int(m.group(2)), int(m.group(3) or 1)
        if step < 1 or hi < lo:
            raise ValueError(f"range {short(value)} is empty (need lo <= hi and step >= 1)")
        if (hi - lo) // step + 1 > MAX_SEEDS:
            raise ValueError(f"range {short(value)} has more than {MAX_SEEDS} seeds")
        seeds = list(range(lo, hi + 1, step))
    elif isinstance(value, list) and value:
        for i, s in enumerate(value):
            if not is_integer(s):
                whole = isinstance(s, float) and s.is_integer() and 0 <= s <= MAX_SEED
                hint = f" (write {int(s)})" if whole else ""
                raise ValueError(
                    "must be a list of ints or a range like '2..12:2', "
                    f"got {short(s)} at seeds[{i}]{hint}"
                )
        repeated = sorted({s for s in value if value.count(s) > 1})
        if repeated:
            listed = ", ".join(str(s) for s in repeated)
            raise ValueError(
                f"{'seed' if len(repeated) == 1 else 'seeds'} {listed} listed more than once, "
                f"got {short(value)}: list each seed once"
            )
        seeds = list(value)
    elif isinstance(value, list):
        raise ValueError("the list is empty, got []: give at least one seed, e.g. [2, 4, 6]")
    else:
        raise ValueError(f"must be a list of ints or a range like '2..12:2', got {short(value)}")
    if len(seeds) > MAX_SEEDS:
        raise ValueError(f"more than {MAX_SEEDS} seeds")
    bad = [s for s in seeds if not 0 <= s <= MAX_SEED]
    if bad:
        raise ValueError(f"seeds must be in [0, 2**32), got {bad[0]}")
    return seeds


def _whole(value: Any) -> Any:
    """A whole number (``1e6`` read as a float is fine), never a bool or a string."""
    if not is_number(value):
        if value is None:
            return value
        raise ValueError(f"must be a whole number, got {short(value)}")
    if isinstance(value, float):
        if not (math.isfinite(value) and value.is_integer()):
            raise ValueError(f"must be a whole number, got {value}")
        if abs(value) > MAX_INTEGER:
            raise ValueError(
                f"must be a whole number of at most 2**53, got {value:g}, "
                "which is no sensible count"
            )
        return int(value)
    return value


MAX_NAME = 64
"""Longest suite name (it names the store's folder)."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=False)


class BudgetSection(_Strict):
    """Exactly one of the three units (see :mod:`robench.budget`)."""

    env_steps: int | None = Field(None, gt=0, le=10**12, description="Env steps per trial.")
    iterations: int | None = Field(None, gt=0, le=10**9, description="PPO iterations per trial.")
    episodes: int | None = Field(None, gt=0, le=10**10, description="Episodes per trial.")

    @field_validator("env_steps", "iterations", "episodes", mode="before")
    @classmethod
    def _whole_number(cls, v: Any) -> Any:
        v = _whole(v)
        if v is not None and v <= 0:  # the words of Budget and `train --steps`, not pydantic's
            raise ValueError(f"must be a whole number > 0, got {v}")
        return v

    def to_budget(self, where: str):
        from robench.budget import Budget

        try:
            return Budget.from_dict(self.model_dump())
        except FieldError as exc:
            raise SuiteError(exc.line(where)) from None


class PPOSection(_Strict):
    defaults: dict[str, Any] = Field(default_factory=dict)
    tasks: dict[str, dict[str, Any]] = Field(default_factory=dict)


class Override(_Strict):
    method: str | list[str] | None = None
    task: str | list[str] | None = None
    k: Any = None
    """The preference degrees of the matching UOR methods on the matching tasks, in place of
    ``methods.<name>.k`` (``k: [0, 1, 5, 21]`` on one task only)."""
    config: dict[str, Any] = Field(default_factory=dict)
    ppo: dict[str, Any] = Field(default_factory=dict)
    budget: BudgetSection | None = None


class SuiteModel(_Strict):
    name: str
    tasks: list[str] = Field(min_length=1)
    methods: dict[str, dict[str, Any] | None] = Field(min_length=1)
    seeds: list[int]
    budget: BudgetSection
    ppo: PPOSection = Field(default_factory=PPOSection)
    evaluation: dict[str, Any] = Field(default_factory=dict)
    overrides: list[Override] = Field(default_factory=list)
    report_k: float = 1.0
    plugins: list[str | dict[str, str]] = Field(default_factory=list)
    report: Any = None  # robench report's settings (robench.study.report_block); in no trial spec
    tensorboard: str | None = None  # robench run's TensorBoard log folder; in no trial spec

    @field_validator("seeds", mode="before")
    @classmethod
    def _seeds(cls, v: Any) -> list[int]:
        return parse_seeds(v)

    @field_validator("name", mode="before")
    @classmethod
    def _name(cls, v: Any) -> str:
        if not isinstance(v, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", v):
            raise ValueError(f"must be letters, digits, '-', '_' or '.', got {short(v)}")
        if len(v) > MAX_NAME:
            raise ValueError(f"must be at most {MAX_NAME} characters (a folder name), got {len(v)}")
        return v

    @field_validator("tasks", mode="before")
    @classmethod
    def _tasks(cls, v: Any) -> Any:
        if isinstance(v, list) and not all(isinstance(t, str) for t in v):
            raise ValueError(f"must be a list of task names, got {short(v)}")
        return v

    @field_validator("report_k", mode="before")
    @classmethod
    def _report_k(cls, v: Any) -> float:
        if not is_number(v):
            raise ValueError(f"must be a number >= 0, got {short(v)}")
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"must be a finite number >= 0, got {v}")
        return float(v)


def _loc(loc: tuple) -> str:
    return ".".join(str(p) for p in loc)


def _pydantic_message(exc: ValidationError) -> str:
    errors = exc.errors()
    # an unknown key is usually a misspelt known one, which is then also "missing": say the former
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = err["loc"]
    if err["type"] == "extra_forbidden":
        key = str(loc[-1])
        parent = loc[:-1]
        model: Any = SuiteModel
        for part in parent:  # walk to the model that rejected the key
            fields = getattr(model, "model_fields", {})
            if part in fields:
                ann = fields[part].annotation
                model = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else None
            elif isinstance(part, int):
                model = Override
        allowed = list(getattr(model, "model_fields", {}) or [])
        where = _loc(parent) or "suite"
        return f"{where}: unknown key {key!r}{did_you_mean(key, allowed)}"
    if err["type"] == "missing":
        return f"{_loc(loc)}: required"
    msg = err["msg"].removeprefix("Value error, ")
    value = err.get("input")
    got = "" if "got" in msg else f", got {short(value)}"
    return f"{_loc(loc)}: {msg}{got}"


# --- the suite -----------------------------------------------------------------------------
@dataclasses.dataclass
class Suite:
    """A validated suite and its trials."""

    name: str
    path: Path | None
    model: SuiteModel
    trials: list[Trial]
    """Its trials, each resolved once when the suite was expanded."""
    references: References = dataclasses.field(default_factory=References)
    """The ``report:`` block's references, checked against the suite's tasks and methods."""
    plugins: list = dataclasses.field(default_factory=list)
    """Its plugins (:class:`robench.plugins.PluginInfo`), read and hashed."""
    unchecked: dict[str, list[str]] = dataclasses.field(default_factory=dict)
    """With plugins not run (``robench check --no-plugins``): the ``methods`` and ``tasks``
    the suite names that nothing registered, taken as its plugins' and not checked; their
    trials are left out of :attr:`trials`."""

    def budget_totals(self) -> dict[str, int]:
        """Budget summed over all trials, per unit (``{"env_steps": …, "episodes": …}``)."""
        totals: dict[str, int] = {}
        for t in self.trials:
            totals[t.budget.unit] = totals.get(t.budget.unit, 0) + t.budget.amount
        return totals

    def only(self, filters: dict[str, list[str]]) -> Suite:
        """The trials matching every ``field=value`` filter (method, task, seed, k).

        Raises:
            SuiteError: a value that no trial has, or no trial that has them all (a filter
                that selects nothing is a typo far more often than a wish to run nothing);
                the message names the value the suite lacks, with the closest it
                has, or says that only the combination is empty.
        """

        def values(t: Trial) -> dict[str, str]:
            return {
                "method": t.spec.method,
                "task": t.spec.task,
                "seed": str(t.seed),
                "k": "" if t.k is None else f"{t.k:g}",
            }

        rows = [values(t) for t in self.trials]
        kept = [
            t
            for t, row in zip(self.trials, rows, strict=True)
            if all(row[f] in allowed for f, allowed in filters.items())
        ]
        problem = self._unmatched(filters, rows, bool(kept))
        if problem is not None:
            raise SuiteError(problem)
        return dataclasses.replace(self, trials=kept)

    def _unmatched(
        self, filters: dict[str, list[str]], rows: list[dict[str, str]], any_kept: bool
    ) -> str | None:
        """Why ``filters`` hold a value that no trial of this suite has (one of several
        values is a typo as well), or select no trial at all; None when neither."""
        if not rows:
            return None
        given = ",".join(f"{f}={v}" for f, vs in filters.items() for v in vs)
        for f, allowed in filters.items():
            held = sorted({r[f] for r in rows if r[f]}, key=lambda v: (len(v), v))
            if not held:
                return (
                    f"--only {given}: no trial of suite {self.name!r} has a {f} "
                    "(only UOR methods take k); drop that field"
                )
            for v in allowed:
                if v not in held:
                    hint = did_you_mean(v, held)
                    if "did you mean" not in hint:
                        hint = f"; it has {', '.join(held)}"
                    return f"--only {given}: suite {self.name!r} has no {f} {v!r}{hint}"
        if any_kept:
            return None
        return (
            f"--only {given}: every value is in suite {self.name!r}, but no trial has them "
            "together; `robench check` lists its trials"
        )


ONLY_FIELDS = ("method", "task", "seed", "k")


def parse_only(text: str | None) -> dict[str, list[str]]:
    """``"method=epopt,task=hopper"`` (repeat a field to allow several values)."""
    out: dict[str, list[str]] = {}
    if not text:
        return out
    for part in text.split(","):
        field, sep, value = part.partition("=")
        field, value = field.strip(), value.strip()
        if not sep or not value:
            raise SuiteError(f"--only: expected field=value, got {part!r}")
        if field not in ONLY_FIELDS:
            raise SuiteError(f"--only: unknown field {field!r}{did_you_mean(field, ONLY_FIELDS)}")
        out.setdefault(field, []).append(value)
    return out


def load_suite(path: str | Path, *, run_plugins: bool = True) -> Suite:
    """Read, validate and expand a suite file (``run_plugins``: see :func:`build_suite`).

    Raises:
        SuiteError: one line naming the YAML path of the first problem and what is allowed.
    """
    path = Path(path)
    data = load_with_includes(path)
    return build_suite(data, path, run_plugins=run_plugins)


def _method_config(name: str, values: dict[str, Any], where: str):
    """The method ``name`` built with ``values``; a wrong setting is named at ``where``."""
    from robench.method import make_method

    try:
        return make_method(name, values)
    except FieldError as exc:  # raised where the setting is read: its field, apart
        raise SuiteError(exc.line(where)) from None
    except (ValueError, TypeError) as exc:
        raise SuiteError(f"{where}: {exc}") from None


def _ppo(values: dict[str, Any], where: str) -> PPOConfig:
    """The PPO config of ``values`` (the YAML's overrides), built once where they are
    written, so that a wrong setting is named there; the trials carry it."""
    from robench.ppo.config import PPOConfig, unknown_setting_hint

    names = [f.name for f in dataclasses.fields(PPOConfig)]
    for key in values:
        if key not in names:
            raise SuiteError(f"{where}: unknown setting {key!r}{unknown_setting_hint(key, names)}")
    try:
        return PPOConfig.from_dict(values)
    except FieldError as exc:
        raise SuiteError(exc.line(where)) from None


def _as_list(value: str | list[str] | None) -> list[str]:
    return [] if value is None else [value] if isinstance(value, str) else list(value)


def _matches(selector: str | list[str] | None, name: str) -> bool:
    return selector is None or name in _as_list(selector)


def _check_test_sets(evaluation: EvalConfig, tasks: dict[str, Task]) -> None:
    """Every listed test set must be one that every task of the suite names."""
    for name_task, task in tasks.items():
        sets = task.test_sets()
        for i, name in enumerate(evaluation.test_sets):
            if name not in sets:
                raise SuiteError(
                    f"evaluation.test_sets[{i}]: task {name_task} has no test set {short(name)}"
                    f"{did_you_mean(name, sets)}"
                )
            try:
                task.test_set(name)
            except ValueError as exc:
                raise SuiteError(f"evaluation.test_sets[{i}]: {exc}") from None


@dataclasses.dataclass
class _Plugins:
    """A suite's plugins as :func:`build_suite` found them."""

    infos: list
    """Read and hashed (:class:`robench.plugins.PluginInfo`)."""
    carried: list[dict[str, str]]
    """What each trial carries of them."""
    unchecked: dict[str, list[str]]
    """With plugins not run: the names nothing registered, taken as theirs."""


def _load_plugins(model: SuiteModel, path: Path | None, run_plugins: bool) -> _Plugins:
    """Read (and with ``run_plugins`` load, once per process) the suite's plugins, then check
    that every method and task it names is registered."""
    from robench.plugins import PluginError, inspect_suite_plugins, load_plugins
    from robench.registry import methods as method_registry
    from robench.registry import tasks as task_registry

    suite_dir = path.resolve().parent if path else Path.cwd()
    try:  # before any name is looked up: plugins register methods and tasks
        infos = inspect_suite_plugins(model.plugins, suite_dir, under_suite=not run_plugins)
        if run_plugins:
            carried = load_plugins(infos)
        else:  # name and hash only: the trial ids are the same, and nothing can load them
            carried = [{"name": info.name, "sha256": info.sha256} for info in infos]
    except PluginError as exc:
        raise SuiteError(str(exc)) from None
    unchecked: dict[str, list[str]] = {}
    lenient = not run_plugins and bool(infos)  # a name nothing registered: a plugin's
    for i, task in enumerate(model.tasks):
        # a task at a version of its own (``ant-v0``: an older one robench still builds)
        versioned = re.fullmatch(r"(.+)-v\d+", task)
        if task not in task_registry and not (versioned and versioned.group(1) in task_registry):
            if lenient:
                unchecked.setdefault("tasks", []).append(task)
                continue
            raise SuiteError(
                f"tasks[{i}]: unknown task {task!r}{did_you_mean(task, task_registry.names())}"
            )
    if len(set(model.tasks)) != len(model.tasks):
        raise SuiteError(f"tasks: listed twice: {model.tasks}")
    for name in model.methods:
        if name not in method_registry:
            if lenient:
                unchecked.setdefault("methods", []).append(name)
                continue
            raise SuiteError(
                f"methods: unknown method {name!r}{did_you_mean(name, method_registry.names())}"
            )
    return _Plugins(infos, carried, unchecked)


def _ppo_per_task(model: SuiteModel) -> dict[str, tuple[dict[str, Any], PPOConfig]]:
    """Each task's PPO settings (the suite's defaults, then its ``ppo.tasks`` entry): the
    YAML's overrides and the config built from them once."""
    defaults = (dict(model.ppo.defaults), _ppo(model.ppo.defaults, "ppo.defaults"))
    for task in model.ppo.tasks:
        if task not in model.tasks:
            raise SuiteError(
                f"ppo.tasks: {task!r} is not one of the suite's tasks"
                f"{did_you_mean(task, model.tasks)}"
            )
    per_task = {}
    for task in model.tasks:
        if task in model.ppo.tasks:
            values = {**defaults[0], **model.ppo.tasks[task]}
            per_task[task] = (values, _ppo(values, f"ppo.tasks.{task}"))
        else:
            per_task[task] = defaults
    return per_task


def _evaluation(model: SuiteModel) -> EvalConfig:
    names = [f.name for f in dataclasses.fields(EvalConfig)]
    for key in model.evaluation:
        if key not in names:
            raise SuiteError(f"evaluation: unknown key {key!r}{did_you_mean(key, names)}")
    try:
        return EvalConfig(**model.evaluation)
    except ValueError as exc:  # its own fields name themselves (evaluation.curve.every: …)
        raise SuiteError(str(exc)) from None


def _check_overrides(model: SuiteModel) -> None:
    for i, ov in enumerate(model.overrides):
        for m in _as_list(ov.method):
            if m not in model.methods:
                raise SuiteError(
                    f"overrides[{i}].method: {m!r} is not one of the suite's methods"
                    f"{did_you_mean(m, model.methods)}"
                )
        for t in _as_list(ov.task):
            if t not in model.tasks:
                raise SuiteError(
                    f"overrides[{i}].task: {t!r} is not one of the suite's tasks"
                    f"{did_you_mean(t, model.tasks)}"
                )
        if ov.budget is not None:
            ov.budget.to_budget(f"overrides[{i}].budget")


def build_suite(
    data: dict[str, Any], path: Path | None = None, *, run_plugins: bool = True
) -> Suite:
    """Validate a suite given as a dict (the parsed YAML) and expand it into trials, each
    resolved once (:func:`robench.spec.resolve`).

    ``run_plugins=False`` validates it without running its plugins: they are read, hashed and
    checked (regular files under the suite's folder, pins), and the methods and tasks nothing
    registered are taken as theirs, listed in :attr:`Suite.unchecked`, and left unchecked."""
    from robench.api import make_task

    try:
        model = SuiteModel.model_validate(data)
    except ValidationError as exc:
        raise SuiteError(_pydantic_message(exc)) from None
    plugins = _load_plugins(model, path, run_plugins)
    skipped = set(plugins.unchecked.get("tasks", []))
    tasks = {}
    for i, name in enumerate(model.tasks):
        if name not in skipped:
            try:
                tasks[name] = make_task(name)
            except UnknownNameError as exc:  # a version of it this robench does not build
                raise SuiteError(f"tasks[{i}]: {exc}") from None
    for i, name in enumerate(model.tasks):  # before anything trains: a hook the core calls
        problem = tasks[name].contract_problem() if name in tasks else None
        if problem is not None:
            raise SuiteError(f"tasks[{i}]: {problem}")
    references = _report_references(model)
    budget = model.budget.to_budget("budget")
    per_task = _ppo_per_task(model)
    evaluation = _evaluation(model)
    _check_test_sets(evaluation, tasks)
    _check_overrides(model)
    trials = [
        trial
        for task in tasks
        for name in model.methods
        if name not in plugins.unchecked.get("methods", [])
        for trial in _method_trials(
            model,
            TrialSpec(
                name,
                task,
                0,
                budget,
                ppo=per_task[task][0],
                evaluation=evaluation,
                report_k=model.report_k,
                plugins=plugins.carried,
            ),
            tasks[task],
            per_task[task][1],
        )
    ]
    return Suite(model.name, path, model, trials, references, plugins.infos, plugins.unchecked)


def _method_trials(
    model: SuiteModel, base_spec: TrialSpec, task_obj: Task, ppo_config: PPOConfig
) -> list[Trial]:
    """The trials of ``base_spec``'s method on its task (with the suite's settings for them
    before the overrides, and ``ppo_config`` built from them): one per k and seed, each
    resolved once. The method's config is built once from the YAML (and once more where an
    override changes it, so that a mistake is named where it is written); each k is that
    config with its k replaced, never the YAML read again."""
    name, task = base_spec.method, base_spec.task
    block = model.methods[name] or {}
    ks = block.get("k")  # an axis of the suite (one trial per value), not one setting
    values = {key: v for key, v in block.items() if key != "k"}
    method = _method_config(name, values, f"methods.{name}")
    if ks is not None and not method.uses_k:
        raise SuiteError(
            f"methods.{name}.k: {name} has no preference degree (only UOR methods take k)"
        )
    ks = _ks(name, method, ks, f"methods.{name}.k")
    ppo, ppo_values, budget = ppo_config, dict(base_spec.ppo), base_spec.budget
    for i, ov in enumerate(model.overrides):
        if not (_matches(ov.method, name) and _matches(ov.task, task)):
            continue
        if ov.k is not None:
            if not method.uses_k:
                raise SuiteError(
                    f"overrides[{i}].k: {name} has no preference degree (only UOR "
                    "methods take k); name the UOR methods in the override's method"
                )
            ks = _ks(name, method, ov.k, f"overrides[{i}].k")
        if "k" in ov.config:
            raise SuiteError(
                f"overrides[{i}].config.k: set k under methods.{name}, or as the "
                "override's own k (beside method and task), not in its config"
            )
        if ov.config:  # an override's mistake is named where it is written
            values.update(ov.config)
            method = _method_config(name, values, f"overrides[{i}].config")
        if ov.ppo:
            ppo_values.update(ov.ppo)
            ppo = _ppo(ppo_values, f"overrides[{i}].ppo")
        if ov.budget is not None:
            budget = ov.budget.to_budget(f"overrides[{i}].budget")
    where = f"methods.{name}"
    trials = []
    for k in ks:
        at_k = method if k is None else _with_k(method, k, where)
        try:
            at_k.check_task(task_obj)
        except FieldError as exc:
            raise SuiteError(f"{exc.line(where)} (on task {task})") from None
        except ValueError as exc:
            raise SuiteError(f"{where}.{exc} (on task {task})") from None
        spec = dataclasses.replace(
            base_spec,
            budget=budget,
            method_config=values if k is None else {**values, "k": k},
            ppo=ppo_values,
        )
        for seed in model.seeds:
            try:
                trials.append(
                    resolve(
                        dataclasses.replace(spec, seed=seed), task=task_obj, method=at_k, ppo=ppo
                    )
                )
            except FieldError as exc:
                raise SuiteError(exc.line(where)) from None
    return trials


def _with_k(method, k: Any, where: str):
    """A new method of ``method``'s class with its config at preference degree ``k`` (the
    config's own checks run again: a k it refuses is named at ``where``)."""
    from robench._typing import coerce, field_hints

    config_cls = type(method.config)
    try:
        value = coerce("k", field_hints(config_cls)["k"], k)
        return type(method)(dataclasses.replace(method.config, k=value))
    except FieldError as exc:
        raise SuiteError(exc.line(where)) from None
    except (ValueError, TypeError) as exc:
        raise SuiteError(f"{where}: {exc}") from None


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _ks(name: str, base, ks: Any, where: str) -> list:
    """The k values of one method as a list (``[None]`` for a method without k), checked."""
    if not base.uses_k:
        return [None]
    given = ks
    ks = [base.config.k] if ks is None else ks
    ks = ks if isinstance(ks, list) else [ks]
    if not ks or not all(is_number(k) for k in ks):
        # say what was written, not the list it was wrapped in (`k: "1"` once read
        # "got ['1']"), and that a quoted number is a string
        quoted = [k for k in ks if isinstance(k, str) and _is_number(k)]
        hint = ""
        if quoted:
            hint = f" (a quoted number is a string: write {quoted[0][:20]} without quotes)"
        raise SuiteError(
            f"{where}: must be a number or a list of numbers, got {short(given)}{hint}"
        )
    if len(set(ks)) != len(ks):
        raise SuiteError(f"{where}: repeats a value: {short(ks)}")
    return ks


def _report_references(model: SuiteModel) -> References:
    """The ``report:`` block, checked against the suite's tasks and methods. It only tells
    ``robench report`` how to normalise, so it enters no trial spec (no trial id changes)."""
    try:
        refs = parse_report_block(model.report)
        check_report_names(refs, list(model.tasks), list(model.methods))
    except ReportError as exc:
        raise SuiteError(str(exc)) from None
    return refs
