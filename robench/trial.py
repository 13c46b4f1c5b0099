"""One trial end to end: train a method on a task with a seed, evaluate it, write its files.

A trial is the unit a suite runs. Its id is a short hash of its resolved spec (method and its
resolved config, task id with version, seed, budget, PPO and evaluation settings), so the same
spec always lands in the same place and a changed one never overwrites another's results.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
import platform
import socket
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import pandas as pd

from robench import metrics
from robench.budget import Budget
from robench.record import record_text
from robench.task import IN_RANGE
from robench.versions import CORE_VERSION, Versions

__all__ = [
    "EvalConfig",
    "TrialResult",
    "TrialSpec",
    "folder_problem",
    "provenance",
    "run_trial",
    "write_atomic",
]

# The metrics every trial.json summarises (the paper's tables), from eval.csv.
SUMMARY_KS = (0, 1, 21)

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
        from robench._typing import coerce

        for f in dataclasses.fields(self):
            try:
                setattr(self, f.name, coerce(f.name, str(f.type), getattr(self, f.name)))
            except ValueError as exc:
                raise ValueError(f"evaluation.curve.{exc}") from None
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
        from robench._typing import coerce, short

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
        for f in dataclasses.fields(self):
            if f.name == "curve":
                continue
            try:
                setattr(self, f.name, coerce(f.name, str(f.type), getattr(self, f.name)))
            except ValueError as exc:
                raise ValueError(f"evaluation.{exc}") from None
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

    def resolve(self) -> dict[str, Any]:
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

    def resolve(self) -> dict[str, Any]:
        """The canonical, fully resolved spec (defaults filled in, task version included)."""
        from robench.api import make_task
        from robench.method import make_method
        from robench.plugins import ensure_loaded
        from robench.ppo.config import PPOConfig

        ensure_loaded(self.plugins)
        task = make_task(self.task)
        method = make_method(self.method, self.method_config)
        self.evaluation.check_task(task)
        resolved: dict[str, Any] = {
            "method": self.method,
            "method_config": dataclasses.asdict(method.config),
            "task": task.id,
            "seed": int(self.seed),
            "budget": self.budget.to_dict(),
            "ppo": PPOConfig.from_dict(dict(self.ppo)).to_dict(),
            "evaluation": self.evaluation.resolve(),
            "report_k": float(self.report_k),
        }
        if self.plugins:  # a changed plugin is a new trial
            resolved["plugins"] = [{"name": p["name"], "sha256": p["sha256"]} for p in self.plugins]
        in_id = _versions(method, task).in_id()
        if in_id:  # a bumped core or method version is a new trial; version 0 keeps old ids
            resolved["versions"] = in_id
        return resolved

    def versions(self) -> Versions:
        """The declared versions this spec runs under (:mod:`robench.versions`)."""
        from robench.api import make_task
        from robench.method import make_method
        from robench.plugins import ensure_loaded

        ensure_loaded(self.plugins)
        return _versions(make_method(self.method, self.method_config), make_task(self.task))

    @property
    def k(self) -> float | None:
        """The method's preference degree, or None for a baseline."""
        from robench.method import make_method
        from robench.plugins import ensure_loaded

        ensure_loaded(self.plugins)
        return make_method(self.method, self.method_config).k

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

    def trial_id(self) -> str:
        """12 hex digits of the SHA-256 of the canonical JSON of :meth:`resolve`."""
        canonical = json.dumps(self.resolve(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode()).hexdigest()[:12]


VALIDATION_KEYS = ("validation_E0", "validation_E1", "validation_worst10")
"""What a curve row carries when its iteration measured a held-out point (with
``validation_env_steps``): the point's E_0, E_1 and worst 10%, so that a tracker shows the
held-out curve as training goes (issue 37: TensorBoard got it at the end only)."""


def _with_validation(curve, callback: Callable[[dict[str, Any]], None] | None):
    """A training callback and an observer for :func:`robench.ppo.trainer.train`: each
    iteration's row is held until the observer has run (right after it, in the same
    iteration), then passed on, with the held-out point's metrics when one was measured. The
    curve itself, the training and its numbers are untouched."""
    pending: list[dict[str, Any]] = []

    def hold(row: dict[str, Any]) -> None:
        pending.append(row)

    def observe(policy, progress: float, env_steps: int, iterations: int) -> None:
        before = curve.measured
        curve.observe(policy, progress, env_steps, iterations)
        row = pending.pop() if pending else None
        if row is None or callback is None:
            return
        if curve.measured > before:
            import numpy as np

            returns = np.array([r["return"] for r in curve.rows if r["point"] >= before])
            row = {
                **row,
                "validation_env_steps": int(env_steps),
                "validation_E0": metrics.uor(returns, 0.0),
                "validation_E1": metrics.uor(returns, 1.0),
                "validation_worst10": metrics.worst_fraction(returns, 0.1),
            }
        callback(row)

    return hold, observe


def _versions(method, task) -> Versions:
    return Versions(core=CORE_VERSION, method=int(type(method).version), task=int(task.version))


@dataclass
class TrialResult:
    """What a trial produces (the files of its result folder)."""

    spec: TrialSpec
    trial_id: str
    curve: pd.DataFrame
    eval: pd.DataFrame
    grid: pd.DataFrame | None
    policy: Any
    info: dict[str, Any]
    validation: pd.DataFrame | None = None
    """The held-out curve (``validation.csv``): one row per point and validation episode."""


def _git_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            cwd=Path(__file__).resolve().parent,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


_SOURCE_HASH: list[str] = []


# What does not compute a trial's numbers: the study, report and CLI layers above the trial
# core, and the core's modules that only read or hand on results. Left out of the source hash,
# so that a change to them keeps every running trial's checkpoint.
PRESENTATION_PACKAGES = frozenset({"study", "report", "cli"})
PRESENTATION_MODULES = frozenset({"aggregate.py", "api.py", "export.py", "record.py", "testing.py"})


def source_hash() -> str:
    """12 hex digits of the SHA-256 of the robench source that computes results (the core, the
    methods and the tasks; not :data:`PRESENTATION_MODULES`). Provenance beside the git commit,
    and the key of a checkpoint (resuming under other bytes is refused, to be safe). It never
    makes a stored result stale: the declared versions (:mod:`robench.versions`) do that.
    Computed once per process."""
    if not _SOURCE_HASH:
        h = hashlib.sha256()
        for name, path in source_files():
            h.update(name.encode() + b"\0" + path.read_bytes())
        _SOURCE_HASH.append(h.hexdigest()[:12])
    return _SOURCE_HASH[0]


def source_files() -> list[tuple[str, Path]]:
    """The source files :func:`source_hash` hashes, as (name within its package, path)."""
    import robench

    core = Path(robench.__file__).resolve().parent
    roots = [core]
    for sub in ("methods", "tasks"):
        try:
            module = __import__(f"robench.{sub}", fromlist=["_"])
            roots.append(Path(module.__file__).resolve().parent)
        except ImportError:  # pragma: no cover - always installed together
            pass
    files = []
    for root in dict.fromkeys(roots):
        for f in sorted(root.rglob("*.py")):
            name = f.relative_to(root).as_posix()
            if root == core and (
                name in PRESENTATION_MODULES or name.split("/")[0] in PRESENTATION_PACKAGES
            ):
                continue
            files.append((name, f))
    return files


def provenance() -> dict[str, Any]:
    """Package versions, git commit, date and host of this run."""
    from importlib.metadata import PackageNotFoundError, version

    versions = {}
    for pkg in ("robench", "numpy", "scipy", "gymnasium", "mujoco", "pandas"):
        try:
            versions[pkg] = version(pkg)
        except PackageNotFoundError:
            versions[pkg] = None
    return {
        "versions": versions,
        "python": platform.python_version(),
        "git_commit": _git_commit(),
        "source_hash": source_hash(),
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "host": socket.gethostname(),
        "platform": platform.platform(),
    }


def summarize(returns, ks=SUMMARY_KS) -> dict[str, float]:
    """E_k for each k and the worst-10% of a set of test returns."""
    out = {f"E{k:g}": metrics.uor(returns, k) for k in ks}
    out["worst10"] = metrics.worst_fraction(returns, 0.1)
    return out


def run_trial(
    spec: TrialSpec,
    callback: Callable[[dict[str, Any]], None] | None = None,
    *,
    on_checkpoint: Callable[[bytes], None] | None = None,
    checkpoint_every_s: float = 300.0,
    resume: bytes | None = None,
) -> TrialResult:
    """Train, evaluate on every test set and on the heat-map grid, and collect provenance.

    ``eval.csv`` gets one row per test episode with its ``test_set``; ``trial.json`` a summary
    per set (``test_sets``) and, as before, the in-range one as ``test``.

    Args:
        spec: The trial.
        callback: Receives each training iteration's curve row (progress display).
        on_checkpoint: Receives the serialised training state (:mod:`robench.ppo.checkpoint`)
            every ``checkpoint_every_s`` seconds, at an iteration boundary.
        checkpoint_every_s: Seconds between checkpoints (0: every iteration).
        resume: A checkpoint of this trial by this code to continue from; the result is the
            same as the uninterrupted trial's. Raises ``CheckpointError`` for any other.

    Returns:
        The :class:`TrialResult`; nothing is written (see :func:`write_trial`).
    """
    from robench.api import make_task
    from robench.evaluate import ValidationCurve, evaluate, evaluate_grid, test_set_params
    from robench.method import make_method
    from robench.ppo import checkpoint as ckpt
    from robench.ppo.config import PPOConfig
    from robench.ppo.trainer import train

    resolved = spec.resolve()
    trial_id = spec.trial_id()
    state = None if resume is None else ckpt.loads(resume, trial_id, source_hash())
    task = make_task(spec.task)
    method = make_method(spec.method, spec.method_config)
    config = PPOConfig.from_dict(dict(spec.ppo))
    ev = spec.evaluation
    curve = None if ev.curve is None else ValidationCurve(task, ev, config.num_envs)
    if curve is not None and state is not None:
        curve.restore(state["meta"].get("validation", []))

    def save(training_state: dict[str, Any]) -> None:
        meta = {**training_state["meta"], "trial_id": trial_id, "source_hash": source_hash()}
        if curve is not None:
            meta["validation"] = curve.rows
        on_checkpoint(ckpt.dumps({**training_state, "meta": meta}))

    train_callback, observer = callback, None
    if curve is not None:
        train_callback, observer = _with_validation(curve, callback)

    with single_threaded():
        t0 = time.perf_counter()
        result = train(
            task,
            method,
            config,
            spec.budget,
            spec.seed,
            report_k=spec.report_k,
            callback=train_callback,
            checkpoint=save if on_checkpoint is not None else None,
            checkpoint_every_s=checkpoint_every_s,
            resume=state,
            observer=observer,
        )
        train_s = time.perf_counter() - t0
        frames = []
        for name in ev.test_sets:
            # every set's episodes start from the same seeded states: only the params differ
            frame = evaluate(
                result.policy,
                task,
                test_set_params(task, name, ev.test_size, ev.seed),
                ev.episodes,
                ev.seed,
                config.num_envs,
                deterministic=ev.deterministic,
            )
            frame.insert(0, "test_set", name)
            frames.append(frame)
        eval_df = pd.concat(frames, ignore_index=True)
        grid_df = None
        if ev.grid_cells > 0:
            grid_df = evaluate_grid(
                result.policy,
                task,
                ev.grid_cells,
                ev.grid_per_cell,
                ev.grid_seed,
                config.num_envs,
                deterministic=ev.deterministic,
            )
        eval_s = time.perf_counter() - t0 - train_s
    info = {
        "trial_id": trial_id,
        "resumed_from_iteration": None if state is None else state["meta"]["iteration"],
        "spec": resolved,
        "k": method.k,
        "env_steps": result.env_steps,
        "episodes": int(result.curve["episodes"].sum()),
        "iterations": len(result.curve),
        "train_seconds": train_s,
        "eval_seconds": eval_s,
        "test_sets": {
            name: summarize(eval_df.loc[eval_df["test_set"] == name, "return"].to_numpy())
            for name in ev.test_sets
        },
        "versions": _versions(method, task).to_dict(),
        "provenance": provenance(),
    }
    if IN_RANGE in info["test_sets"]:  # what "test" has always meant: the paper's test set
        info["test"] = info["test_sets"][IN_RANGE]
    if spec.plugins:  # the code behind the trial besides robench's (its source is in the id)
        info["plugins"] = [
            {("path" if "source" in p else "module"): p["name"], "sha256": p["sha256"]}
            for p in spec.plugins
        ]
    validation = None if curve is None else curve.frame()
    return TrialResult(
        spec, info["trial_id"], result.curve, eval_df, grid_df, result.policy, info, validation
    )


class single_threaded:
    """One BLAS/OpenMP thread while a trial runs: trials parallelise across processes, and a
    thread count that differs between machines must not change a result."""

    def __enter__(self):
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:  # pragma: no cover - a declared dependency
            self._limits = None
        else:
            self._limits = threadpool_limits(1)
        return self

    def __exit__(self, *exc) -> None:
        if self._limits is not None:
            self._limits.restore_original_limits()


def write_atomic(path: Path, data: bytes | str) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename, so that a reader (or a
    crash) never sees a half-written file."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(tmp, mode) as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def folder_problem(path: str | Path) -> str | None:
    """Why files cannot be written into the folder ``path`` (created if missing), as a phrase
    such as ``"afile is a file, not a folder"``; None when they can. It tries: a folder it had
    to create for the test, and the file it wrote there, are removed again, so that the check
    leaves nothing behind. Run before any training, so that a bad path costs no trial
    (issue 37: these were tracebacks, one after the trial had trained)."""
    import tempfile

    path = Path(path)
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing.exists() and not existing.is_dir():
        return f"{existing} is a file, not a folder"
    created: list[Path] = []
    what, where = "create", path
    try:
        for folder in reversed([path, *path.parents]):
            if not folder.exists():
                where = folder
                folder.mkdir()
                created.append(folder)
        what, where = "write in", path
        fd, probe = tempfile.mkstemp(prefix=".robench-write-test", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        return f"cannot {what} {where} ({exc.strerror or type(exc).__name__})"
    finally:
        for folder in reversed(created):
            with contextlib.suppress(OSError):
                folder.rmdir()
    return None


def write_trial(result: TrialResult, out_dir: str | Path) -> Path:
    """Write a trial's files into ``out_dir``: curve.csv, eval.csv, grid.csv, validation.csv
    (with a held-out curve), policy.npz and, last, trial.json. Each file is written atomically."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "curve.csv", result.curve.to_csv(index=False))
    write_atomic(out / "eval.csv", result.eval.to_csv(index=False))
    if result.grid is not None:
        write_atomic(out / "grid.csv", result.grid.to_csv(index=False))
    if result.validation is not None:
        write_atomic(out / "validation.csv", result.validation.to_csv(index=False))
    tmp = out / f".policy.npz.tmp{os.getpid()}"
    result.policy.save(tmp)
    os.replace(tmp, out / "policy.npz")
    write_atomic(out / "trial.json", record_text(result.info))
    return out
