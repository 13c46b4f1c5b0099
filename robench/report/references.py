"""The references that normalise scores across tasks: the suite's ``report:`` block, the
defaults, and the random policy's test returns, measured once per task and test set and
cached in the suite's ``references.json``."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from robench.evaluate import RANDOM_TAG, random_policy_returns
from robench.registry import did_you_mean
from robench.report.names import method_label, task_label
from robench.study.report_block import (
    RANDOM,
    REFERENCE_KEYS,
    References,
    RefValue,
    ReportError,
    check_reference_pair,
    parse_report_block,
)

REFERENCES_FILE = "references.json"
"""The random policy's test returns, cached per task and test set in the suite's store folder."""


def _random_spec(task, test_set: str, evaluation) -> dict[str, Any]:
    """What the random policy's returns depend on: the cache is valid while this is equal.
    The core version (:data:`robench.versions.CORE_VERSION`, which covers the random policy)
    enters only when it is not 0, so caches written before versions existed stay valid."""
    from robench.versions import CORE_VERSION

    spec: dict[str, Any] = {
        "policy": "uniform-random",
        "task": task.id,
        "test_set": test_set,
        "test_size": evaluation.test_size,
        "episodes": evaluation.episodes,
        "seed": evaluation.seed,
        "action_stream": [evaluation.seed, "episode", RANDOM_TAG],
    }
    if CORE_VERSION != 0:
        spec["core_version"] = CORE_VERSION
    return spec


def random_reference_returns(
    suite_dir: str | Path, wanted: dict[tuple[str, str], Any]
) -> tuple[dict[tuple[str, str], np.ndarray], dict[str, Any]]:
    """The random policy's test returns per ``(task, test set)``, from the suite's
    ``references.json`` where its spec matches, measured (and written there) where not.

    Args:
        suite_dir: The suite's store folder.
        wanted: ``(task name, test set) → EvalConfig`` of the trials (test size, episodes, seed).

    Returns:
        ``(returns, info)``: ``info`` says which were ``measured`` and which ``cached``, the
        ``path``, and ``unwritable`` when the cache could not be written.
    """
    import time

    from robench import __version__
    from robench.api import make_task
    from robench.evaluate import test_set_params
    from robench.registry import UnknownNameError
    from robench.trial import source_hash, write_atomic

    path = Path(suite_dir) / REFERENCES_FILE
    try:
        cache = json.loads(path.read_text())
        entries = cache["entries"] if isinstance(cache.get("entries"), dict) else {}
    except (OSError, ValueError, AttributeError, KeyError):
        entries = {}
    out: dict[tuple[str, str], np.ndarray] = {}
    info: dict[str, Any] = {"path": str(path), "measured": [], "cached": []}
    for (task_name, test_set), evaluation in sorted(wanted.items()):
        try:
            task = make_task(task_name)
        except UnknownNameError:  # a plugin's task whose plugin is not loaded
            info.setdefault("unknown_tasks", []).append(task_name)
            continue
        spec = _random_spec(task, test_set, evaluation)
        key = f"{task_name}/{test_set}"
        entry = entries.get(key)
        if isinstance(entry, dict) and entry.get("spec") == spec:
            returns = np.asarray(entry.get("returns", []), dtype=np.float64)
            if returns.size == spec["test_size"] * spec["episodes"] and np.isfinite(returns).all():
                out[(task_name, test_set)] = returns
                info["cached"].append(key)
                continue
        t0 = time.perf_counter()
        params = test_set_params(task, test_set, evaluation.test_size, evaluation.seed)
        returns = random_policy_returns(task, params, evaluation.episodes, evaluation.seed)
        entries[key] = {
            "spec": spec,
            "mean": float(returns.mean()),
            "returns": returns.tolist(),
            "provenance": {
                "robench": __version__,
                "source_hash": source_hash(),
                "seconds": round(time.perf_counter() - t0, 3),
                "date": pd.Timestamp.now(tz="UTC").isoformat(timespec="seconds"),
            },
        }
        out[(task_name, test_set)] = returns
        info["measured"].append(key)
    if info["measured"]:
        text = json.dumps({"format": 1, "entries": entries}, indent=1, sort_keys=True) + "\n"
        try:
            write_atomic(path, text)
        except OSError as exc:
            info["unwritable"] = f"{path}: {exc.strerror or exc}"
    return out, info


def test_protocols(planned: pd.DataFrame) -> tuple[dict[str, Any], list[str]]:
    """Per task, the test protocol (EvalConfig) of its finished trials, from their trial.json;
    a note where a task's trials disagree (the most common one is used)."""
    from robench.record import TrialRecord
    from robench.trial import EvalConfig

    names = ("test_size", "episodes", "seed")
    seen: dict[str, dict[tuple, int]] = {}
    for r in planned[planned["status"] == "done"].itertuples():
        record = TrialRecord.read_or_none(r.path)
        ev = {} if record is None else record.evaluation
        key = tuple(ev.get(n, getattr(EvalConfig, n)) for n in names)
        counts = seen.setdefault(r.task, {})
        counts[key] = counts.get(key, 0) + 1
    out, notes = {}, []
    for task, counts in seen.items():
        key = max(counts, key=lambda k: (counts[k], k))
        if len(counts) > 1:
            notes.append(
                f"the trials of {task} were tested on {len(counts)} protocols; the random "
                f"policy is measured on the most common (test size {key[0]}, {key[1]} "
                f"{'episode' if key[1] == 1 else 'episodes'}, seed {key[2]})"
            )
        out[task] = EvalConfig(**dict(zip(names, key)))
    return out, notes


