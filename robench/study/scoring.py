"""Scoring a policy after training: any test set, stored beside the trial it belongs to.

A test set is defined by what it runs: the task, the set's name, the parameters of each of
its environments, the episodes per environment, the evaluation seed (the episodes' initial
states) and the action rule. :class:`TestSetRun` holds exactly that, and its :attr:`key` is
the SHA-256 of it, so that a result is found again by what was measured, never by when.

A trial's own ``eval.csv`` is never touched: a later evaluation goes to
``<trial>/evaluations/<key>/`` (``eval.csv`` and ``run.json``, with the set's definition and
the provenance of the evaluation), and :func:`robench.report.tables` reads it beside the
trial's own sets. Re-running a trial's own set (:func:`trial_test_set`) reproduces its
``eval.csv`` to the bit on the same numeric platform.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = [
    "EVALUATIONS",
    "TestSetRun",
    "score_summary",
    "stored_runs",
    "trial_of",
    "trial_test_set",
    "write_run",
]

EVALUATIONS = "evaluations"
"""The folder of a trial that holds its later evaluations, one sub-folder per key."""


@dataclass(frozen=True)
class TestSetRun:
    """One test set as run: everything its returns depend on, besides the policy.

    Attributes:
        task: The task's name (with its version, as a trial records it).
        name: The test set's name (:meth:`robench.task.Task.test_sets`).
        params: Each environment's parameters.
        episodes: Episodes per environment.
        seed: The evaluation seed (initial states; action noise when not deterministic).
        deterministic: The mean action (True) or sampled actions.
        num_envs: Envs stepped side by side (it orders the action noise when sampling).
        size: The number of environments drawn (with ``seed``).
    """

    task: str
    name: str
    params: tuple[tuple[tuple[str, float], ...], ...]
    episodes: int
    seed: int
    deterministic: bool
    num_envs: int
    size: int

    __test__ = False  # not a pytest class, despite the name

    @classmethod
    def draw(cls, task, name: str, size: int, seed: int, episodes: int, deterministic: bool,
             num_envs: int) -> TestSetRun:  # fmt: skip
        """The set ``name`` of ``task`` drawn as a trial draws it (``test_set_params``)."""
        from robench.evaluate import test_set_params

        params = test_set_params(task, name, size, seed)
        return cls(
            task=f"{task.name}-v{task.version}",
            name=name,
            params=tuple(tuple((k, float(v)) for k, v in p.items()) for p in params),
            episodes=int(episodes),
            seed=int(seed),
            deterministic=bool(deterministic),
            num_envs=int(num_envs),
            size=int(size),
        )

    @property
    def definition(self) -> dict[str, Any]:
        """What the key hashes: the parameters by value (``repr`` of each float, exact)."""
        out = {
            "task": self.task,
            "test_set": self.name,
            "params": [[[k, repr(v)] for k, v in p] for p in self.params],
            "episodes": self.episodes,
            "seed": self.seed,
            "deterministic": self.deterministic,
        }
        if not self.deterministic:  # the noise's order depends on it then, and only then
            out["num_envs"] = self.num_envs
        return out

    @property
    def key(self) -> str:
        """12 hex digits of the SHA-256 of :attr:`definition`'s canonical JSON."""
        return _key(self.definition)

    def param_dicts(self) -> list[dict[str, float]]:
        return [dict(p) for p in self.params]

    def run(self, runner, task) -> pd.DataFrame:
        """Run the policy (an :class:`~robench.study.agents.Agent`'s ``runner``) on the set: the
        frame of :func:`robench.evaluate.evaluate`, with ``test_set`` first, as in eval.csv."""
        from robench.evaluate import evaluate

        frame = evaluate(runner, task, self.param_dicts(), self.episodes, self.seed,
                         self.num_envs, deterministic=self.deterministic)  # fmt: skip
        frame.insert(0, "test_set", self.name)
        return frame


