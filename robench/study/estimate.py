"""How long a suite will take, before it runs: ``robench check SUITE --workers N``.

A trial's time is its training env steps at the training rate of its task (rollout and PPO
update together, at the suite's PPO settings) plus its evaluation env steps at the evaluation
rate (policy inference only): the test sets, the heat-map grid and the held-out curve. Both
rates come from a **calibration**: a short real trial per task and PPO setting (three
iterations of DR-G training and a small test set, a few seconds), measured once per machine
and cached in
``~/.cache/robench/calibration.json`` (``ROBENCH_CACHE_DIR`` moves it; ``--recalibrate``
measures again).

The trials are then placed on ``N`` workers longest first (each on the worker that frees up
first, as the runner's queue does). On this machine at most one worker per core runs at
once, so more workers than cores shorten nothing; on a cluster each worker is assumed to be
as fast as one core here.

The training rate is that of the calibration's second and third iterations: its set-up and
first iteration (building the envs, the first update, warming caches) cost a long trial next
to nothing, and counted in a calibration of two iterations they made the rate 1.4–1.8 times
too slow (measured back to back on Half Cheetah, 2 busy cores: the old calibration
8,455 env steps/s against 12,171 for a 200k-step trial of 100-block DB-UOR iterations; this
one 12,922–13,045 against 13,443). What remains is a cost per iteration that a calibration's
8,000-step iterations pay more often than a trial's larger ones: a few per cent long.

What the figures assume, and which way they err:
- every episode runs to the step limit (a robot that falls early has shorter episodes: an
  iteration or episode budget then takes fewer steps than estimated, and evaluation too);
- the calibration ran one worker on a machine as busy as it was then; with every core busy a
  worker is slower (measured here: see ``docs/cluster.md``), so "here" leans short when the
  calibration ran on a quiet machine.
"""

from __future__ import annotations

import hashlib
import heapq
import json
import os
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "Calibration",
    "Estimate",
    "cache_path",
    "calibrate",
    "cost_settings",
    "estimate_suite",
    "format_duration",
    "makespan",
    "steady_rate",
    "trial_steps",
]

CALIBRATION_STEPS = 8192
"""Env steps per calibration iteration the PPO settings are sized for (minibatches of at most
half of it)."""
CALIBRATION_ITERATIONS = 3
"""Iterations of a calibration's training; the first is left out of the rate."""
CALIBRATION_PROTOCOL = 2
"""Part of the cache key: 2 measures the rate after the first iteration (1, the old protocol,
over the whole of two), so that a cache of the old, slower figures is measured again."""
CALIBRATION_TEST_SIZE = 8
"""Test environments of a calibration's evaluation."""


@dataclass
class Calibration:
    """The measured rates of one task at one PPO setting on this machine."""

    task: str
    train_steps_per_s: float
    """Env steps per second of training: rollout and PPO update."""
    eval_steps_per_s: float
    """Env steps per second of evaluation: the policy's mean action, no update."""
    measured: str
    """When (UTC, ISO 8601)."""
    seconds: float
    """How long the calibration took."""
    load: float = 0.0
    """The machine's load average (1 minute) when it started: other work then slows the
    rates (``robench check`` says so when it exceeded half the cores)."""

    def busy(self, cores: int) -> bool:
        """True when other work shared the machine while this was measured."""
        return self.load > 0.5 * cores


def cache_path() -> Path:
    """Where calibrations are kept: ``$ROBENCH_CACHE_DIR`` or ``~/.cache/robench``."""
    root = os.environ.get("ROBENCH_CACHE_DIR") or Path.home() / ".cache" / "robench"
    return Path(root) / "calibration.json"