def suite_references(root: str | Path, suite: str) -> tuple[References, list[str]]:
    """The ``report:`` block of the suite YAML a store was run from (the manifest's
    ``source``, relative to the working directory or to a folder above the store), and notes
    when the file cannot be found or read (the defaults then apply). The suite's
    ``plugins:`` are loaded too, so that the random policy can run on a plugin's task.

    Raises:
        ReportError: (code 2) a malformed ``report:`` block, naming the file and the key.
    """
    from robench.plugins import PluginError, load_suite_plugins
    from robench.study.store import read_manifest
    from robench.study.suite_file import SuiteError, load_with_includes

    manifest = read_manifest(Path(root) / suite) or {}
    source = manifest.get("source")
    if not isinstance(source, str) or not source:
        return References(), []
    candidates = [Path(source)]
    if not Path(source).is_absolute():
        candidates += [p / source for p in (Path(root) / suite).resolve().parents]
    path = next((p for p in candidates if p.is_file()), None)
    if path is None:
        return References(), [
            f"the suite file {source} is not found, so its report: block (if any) is not read"
        ]
    try:
        data = load_with_includes(path)
    except SuiteError as exc:
        return References(), [f"the suite file could not be read ({exc}); default references"]
    notes = []
    if data.get("plugins"):
        try:
            load_suite_plugins(data["plugins"], path.resolve().parent)
        except PluginError as exc:
            notes.append(f"the suite's plugins could not be loaded ({exc})")
    try:
        return parse_report_block(data.get("report")), notes
    except ReportError as exc:
        raise ReportError(f"{path}: {exc}") from None


def reference_text(value: RefValue) -> str:
    if value == RANDOM:
        return "random policy"
    if isinstance(value, float):
        return f"{value:g}"
    return f"{method_label(value)} mean"


def normalization_sentence(refs: References, tasks: Sequence[str]) -> str:
    """What a normalised score means, for the output and the figures, e.g. ``0 = random
    policy, 1 = DR-G mean, per task and test set``."""
    parts = []
    for i, key in enumerate(REFERENCE_KEYS):
        given = [refs.for_task(t)[key] for t in tasks]
        common = refs.for_task("\0")[key]  # the default, unless most tasks have another
        if given and given.count(common) < max(given.count(v) for v in given):
            common = max(given, key=given.count)
        text = f"{i} = {reference_text(common)}"
        own = [
            f"{task_label(t)}: {reference_text(refs.for_task(t)[key])}"
            for t in tasks
            if refs.for_task(t)[key] != common
        ]
        parts.append(text + (f" ({'; '.join(own)})" if own else ""))
    return ", ".join(parts) + ", per task and test set"


def check_references(refs: References, tasks: list[str], method_names: list[str]) -> None:
    """Every task named exists in the report, every method named has trials, low != high.
    The default DR-G may be absent (the aggregate is then left out with a note); a method
    someone names may not."""
    for task in refs.tasks:
        if task not in tasks:
            raise ReportError(
                f"references: task {task!r} is not in this report{did_you_mean(task, tasks)}",
            )
    named = [(key, value, "") for key, value in (("low", refs.low), ("high", refs.high))]
    named += [(k, v, f" of {t}") for t, pair in refs.tasks.items() for k, v in pair.items()]
    for key, value, where in named:
        if isinstance(value, str) and value != RANDOM and value not in method_names:
            raise ReportError(
                f"references: the {key} reference{where} is {value!r}, which is neither "
                f"'random' nor a method of this report"
                f"{did_you_mean(value, [RANDOM, *method_names])}",
            )
    for task in tasks:
        check_reference_pair(refs.for_task(task), f"references of {task}")