def trial_of(trial_dir: Path):
    """The resolved :class:`~robench.spec.Trial` a trial folder's ``trial.json`` records.

    Raises:
        ValueError: no readable trial.json, or a spec this robench cannot rebuild.
    """
    from robench.spec import TrialSpec, resolve

    path = Path(trial_dir) / "trial.json"
    try:
        info = json.loads(path.read_text())
        spec = dict(info["spec"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not a trial record ({exc})") from None
    # the task at the version it trained on (``ant-v0``), which robench.make_task builds
    spec["task"] = str(spec.get("task", ""))
    if isinstance(spec.get("ppo"), dict):  # recorded as ids hash it: the config's keys
        from robench.record import migrate_ppo

        try:
            spec["ppo"] = migrate_ppo(spec["ppo"])
        except ValueError as exc:
            raise ValueError(f"{path}: its spec does not resolve here: {exc}") from None
    names = {f.name for f in dataclasses.fields(TrialSpec)}
    try:
        return resolve(TrialSpec.from_dict({k: v for k, v in spec.items() if k in names}))
    except Exception as exc:  # an unknown task or method, a config this robench refuses
        raise ValueError(f"{path}: its spec does not resolve here: {exc}") from None


def trial_test_set(trial, name: str, size: int | None = None) -> TestSetRun:
    """Test set ``name`` as trial ``trial`` (:func:`trial_of`) runs its own sets: its
    evaluation's size, seed, episodes and action rule, its PPO's ``num_envs``."""
    ev = trial.evaluation
    return TestSetRun.draw(trial.task, name, ev.test_size if size is None else size, ev.seed,
                           ev.episodes, ev.deterministic, trial.ppo.num_envs)  # fmt: skip


def write_run(trial_dir: Path, run: TestSetRun, frame: pd.DataFrame, extra: dict) -> Path:
    """Store one test set's evaluation beside a trial (:func:`_write_record`); returns its
    folder."""
    record = {"key": run.key, "definition": run.definition, "size": run.size, **extra}
    return _write_record(trial_dir, run.key, record, frame, "eval.csv")


def stored_runs(trial_dir: Path) -> list[dict[str, Any]]:
    """The later evaluations stored beside a trial: each ``run.json`` with ``path`` added."""
    root = Path(trial_dir) / EVALUATIONS
    out = []
    if not root.is_dir():
        return out
    for d in sorted(root.iterdir()):
        if d.name.startswith(".") or not (d / "run.json").is_file():
            continue
        try:
            record = json.loads((d / "run.json").read_text())
        except ValueError:
            continue
        if isinstance(record, dict) and isinstance(record.get("definition"), dict):
            out.append({**record, "path": str(d)})
    return out


def score_summary(returns: Sequence[float], ks: Sequence[float] = (0, 1, 21),
                  cvar: float | None = None) -> dict[str, float]:  # fmt: skip
    """E_k for each k, the worst 10% and, with ``cvar``, the CVaR at that level: the mean of
    the worst ``cvar`` share of environments (:func:`robench.metrics.worst_fraction`), named
    as the metric registry names it (``cvar5`` at 0.05)."""
    from robench import metrics

    r = np.asarray(returns, dtype=np.float64)
    out = {f"E{k:g}": metrics.uor(r, k) for k in ks}
    out["worst10"] = metrics.worst_fraction(r, 0.1)
    if cvar is not None:
        out[f"cvar{100 * cvar:g}"] = metrics.worst_fraction(r, cvar)
    out["min"] = float(r.min())
    return out


@dataclass(frozen=True)
class EvaluateOptions:
    """What ``robench evaluate`` measures (each None: the trial's own choice, or the
    protocol's default for a policy that is not a trial's)."""

    test_sets: tuple[str, ...] | None = None
    """Test sets to score (None: the trial's own, in-range for any other policy)."""
    size: int | None = None
    """Environments per test set (None: the trial's ``test_size``, else 100)."""
    seed: int | None = None
    """Evaluation seed (None: the trial's, else 0)."""
    episodes: int | None = None
    """Episodes per environment (None: the trial's, else 1)."""
    deterministic: bool | None = None
    """The mean action (None: the trial's rule, else the mean)."""
    ks: tuple[float, ...] = (0.0, 1.0, 21.0)
    """The E_k to report."""
    cvar: float | None = None
    """Also the CVaR at this level (the mean of the worst share)."""
    mesh: int = 0
    """Points per parameter of the worst-case mesh (0: no mesh)."""
    search: int = 0
    """Episodes of the adversarial worst-case search (0: no search)."""
    sampler: str = "cmaes"
    """The search's sampler (:data:`robench.study.worst_case.SAMPLERS`)."""
    worst_episodes: int = 1
    """Episodes per worst-case candidate (common random numbers)."""
    fresh: int = 10
    """Fresh episodes that re-evaluate the worst parameters found."""
    worst_seed: int = 0
    """Seed of the worst-case episodes and of the search's sampler."""
    num_envs: int | None = None
    """Envs stepped side by side (None: the trial's, else 8)."""

    def worst_definition(self, how: str, task: str, prior_key: str | None, deterministic: bool):
        """What a worst-case record's key hashes."""
        out = {
            "kind": "worst case",
            "how": how,
            "task": task,
            "episodes": self.worst_episodes,
            "fresh": self.fresh,
            "seed": self.worst_seed,
            "deterministic": deterministic,
        }
        if how == "mesh":
            out["points"] = self.mesh
        else:
            out.update(budget=self.search, sampler=self.sampler, prior=prior_key)
        return out


def _key(definition: dict) -> str:
    from robench.spec import content_id

    return content_id(definition)


def _stored(folder: Path | None, key: str) -> dict | None:
    if folder is None:
        return None
    path = Path(folder) / EVALUATIONS / key / "run.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _write_record(folder: Path, key: str, record: dict, csv: pd.DataFrame, name: str) -> Path:
    """``run.json`` and the CSV ``name`` into ``evaluations/KEY/``, atomically (the folder
    appears complete or not at all); one already there is left as it is."""
    out = Path(folder) / EVALUATIONS / key
    if (out / "run.json").exists():
        return out
    tmp = out.with_name(f".{key}.tmp{os.getpid()}")
    tmp.mkdir(parents=True, exist_ok=True)
    csv.to_csv(tmp / name, index=False)
    (tmp / "run.json").write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    try:
        os.replace(tmp, out)
    except OSError:  # another process stored the same evaluation first
        import shutil

        shutil.rmtree(tmp, ignore_errors=True)
    return out


def evaluate_policy(agent, task, options: EvaluateOptions, trial=None) -> dict[str, Any]:
    """Score one bound policy (:meth:`robench.study.agents.Agent.bind`) as ``options`` ask.

    With ``trial`` (the :func:`trial_of` of the folder the policy came from), the trial's own
    protocol fills every option left None, and each result is stored beside the trial
    (``evaluations/<key>/``) or, when it is there already, read back instead of run again;
    the trial's own ``eval.csv`` answers for the sets it holds (the same bits).

    Returns:
        ``{"source", "task", "sets": {name: summary}, "worst": {how: record}}`` plus the
        trial's ``trial_id``, ``method``, ``seed`` and ``k`` when there is one.
    """
    from robench import numeric
    from robench.task import IN_RANGE

    ev = trial.evaluation if trial is not None else None

    def pick(given, own: str, default):
        if given is not None:
            return given
        return default if ev is None else getattr(ev, own)

    size = pick(options.size, "test_size", 100)
    seed = pick(options.seed, "seed", 0)
    episodes = pick(options.episodes, "episodes", 1)
    deterministic = pick(options.deterministic, "deterministic", True)
    num_envs = options.num_envs or (trial.ppo.num_envs if trial is not None else 8)
    names = options.test_sets or (tuple(ev.test_sets) if ev is not None else (IN_RANGE,))
    folder = agent.trial if trial is not None else None
    own = _own_eval(folder, trial, size, seed, episodes, deterministic, num_envs)
    out: dict[str, Any] = {"source": agent.source, "task": f"{task.name}-v{task.version}",
                           "sets": {}, "worst": {}}  # fmt: skip
    if trial is not None:
        out.update(trial_id=trial.id, method=trial.spec.method, seed=trial.spec.seed, k=trial.k)
    frames: dict[str, pd.DataFrame] = {}
    keys: dict[str, str] = {}
    provenance = {"source": agent.source, "numeric_platform": numeric.platform_id()}
    wanted = list(names)
    if (options.mesh or options.search) and IN_RANGE not in wanted:
        wanted.append(IN_RANGE)  # the worst case is shown beside the random set's worst 10%
    for name in wanted:
        run = TestSetRun.draw(task, name, size, seed, episodes, deterministic, num_envs)
        if name in own:
            frame = own[name]
        elif _stored(folder, run.key) is not None:
            frame = pd.read_csv(Path(folder) / EVALUATIONS / run.key / "eval.csv")
        else:
            frame = run.run(agent.runner, task)
            if folder is not None:
                write_run(folder, run, frame, {"kind": "test set", "provenance": provenance})
        frames[name], keys[name] = frame, run.key
        if name in names:
            out["sets"][name] = score_summary(frame["return"], options.ks, options.cvar)
            out["sets"][name]["key"] = run.key
    if options.mesh or options.search:
        out["worst"] = _worst(agent, task, options, frames[IN_RANGE], folder, deterministic,
                              num_envs, provenance, in_range_key=keys[IN_RANGE])  # fmt: skip
        out["in_range_worst10"] = score_summary(frames[IN_RANGE]["return"])["worst10"]
        out["in_range_min"] = float(frames[IN_RANGE]["return"].min())
    return out


def _own_eval(folder, trial, size, seed, episodes, deterministic, num_envs) -> dict:
    """The trial's own eval.csv by set, when the asked protocol is the trial's own."""
    if folder is None or trial is None or not (Path(folder) / "eval.csv").is_file():
        return {}
    ev = trial.evaluation
    if (size, seed, episodes, deterministic, num_envs) != (
        ev.test_size,
        ev.seed,
        ev.episodes,
        ev.deterministic,
        trial.ppo.num_envs,
    ):
        return {}
    frame = pd.read_csv(Path(folder) / "eval.csv")
    if "test_set" not in frame:
        from robench.task import IN_RANGE

        frame.insert(0, "test_set", IN_RANGE)
    return {str(n): g.reset_index(drop=True) for n, g in frame.groupby("test_set", sort=False)}


def _worst(agent, task, options, in_range, folder, deterministic, num_envs, provenance,
           in_range_key) -> dict:  # fmt: skip
    from robench.study.worst_case import mesh_worst, search_worst

    names = list(task.space.names)
    prior = in_range.groupby("param_index", sort=True).agg(
        {**{n: "first" for n in names}, "return": "mean"})  # fmt: skip
    out = {}
    for how, n in (("mesh", options.mesh), ("search", options.search)):
        if not n:
            continue
        definition = options.worst_definition(how, f"{task.name}-v{task.version}",
                                              in_range_key, deterministic)  # fmt: skip
        key = _key(definition)
        stored = _stored(folder, key)
        if stored is not None:
            out[how] = stored["result"]
            continue
        if how == "mesh":
            found = mesh_worst(agent, task, options.mesh, options.worst_episodes,
                               options.worst_seed, deterministic=deterministic,
                               num_envs=num_envs, fresh=options.fresh)  # fmt: skip
        else:
            found = search_worst(agent, task, options.search, options.worst_episodes,
                                 options.worst_seed, sampler=options.sampler, prior=prior,
                                 deterministic=deterministic, num_envs=num_envs,
                                 fresh=options.fresh)  # fmt: skip
        record = found.to_dict()
        record["key"] = key
        if how == "mesh":  # the figure of the return over the box draws them
            record["candidates"] = found.frame.drop(columns="source").to_dict("records")
        out[how] = record
        if folder is not None:
            _write_record(folder, key, {"kind": "worst case", "key": key,
                                        "definition": definition, "result": record,
                                        "provenance": provenance}, found.frame,
                          "candidates.csv")  # fmt: skip
    return out


def finished_trials(root: Path) -> list[Path]:
    """The finished trial folders at or under ``root`` that hold a policy: ``root`` itself,
    a suite's folder or a whole store (sorted, hidden folders skipped)."""
    from robench.folder import DONE, POLICY

    root = Path(root)
    if (root / "trial.json").is_file():
        return [root] if (root / POLICY).is_file() else []
    found = [p.parent for p in root.rglob("trial.json")
             if not any(part.startswith(".") for part in p.relative_to(root).parts)]  # fmt: skip
    return sorted(p for p in found if (p / DONE).is_file() and (p / POLICY).is_file())


def evaluate_trial_folder(folder: Path, options: EvaluateOptions) -> dict[str, Any]:
    """Load, bind and score one trial folder's policy (one process's job in a store)."""
    from robench.study.agents import load_agent
    from robench.trial import single_threaded

    trial = trial_of(folder)
    agent = load_agent(folder).bind(trial.task)
    with single_threaded():
        return evaluate_policy(agent, trial.task, options, trial)


def evaluate_folders(folders: Sequence[Path], options: EvaluateOptions, workers: int = 1,
                     on_done=None) -> list[dict[str, Any]]:  # fmt: skip
    """Score many trial folders on ``workers`` processes; what a folder holds already is read
    back, so an interrupted run resumes. ``on_done(result)`` after each (its ``error`` set
    when that folder failed, the others go on)."""
    results: list[dict[str, Any]] = []

    def done(folder: Path, result: dict | None, exc: BaseException | None) -> None:
        if exc is not None:
            result = {"source": str(folder), "error": f"{type(exc).__name__}: {exc}"}
        results.append(result)
        if on_done is not None:
            on_done(result)

    if workers <= 1 or len(folders) <= 1:
        for folder in folders:
            try:
                done(folder, evaluate_trial_folder(folder, options), None)
            except (ValueError, OSError) as exc:
                done(folder, None, exc)
        return results
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
        jobs = {pool.submit(evaluate_trial_folder, f, options): f for f in folders}
        try:
            for job in as_completed(jobs):
                exc = job.exception()
                done(jobs[job], None if exc else job.result(), exc)
        except BaseException:
            for job in jobs:
                job.cancel()
            raise
    return results


def later_test_sets(trial_dir: Path) -> dict[str, pd.DataFrame]:
    """The test sets evaluated beside a trial after training with the trial's own protocol
    (its size, seed, episodes and action rule): what ``robench report`` adds to the sets of
    its ``eval.csv``. Sets run with another protocol are left out (they compare with no
    other trial's)."""
    runs = [r for r in stored_runs(trial_dir) if r.get("kind") == "test set"]
    if not runs:
        return {}
    try:
        spec = json.loads((Path(trial_dir) / "trial.json").read_text())["spec"]
        ev, num_envs = spec["evaluation"], spec["ppo"]["num_envs"]
        own = (spec["task"], ev["test_size"], ev["episodes"], ev["seed"], ev["deterministic"])
    except (OSError, ValueError, KeyError, TypeError):
        return {}
    out = {}
    for r in runs:
        d = r["definition"]
        if (d.get("task"), r.get("size"), d.get("episodes"), d.get("seed"),
                d.get("deterministic")) != own:  # fmt: skip
            continue
        if not d.get("deterministic") and d.get("num_envs") != num_envs:
            continue
        try:
            out[str(d["test_set"])] = pd.read_csv(Path(r["path"]) / "eval.csv")
        except (OSError, ValueError):
            continue
    return out
