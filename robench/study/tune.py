"""Hyperparameter search with Optuna, the same way for every method.

The objective of an Optuna trial is the method's target metric — E_k at its k for a UOR
method, E_1 for a baseline unless another k is given — on a **validation** set of environments
drawn from D with a stream different from the test set's, averaged over several training seeds
(themselves apart from the suite's seeds). The objective is the held-out validation curve
(:class:`robench.evaluate.ValidationCurve`, four points per seed), never the training
episodes, which each method draws from its own plan: its final value (``objective="final"``,
the default) or its area, the mean over the points (``"area"``). Each point also feeds the
pruner. Studies live in any Optuna storage (a SQLite file
under the results folder by default) and resume when run again; ``workers`` processes share
one study through it. The best values become an overlay YAML that a suite pulls in with
``include:``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import multiprocessing as mp
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from robench import metrics
from robench.study.suite import Suite, SuiteError
from robench.words import plural

__all__ = [
    "PPO_SPACE",
    "TuneSpec",
    "check_space",
    "estimate_seconds",
    "make_storage",
    "ppo_search_space",
    "protocol",
    "protocol_mismatch",
    "run_study",
    "write_overlay",
]

TUNE_SEED_OFFSET = 10_000  # training seeds of tuning: never one of a suite's seeds
CHECKPOINTS = 4
"""Points of the validation curve per training seed (at 25%, 50%, 75% and 100% of the budget)."""
OBJECTIVES = ("final", "area")


PPO_SPACE = {
    "actor_lr": lambda t: t.suggest_float("ppo.actor_lr", 1e-5, 2e-3, log=True),
    "critic_lr": lambda t: t.suggest_float("ppo.critic_lr", 1e-5, 2e-3, log=True),
    "clip_range": lambda t: t.suggest_float("ppo.clip_range", 0.1, 0.3),
    "n_epochs": lambda t: t.suggest_int("ppo.n_epochs", 3, 15),
    "minibatch_size": lambda t: t.suggest_categorical("ppo.minibatch_size", [32, 64, 128, 256]),
    "ent_coef": lambda t: t.suggest_float("ppo.ent_coef", 1e-8, 1e-2, log=True),
}
"""The PPO knobs every method is tuned over, each with its range (the paper's Table 5
learning rates, 4e-4 to 8e-4, and its baselines' 5e-4 lie inside)."""


def ppo_search_space(trial, only: tuple[str, ...] = ()) -> dict[str, Any]:
    """The PPO knobs every method is tuned over (:data:`PPO_SPACE`); ``only``: these alone."""
    names = only or tuple(PPO_SPACE)
    return {name: PPO_SPACE[name](trial) for name in names}


def check_space(space: tuple[str, ...]) -> None:
    """Refuse an unknown knob in one line, with the known ones."""
    from robench.registry import did_you_mean

    for name in space:
        if name not in PPO_SPACE:
            raise ValueError(
                f"--space: {name!r} is not a PPO knob robench tunes{did_you_mean(name, PPO_SPACE)}"
            )


@dataclass
class TuneSpec:
    """One study: a method on a task, with the suite's other settings."""

    suite: Suite
    method: str
    task: str
    k: float | None = None
    seeds: int = 2
    budget_env_steps: int | None = None
    validation_size: int = 20
    validation_seed: int = 0
    objective: str = "final"
    """``final``: the validation curve's last point (the trained policy); ``area``: the mean
    of its points, which rewards learning early as well as well."""
    space: tuple[str, ...] = ()
    """The PPO knobs to tune (names of :data:`PPO_SPACE`); empty: all of them and the
    method's own knobs. Given, the method's own knobs keep the suite's values, so that every
    method is tuned over the same space."""

    def __post_init__(self) -> None:
        self.space = tuple(self.space)
        check_space(self.space)
        if self.objective not in OBJECTIVES:
            raise ValueError(
                f"objective: must be {' or '.join(OBJECTIVES)}, got {self.objective!r}"
            )

    def base(self):
        """The suite's first trial of this method and task (its config and PPO settings)."""
        for t in self.suite.trials:
            if (
                t.spec.method == self.method
                and t.spec.task == self.task
                and (self.k is None or t.k is None or t.k == self.k)
            ):
                return t
        raise SuiteError(
            f"the suite has no trial of method {self.method!r} on task {self.task!r}"
            + ("" if self.k is None else f" at k={self.k:g}")
        )

    def target_k(self) -> float:
        base = self.base()
        if self.k is not None:
            return float(self.k)
        return float(base.k) if base.k is not None else 1.0


def objective(spec: TuneSpec, trial) -> float:
    """Train ``spec.seeds`` seeds with the trial's suggestions; the mean over seeds of the
    validation curve's E_k (its last point, or its area)."""
    import optuna

    from robench.api import make_task
    from robench.evaluate import ValidationCurve
    from robench.method import make_method
    from robench.plugins import ensure_loaded
    from robench.ppo.config import PPOConfig
    from robench.ppo.trainer import train
    from robench.registry import methods
    from robench.trial import CurveConfig, EvalConfig, single_threaded

    base = spec.base()
    ensure_loaded(base.spec.plugins)  # a worker process of the study loads the suite's plugins
    task = make_task(spec.task)
    cls = methods.get(spec.method)
    searched = {} if spec.space else cls.search_space(trial, task)
    method_values = {**base.spec.method_config, **searched}
    ppo_values = {**base.spec.ppo, **ppo_search_space(trial, spec.space)}
    from robench.budget import Budget

    budget = Budget("env_steps", spec.budget_env_steps) if spec.budget_env_steps else base.budget
    k = spec.target_k()
    if cls.uses_k:
        method_values["k"] = k
    config = PPOConfig.from_dict(ppo_values)
    evaluation = EvalConfig(
        seed=spec.validation_seed,
        curve=CurveConfig(every=1.0 / CHECKPOINTS, size=spec.validation_size),
    )
    trial.set_user_attr("method_config", method_values)
    trial.set_user_attr("method_search", searched)
    trial.set_user_attr("pid", os.getpid())
    trial.set_user_attr("ppo", ppo_values)
    trial.set_user_attr("objective", spec.objective)
    scores = []
    for s in range(spec.seeds):
        curve = ValidationCurve(task, evaluation, config.num_envs)
        values: list[float] = []

        def observe(policy, progress, steps, iterations, s=s, curve=curve, values=values):
            before = curve.measured
            curve.observe(policy, progress, steps, iterations)
            if curve.measured == before:
                return
            last = max(r["point"] for r in curve.rows)
            returns = np.array([r["return"] for r in curve.rows if r["point"] == last])
            value = metrics.uor(returns, k)
            while len(values) <= last:  # a long iteration may pass several points at once
                values.append(value)
                # intermediate value: the objective so far; step = seed × CHECKPOINTS + point
                so_far = value if spec.objective == "final" else float(np.mean(values))
                trial.report(so_far, s * CHECKPOINTS + len(values) - 1)
                if trial.should_prune():
                    raise optuna.TrialPruned()

        with single_threaded():
            train(
                task,
                make_method(spec.method, method_values),
                config,
                budget,
                TUNE_SEED_OFFSET + s,
                report_k=k,
                observer=observe,
            )
        scores.append(values[-1] if spec.objective == "final" else float(np.mean(values)))
        trial.set_user_attr("seed_scores", scores)
    return float(np.mean(scores))


class _Recorder:
    """Stands in for an Optuna trial to write down a search space: each ``suggest_*`` call's
    name and range, answered with the range's low end."""

    def __init__(self) -> None:
        self.space: dict[str, str] = {}

    def suggest_float(self, name, low, high, *, log=False, step=None):
        self.space[name] = f"float [{low:g}, {high:g}]" + (" log" if log else "")
        return low

    def suggest_int(self, name, low, high, *, log=False, step=1):
        self.space[name] = f"int [{low}, {high}]" + (" log" if log else "")
        return low

    def suggest_categorical(self, name, choices):
        self.space[name] = f"one of {list(choices)}"
        return choices[0]


def protocol(spec: TuneSpec) -> dict[str, Any]:
    """What a study's values measure, recorded in the study: trials of two protocols are not
    comparable, so a resume must match it (:func:`protocol_mismatch`). The budget, the
    training seeds, the objective, its metric and k, the validation set, the fingerprints of
    the suite's settings for this method and task and of the method's code version, and the
    search space."""
    import hashlib
    import json

    from robench.api import make_task
    from robench.registry import methods

    base = spec.base()
    budget = (
        {"env_steps": int(spec.budget_env_steps)}
        if spec.budget_env_steps
        else {base.budget.unit: int(base.budget.amount)}
    )
    settings = {k: v for k, v in base.spec.to_dict().items() if k not in ("seed", "budget")}
    settings.pop("method_config", None)
    settings["method_config"] = {
        k: v for k, v in base.spec.method_config.items() if k != "k"
    }  # the searched keys are overwritten by each trial; the rest is the suite's
    digest = hashlib.sha256(json.dumps(settings, sort_keys=True, default=str).encode())
    cls = methods.get(spec.method)
    recorder = _Recorder()
    if not spec.space:
        cls.search_space(recorder, make_task(spec.task))
    ppo_search_space(recorder, spec.space)
    k = spec.target_k()
    return {
        "budget": budget,
        "seeds": int(spec.seeds),
        "objective": spec.objective,
        "metric": f"E{k:g}",
        "validation": {"size": int(spec.validation_size), "seed": int(spec.validation_seed)},
        "suite": digest.hexdigest()[:16],
        "method": f"{spec.method} v{cls.version}",
        "search_space": recorder.space,
    }


PROTOCOL_WORDS = {
    "budget": "budget",
    "seeds": "--seeds",
    "objective": "--objective",
    "metric": "objective metric (--k)",
    "validation": "validation set",
    "suite": "suite settings (fingerprint)",
    "method": "method version",
    "search_space": "search space",
}


def protocol_mismatch(study_name: str, recorded: dict, wanted: dict) -> str | None:
    """One line naming how ``wanted`` differs from the study's ``recorded`` protocol, with
    the way out; None when they agree."""
    differ = [k for k in PROTOCOL_WORDS if recorded.get(k) != wanted.get(k)]
    if not differ:
        return None

    def show(v):
        if isinstance(v, dict) and set(v) <= {"env_steps", "iterations", "episodes"}:
            return ", ".join(f"{n:,} {unit.replace('_', ' ')}" for unit, n in v.items())
        return str(v)

    parts = [
        f"{PROTOCOL_WORDS[k]} {show(recorded.get(k))} there, {show(wanted.get(k))} here"
        for k in differ
    ]
    return (
        f"study {study_name!r} measured something else: {'; '.join(parts)}. Its values and "
        "this run's would not be comparable: give this run another --study name, or resume "
        "with the study's settings"
    )


def make_storage(url: str | None, results: str | Path, study: str):
    """An Optuna storage: a URL (``sqlite:///…``, ``postgresql://…``, ``mysql://…``),
    ``journal:///path/to/file.log`` for a journal file, or None for
    ``sqlite:///<results>/tuning/optuna.db``."""
    import optuna

    if url is None:
        path = Path(results) / "tuning" / "optuna.db"
        path.parent.mkdir(parents=True, exist_ok=True)
        url = f"sqlite:///{path}"
    if url.startswith("journal://"):
        from optuna.storages import JournalStorage
        from optuna.storages.journal import JournalFileBackend

        return JournalStorage(JournalFileBackend(url.removeprefix("journal://")))
    return optuna.storages.RDBStorage(
        url, engine_kwargs={"connect_args": {"timeout": 60}} if url.startswith("sqlite") else {}
    )


def storage_problem(url: str | None, results: str | Path, study: str) -> str | None:
    """Why the storage cannot be opened, in one phrase (an unknown scheme, a database file that
    cannot be created), or None: checked before the first trial, so that a mistake is one line
    and not a traceback after minutes of training."""
    try:
        storage = make_storage(url, results, study)
    except Exception as exc:  # SQLAlchemy's and Optuna's errors, whatever their class
        said = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        said = said.split(" (Background on this error")[0]
        return f"Optuna cannot open it ({said})"
    with contextlib.suppress(Exception):
        storage.get_all_studies()  # a database that opened lazily fails here
        return None
    return "Optuna cannot read it"


def _sampler(name: str, seed: int):
    """A sampler whose random draws are seeded per trial, from ``seed`` and the trial's number
    in the study (which the storage hands out once): a resumed study's new trials, and the
    trials of processes sharing one storage with the same ``seed``, draw other parameters
    than the trials before them, while the same study made afresh draws the same ones."""
    import optuna

    if name not in ("tpe", "random"):
        raise ValueError(f"unknown sampler {name!r}; choose tpe or random")
    base = optuna.samplers.TPESampler if name == "tpe" else optuna.samplers.RandomSampler

    class PerTrialSeeded(base):  # type: ignore[misc, valid-type]
        def before_trial(self, study, trial) -> None:
            first, second = np.random.SeedSequence([int(seed), int(trial.number)]).generate_state(2)
            self._rng.rng.seed(int(first))
            if hasattr(self, "_random_sampler"):  # TPE's random start
                self._random_sampler._rng.rng.seed(int(second))
            super().before_trial(study, trial)

    if name == "tpe":
        # constant liar: a trial running in another process counts as a poor one, so that
        # parallel workers do not all try the same promising point
        return PerTrialSeeded(seed=seed, n_startup_trials=5, constant_liar=True)
    return PerTrialSeeded(seed=seed)


def _pruner(pruner):
    import optuna

    if pruner is None or pruner == "none":
        return optuna.pruners.NopPruner()
    if pruner == "median":
        return optuna.pruners.MedianPruner(n_startup_trials=2, n_warmup_steps=1)
    if isinstance(pruner, str):
        raise ValueError(f"unknown pruner {pruner!r}; choose median or none")
    return pruner  # an optuna pruner object (API use)


def _optimize(
    spec_dict: dict, storage_url, results, study_name, n_trials, sampler, seed, pruner
) -> None:
    """One worker: load the shared study and run ``n_trials`` trials of it."""
    import optuna

    from robench.study.suite import load_suite

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    suite = load_suite(spec_dict.pop("suite_path"))
    spec = TuneSpec(suite=suite, **spec_dict)
    study = optuna.load_study(
        study_name=study_name,
        storage=make_storage(storage_url, results, study_name),
        sampler=_sampler(sampler, seed),
        pruner=_pruner(pruner),
    )
    study.optimize(lambda t: objective(spec, t), n_trials=n_trials, catch=())


def run_study(
    spec: TuneSpec,
    *,
    trials: int,
    results: str | Path = "results",
    storage: str | None = None,
    study_name: str | None = None,
    workers: int = 1,
    sampler: str = "tpe",
    pruner: Any = "median",
    seed: int = 0,
    on_trial: Callable[[Any], None] | None = None,
):
    """Create or resume a study and run ``trials`` more trials of it, in ``workers`` processes.

    A resumed study must measure what it measured before (:func:`protocol`, recorded in the
    study when it is made): another budget, other seeds, another objective, suite settings,
    method version or search space is refused with a ``ValueError`` naming the difference.
    ``on_trial(frozen_trial)`` is called for each trial of this run as it finishes (from the
    worker processes' storage, polled, when ``workers`` > 1).

    Returns:
        The Optuna study (all its trials, old and new).
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if trials < 1 or workers < 1:
        raise ValueError("--trials and --workers must be >= 1")
    spec.base()  # fails early if the suite has no such trial
    name = study_name or f"{spec.suite.name}-{spec.method}-{spec.task}"
    wanted = protocol(spec)
    study = optuna.create_study(
        study_name=name,
        storage=make_storage(storage, results, name),
        direction="maximize",
        load_if_exists=True,
        sampler=_sampler(sampler, seed),
        pruner=_pruner(pruner),
    )
    recorded = study.user_attrs.get("protocol")
    if recorded is None and study.trials:
        raise ValueError(
            f"study {name!r} has {plural(len(study.trials), 'trial')} made before robench "
            "recorded what a study measures (its budget, seeds and objective), so a resume "
            "cannot be checked against them: give this run another --study name"
        )
    if recorded is not None:
        mismatch = protocol_mismatch(name, recorded, wanted)
        if mismatch:
            raise ValueError(mismatch)
    else:
        study.set_user_attr("protocol", wanted)
    study.set_user_attr("target", f"E{spec.target_k():g} on the validation set")
    known = {t.number for t in study.trials}
    if workers == 1:
        callbacks = [] if on_trial is None else [lambda _s, t: on_trial(t)]
        study.optimize(lambda t: objective(spec, t), n_trials=trials, catch=(), callbacks=callbacks)
        return study
    if spec.suite.path is None:
        raise ValueError("parallel tuning needs a suite loaded from a file")
    shares = [trials // workers + (1 if i < trials % workers else 0) for i in range(workers)]
    fields = {f.name: getattr(spec, f.name) for f in dataclasses.fields(spec) if f.name != "suite"}
    fields["suite_path"] = str(spec.suite.path)
    ctx = mp.get_context("spawn")
    procs = [
        ctx.Process(
            target=_optimize,
            args=(dict(fields), storage, str(results), name, n, sampler, seed + 1 + i, pruner),
        )
        for i, n in enumerate(shares)
        if n > 0
    ]
    for p in procs:
        p.start()
    told = set(known)
    while any(p.is_alive() for p in procs):
        for p in procs:
            p.join(timeout=2.0)
        if on_trial is not None:
            told |= _tell_finished(study, told, on_trial)
    if on_trial is not None:
        _tell_finished(study, told, on_trial)
    failed = [p.exitcode for p in procs if p.exitcode != 0]
    if failed:
        raise RuntimeError(f"{plural(len(failed), 'tuning worker')} failed (exit codes {failed})")
    return optuna.load_study(study_name=name, storage=make_storage(storage, results, name))


def _tell_finished(study, told: set[int], on_trial) -> set[int]:
    """Call ``on_trial`` for each finished trial of ``study`` not in ``told``; their numbers."""
    import optuna

    new = set()
    finished = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED,
                optuna.trial.TrialState.FAIL)  # fmt: skip
    for t in sorted(study.get_trials(deepcopy=False), key=lambda t: t.number):
        if t.number not in told and t.state in finished:
            on_trial(t)
            new.add(t.number)
    return new


def estimate_seconds(spec: TuneSpec, trials: int, workers: int) -> tuple[float, bool]:
    """Wall seconds of ``trials`` trials of a study on ``workers`` workers here, every trial
    run to its end (pruning only shortens it), from the calibration ``robench check`` uses;
    and whether the calibration was measured now."""
    from robench.study.estimate import calibrate, cost_settings

    base = spec.base()
    cal, now = calibrate(spec.task, cost_settings(base))
    steps = spec.budget_env_steps or base.budget.amount
    if base.budget.unit != "env_steps" and not spec.budget_env_steps:
        from robench.study.estimate import trial_steps

        steps = trial_steps(base)[0]
    from robench.spec import resolve

    validation = CHECKPOINTS * spec.validation_size * resolve(base).task.max_episode_steps
    per_seed = steps / cal.train_steps_per_s + validation / cal.eval_steps_per_s
    per_trial = spec.seeds * per_seed
    rounds = -(-trials // max(1, min(workers, os.cpu_count() or 1)))
    return rounds * per_trial, now


def best_values(study) -> tuple[dict[str, Any], dict[str, Any]]:
    """The best trial's method settings and PPO settings."""
    best = study.best_trial
    return dict(best.user_attrs["method_config"]), dict(best.user_attrs["ppo"])


def default_overlay(spec: TuneSpec, results: str | Path) -> Path:
    """``RESULTS/tuning/<method>-<task>.yaml``: beside the study's storage, in the results
    folder that git ignores (an overlay is a result until a suite is meant to include it)."""
    return Path(results) / "tuning" / f"{spec.method}-{spec.task}.yaml"


def write_overlay(study, spec: TuneSpec, path: str | Path | None = None) -> Path:
    """Write the overlay (``path``, default :func:`default_overlay` under ``results``): an
    ``overrides`` entry with the best values, which a suite pulls in with ``include:``."""
    _, ppo = best_values(study)
    searched = {key.removeprefix("ppo.") for key in study.best_trial.params}
    tuned_method = dict(study.best_trial.user_attrs["method_search"])
    tuned_ppo = {k: v for k, v in ppo.items() if k in searched}
    overlay = {
        "overrides": [
            {"method": spec.method, "task": spec.task, "config": tuned_method, "ppo": tuned_ppo}
        ],
    }
    path = Path(path) if path else default_overlay(spec, "results")
    path.parent.mkdir(parents=True, exist_ok=True)
    target = study.user_attrs.get("target", "objective")
    header = (
        f"# Tuned by `robench tune` (study {study.study_name}, {len(study.trials)} trials):\n"
        f"# best {target} = {study.best_value:.4g}.\n"
        f"# Pull it into a suite with include: [{path.parent.name}/{path.name}]\n"
    )
    path.write_text(header + yaml.safe_dump(overlay, sort_keys=False))
    return path