def _machine() -> str:
    """This machine, as far as speed goes: host, processor and core count."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.node()} | {cpu} | {os.cpu_count()} cores"


def _key(task: str, ppo: dict[str, Any]) -> str:
    from robench.versions import CORE_VERSION

    text = json.dumps(
        {
            "machine": _machine(),
            "core": CORE_VERSION,
            "task": task,
            "ppo": ppo,
            "protocol": CALIBRATION_PROTOCOL,
        },
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


COST_FIELDS = (
    "hidden_sizes",
    "activation",
    "network_dtype",
    "recompute_advantages",
    "n_epochs",
    "target_kl",
    "normalize_obs",
    "num_envs",
    "stepping",
)
"""The PPO settings that change how long an env step takes to train (the learning rates,
discount and loss coefficients do not, so the paper's per-task rates share a calibration)."""


def cost_settings(trial) -> dict[str, Any]:
    """The PPO settings a calibration of ``trial`` (:class:`robench.spec.Trial`, or a spec to
    resolve) trains with: its :data:`COST_FIELDS`, and iterations of 4096 steps in minibatches
    of the size the trial's own iterations have (a full batch, or ``n_minibatches`` of them,
    capped at 4096), since a minibatch's fixed cost is most of a small one's."""
    from robench.spec import resolve
    from robench.study.check import iteration_row

    trial = resolve(trial)
    config = trial.ppo
    samples = iteration_row(trial).env_steps_per_iteration
    if config.n_minibatches > 0:
        size = -(-samples // config.n_minibatches)
    elif config.minibatch_size == 0:
        size = samples
    else:
        size = min(config.minibatch_size, samples)
    chosen = {name: getattr(config, name) for name in COST_FIELDS}
    chosen["hidden_sizes"] = list(chosen["hidden_sizes"])
    half = CALIBRATION_STEPS // 2
    return {**chosen, "steps_per_iteration": half, "minibatch_size": min(size, half)}


def _calibration_spec(task: str, ppo: dict[str, Any]):
    """A short DR-G trial of ``task`` with the PPO settings ``ppo`` (:func:`cost_settings`)."""
    from robench.budget import Budget
    from robench.trial import EvalConfig, TrialSpec

    return TrialSpec(
        method="dr-g",
        task=task,
        seed=0,
        budget=Budget("iterations", CALIBRATION_ITERATIONS),
        ppo=dict(ppo),
        evaluation=EvalConfig(
            test_size=CALIBRATION_TEST_SIZE, grid_cells=0, test_sets=("in-range",)
        ),
    )


def _measure(task: str, ppo: dict[str, Any]) -> Calibration:
    from robench.trial import run_trial

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0
    t0 = time.perf_counter()
    result = run_trial(_calibration_spec(task, ppo))
    info = result.info
    eval_steps = int(result.eval["length"].sum())
    return Calibration(
        task=task,
        train_steps_per_s=steady_rate(result.curve),
        eval_steps_per_s=eval_steps / max(info["eval_seconds"], 1e-9),
        measured=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        seconds=time.perf_counter() - t0,
        load=load,
    )


def steady_rate(curve) -> float:
    """Env steps per second of training after the first iteration, from a curve's
    ``env_steps`` and ``wall_s`` (seconds since training began, at each iteration's end):
    ``(steps_last - steps_first) / (wall_last - wall_first)``; the whole curve's rate when it
    has one iteration."""
    steps, wall = curve["env_steps"].to_numpy(float), curve["wall_s"].to_numpy(float)
    if len(steps) < 2 or wall[-1] <= wall[0]:
        return float(steps[-1] / max(wall[-1], 1e-9))
    return float((steps[-1] - steps[0]) / (wall[-1] - wall[0]))


def calibrate(
    task: str,
    ppo: dict[str, Any],
    *,
    refresh: bool = False,
    measure: Callable[[str, dict[str, Any]], Calibration] = _measure,
    on_measure: Callable[[str], None] | None = None,
) -> tuple[Calibration, bool]:
    """The rates of ``task`` at PPO settings ``ppo`` on this machine, from the cache when it
    has them (same machine, core version, task and settings), else measured and cached.

    Returns:
        ``(calibration, measured_now)``.
    """
    path = cache_path()
    try:
        cache = json.loads(path.read_text())
    except (OSError, ValueError):
        cache = {}  # none yet, or unreadable: measure again
    key = _key(task, ppo)
    if not refresh and key in cache:
        try:
            return Calibration(**cache[key]), False
        except TypeError:
            pass  # a cache from another robench: measure again
    if on_measure is not None:
        on_measure(task)
    cal = measure(task, ppo)
    cache[key] = asdict(cal)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(cache, indent=1, sort_keys=True))
    tmp.replace(path)
    return cal, True


def trial_steps(trial) -> tuple[int, int]:
    """``(training, evaluation)`` env steps of a trial (or a spec to resolve), every episode
    at the step limit."""
    from robench.spec import resolve
    from robench.study.check import iteration_row

    trial = resolve(trial)
    task = trial.task
    length = task.max_episode_steps
    ev = trial.evaluation
    envs = len(ev.test_sets) * ev.test_size * ev.episodes
    if ev.grid_cells > 0:
        envs += ev.grid_cells**task.space.dim * ev.grid_per_cell
    if ev.curve is not None:
        envs += len(ev.curve.shares) * ev.curve.size * ev.episodes
    return iteration_row(trial).total_env_steps, envs * length


def makespan(durations: Sequence[float], workers: int) -> float:
    """Wall time of ``durations`` on ``workers`` workers, longest first, each to the worker
    that frees up first (the greedy LPT schedule)."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    free = [0.0] * min(workers, max(1, len(durations)))
    for d in sorted(durations, reverse=True):
        heapq.heappush(free, heapq.heappop(free) + d)
    return max(free) if durations else 0.0


@dataclass
class Estimate:
    """A suite's estimated wall times."""

    trial_seconds: list[float]
    """Each trial's estimated time on one worker, in the suite's order."""
    calibrations: list[Calibration]
    measured_now: int
    """Calibrations measured by this call (the rest came from the cache)."""
    cores: int

    @property
    def total_seconds(self) -> float:
        """Worker-seconds of the whole suite."""
        return sum(self.trial_seconds)

    def wall_seconds(self, workers: int, here: bool) -> float:
        """Wall time on ``workers`` workers; ``here``: on this machine, at most one running
        per core."""
        return makespan(self.trial_seconds, min(workers, self.cores) if here else workers)


def estimate_suite(
    trials: Sequence,
    *,
    refresh: bool = False,
    measure: Callable[[str, dict[str, Any]], Calibration] = _measure,
    on_calibrate: Callable[[str, str], None] | None = None,
) -> Estimate:
    """Calibrate each (task, PPO setting) of ``trials`` (from the cache where it can) and
    estimate each trial's time on one worker. ``on_calibrate(task, detail)`` is called before
    each measurement (a progress line); ``detail`` names the settings that set this
    calibration apart from the task's others (``"minibatch_size 782"``), "" when the task
    has one."""
    from robench.spec import resolve

    trials = [resolve(t) for t in trials]
    rates: dict[tuple[str, str], Calibration] = {}
    measured = 0
    seconds = []
    settings = [cost_settings(spec) for spec in trials]
    details = _details(trials, settings)
    for trial, ppo in zip(trials, settings, strict=True):
        key = (trial.spec.task, json.dumps(ppo, sort_keys=True))
        if key not in rates:
            detail = details[key]
            rates[key], now = calibrate(
                trial.spec.task,
                ppo,
                refresh=refresh,
                measure=measure,
                on_measure=None
                if on_calibrate is None
                else lambda t, detail=detail: on_calibrate(t, detail),
            )
            measured += now
        cal = rates[key]
        train, evaluation = trial_steps(trial)
        seconds.append(train / cal.train_steps_per_s + evaluation / cal.eval_steps_per_s)
    return Estimate(seconds, list(rates.values()), measured, os.cpu_count() or 1)


def _details(trials: Sequence, settings: list[dict[str, Any]]) -> dict[tuple[str, str], str]:
    """Per (task, settings) key: the settings in which it differs from the task's others."""
    by_task: dict[str, dict[str, dict[str, Any]]] = {}
    for trial, ppo in zip(trials, settings, strict=True):
        by_task.setdefault(trial.spec.task, {})[json.dumps(ppo, sort_keys=True)] = ppo
    out = {}
    for task, variants in by_task.items():
        for text, ppo in variants.items():
            differ = [
                name
                for name in ppo
                if any(other.get(name) != ppo[name] for other in variants.values())
            ]
            out[(task, text)] = ", ".join(f"{name} {ppo[name]}" for name in differ)
    return out


def format_duration(seconds: float) -> str:
    """``≈``-style rounding: 45 s, 12 min, 3.4 h, 65 h, 4.2 days."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.0f} min"
    hours = seconds / 3600
    if hours < 10:
        return f"{hours:.1f} h"
    if hours < 72:
        return f"{hours:.0f} h"
    return f"{hours / 24:.1f} days"
