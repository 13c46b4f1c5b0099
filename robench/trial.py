"""One trial end to end: train a method on a task with a seed, evaluate it, write its files.

A trial is the unit a suite runs. Its id is a short hash of its resolved spec (method and its
resolved config, task id with version, seed, budget, PPO and evaluation settings), so the same
spec always lands in the same place and a changed one never overwrites another's results. The
spec and its one resolution into a typed :class:`~robench.spec.Trial` live in
:mod:`robench.spec`; this module runs it.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import platform
import socket
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import pandas as pd

from robench import metrics
from robench.record import record_text
from robench.spec import DEFAULT_TEST_SETS, CurveConfig, EvalConfig, Trial, TrialSpec, resolve
from robench.task import IN_RANGE

__all__ = [
    "DEFAULT_TEST_SETS",
    "CurveConfig",
    "EvalConfig",
    "Trial",
    "TrialResult",
    "TrialSpec",
    "folder_problem",
    "provenance",
    "resolve",
    "run_trial",
    "write_atomic",
]

# The metrics every trial.json summarises (the paper's tables), from eval.csv.
SUMMARY_KS = (0, 1, 21)


def _with_validation(curve, callback: Callable[[dict[str, Any]], None] | None):
    """A training callback and an observer for :func:`robench.ppo.trainer.train`: each
    iteration's row is held until the observer has run (right after it, in the same
    iteration), then passed on. When the iteration measured a held-out point, the row also
    carries ``validation_env_steps`` and ``validation_returns`` (the point's returns), so that
    a tracker shows the held-out curve as training goes; which metrics it draws of them is the
    tracker's (the metric registry's curve metrics), not the core's. The curve itself, the
    training and its numbers are untouched."""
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
            returns = [float(r["return"]) for r in curve.rows if r["point"] >= before]
            row = {**row, "validation_env_steps": int(env_steps), "validation_returns": returns}
        callback(row)

    return hold, observe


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


# The layers above the trial core (docs/architecture.md), which compute no trial's numbers: left
# out of the source hash, so that a change to them keeps every running trial's checkpoint. Every
# module of the core is in it, with no hand-kept list to forget one (such a list once left
# out five); tests/test_architecture.py checks that the hash covers exactly the core's modules.
LAYERS_ABOVE_CORE = frozenset({"stats", "study", "report", "cli"})


def source_hash() -> str:
    """12 hex digits of the SHA-256 of the robench source that computes results (the core, the
    methods and the tasks; not the :data:`LAYERS_ABOVE_CORE`). Provenance beside the git commit,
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
    core = Path(__file__).resolve().parent  # robench/, whose face this module never imports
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
            if root == core and name.split("/")[0] in LAYERS_ABOVE_CORE:
                continue
            files.append((name, f))
    return files


def provenance() -> dict[str, Any]:
    """Package versions, numeric platform (:mod:`robench.numeric`), git commit, date and
    host of this run."""
    from importlib.metadata import PackageNotFoundError, version

    from robench import numeric

    versions = {}
    for pkg in ("robench", "numpy", "scipy", "gymnasium", "mujoco", "pandas"):
        try:
            versions[pkg] = version(pkg)
        except PackageNotFoundError:
            versions[pkg] = None
    return {
        "versions": versions,
        "numeric_platform": numeric.record(),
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
    spec: Trial | TrialSpec,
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
        spec: The trial (a :class:`~robench.spec.TrialSpec` is resolved here, once).
        callback: Receives each training iteration's curve row (progress display).
        on_checkpoint: Receives the serialised training state (:mod:`robench.ppo.checkpoint`)
            every ``checkpoint_every_s`` seconds, at an iteration boundary.
        checkpoint_every_s: Seconds between checkpoints (0: every iteration).
        resume: A checkpoint of this trial by this code to continue from; the result is the
            same as the uninterrupted trial's. Raises ``CheckpointError`` for any other.

    Returns:
        The :class:`TrialResult`; nothing is written (see :func:`write_trial`).
    """
    from robench.evaluate import ValidationCurve, evaluate, evaluate_grid, test_set_params
    from robench.ppo import checkpoint as ckpt
    from robench.ppo.trainer import train

    trial = resolve(spec)
    trial_id = trial.id
    state = None if resume is None else ckpt.loads(resume, trial_id, source_hash())
    task, method, config, ev = trial.task, trial.method, trial.ppo, trial.evaluation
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
            trial.budget,
            trial.seed,
            report_k=trial.spec.report_k,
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
        "spec": trial.resolved,
        "k": trial.k,
        "env_steps": result.env_steps,
        "episodes": int(result.curve["episodes"].sum()),
        "iterations": len(result.curve),
        "train_seconds": train_s,
        "eval_seconds": eval_s,
        "test_sets": {
            name: summarize(eval_df.loc[eval_df["test_set"] == name, "return"].to_numpy())
            for name in ev.test_sets
        },
        "versions": trial.versions.to_dict(),
        "provenance": provenance(),
    }
    if IN_RANGE in info["test_sets"]:  # what "test" has always meant: the paper's test set
        info["test"] = info["test_sets"][IN_RANGE]
    if trial.spec.plugins:  # the code behind the trial besides robench's (its source is in the id)
        info["plugins"] = [
            {("path" if "source" in p else "module"): p["name"], "sha256": p["sha256"]}
            for p in trial.spec.plugins
        ]
    validation = None if curve is None else curve.frame()
    return TrialResult(
        trial.spec,
        info["trial_id"],
        result.curve,
        eval_df,
        grid_df,
        result.policy,
        info,
        validation,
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
    """:func:`_folder_problem`, tried again when another process checking or creating the
    same folder at the same moment (two runs started side by side) made the first try fail
    with a folder that appeared or vanished under it."""
    for _ in range(5):
        problem = _folder_problem(path)
        if problem is None or not problem.endswith(
            ("(File exists)", "(No such file or directory)")
        ):
            return problem
    return problem


def _folder_problem(path: str | Path) -> str | None:
    """Why files cannot be written into the folder ``path`` (created if missing), as a phrase
    such as ``"afile is a file, not a folder"``; None when they can. It tries: a folder it had
    to create for the test, and the file it wrote there, are removed again, so that the check
    leaves nothing behind. Run before any training, so that a bad path costs no trial
    (these were once tracebacks, one after the trial had trained)."""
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
    """Write a trial's files into ``out_dir`` (:func:`robench.folder.done_files`: curve.csv,
    eval.csv, grid.csv and validation.csv where there are, policy.npz and, last, trial.json).
    Each file is written atomically."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for name, data in result_files(result).items():
        write_atomic(out / name, data)
    return out


def result_files(result: TrialResult) -> dict[str, str | bytes]:
    """A trial's files by name (:func:`robench.folder.done_files`), as text and bytes."""
    import io

    from robench.folder import done_files

    buf = io.BytesIO()
    result.policy.save(buf)
    return done_files(
        record_text(result.info),
        result.curve.to_csv(index=False),
        result.eval.to_csv(index=False),
        buf.getvalue(),
        None if result.grid is None else result.grid.to_csv(index=False),
        None if result.validation is None else result.validation.to_csv(index=False),
    )
