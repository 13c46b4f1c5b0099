"""``trial.json``: written by one function, read through one typed record.

Every writer of a trial's summary (``run_trial`` through :func:`record_text`, the store's
done and failed trials, ``robench train``) goes through :func:`record_text`; every reader (the
store's checks and tables, the runner's staleness test, the report's provenance, protocol and
curves) goes through :meth:`TrialRecord.read`. Older formats are migrated here, once, on
reading (:data:`robench.versions.STORE_FORMAT`), so no reader needs fallbacks of its own.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from robench._typing import is_integer, is_number
from robench.folder import TRIAL_JSON
from robench.versions import MIGRATED_SOURCE_HASHES, STORE_FORMAT, Versions

__all__ = ["TRIAL_JSON", "RecordError", "TrialRecord", "migrate_ppo", "record_text"]

IN_RANGE = "in-range"  # robench.task.IN_RANGE, without importing the task layer's dependencies


def migrate_ppo(d: dict[str, Any]) -> dict[str, Any]:
    """A recorded PPO config (a ``trial.json`` spec's ``ppo``, which keeps the keys trial
    ids hash: :func:`robench.spec.ppo_id_fields`) in the config's own keys, which
    :meth:`robench.ppo.config.PPOConfig.from_dict` reads: ``normalize_advantage`` and
    ``advantage_scope`` become the one ``advantage_norm``.

    Raises:
        FieldError: a recorded value neither key can have, or a combination no rule has.
    """
    if "normalize_advantage" not in d and "advantage_scope" not in d:
        return dict(d)
    from robench._typing import FieldError, coerce_fields

    d = dict(d)
    legacy = coerce_fields(
        _ReplacedAdvantageKeys,
        {k: d.pop(k) for k in ("normalize_advantage", "advantage_scope") if k in d},
    )
    on, scope = legacy.get("normalize_advantage", True), legacy.get("advantage_scope", "batch")
    if scope not in ("batch", "minibatch"):
        raise FieldError("advantage_scope", "must be 'batch' or 'minibatch'")
    norm = d.get("advantage_norm")
    if not on:
        d["advantage_norm"] = "none"  # no rule ever acted without normalize_advantage
    elif scope == "minibatch":
        if norm not in (None, "batch", "minibatch"):
            raise FieldError(
                "advantage_norm",
                f"{norm!r} standardises the whole batch; it cannot be per minibatch "
                "(advantage_scope: minibatch)",
            )
        d["advantage_norm"] = "minibatch"
    return d


@dataclass
class _ReplacedAdvantageKeys:
    """The two recorded keys :func:`migrate_ppo` reads, typed for their coercion."""

    normalize_advantage: bool = True
    advantage_scope: str = "batch"


class RecordError(ValueError):
    """A ``trial.json`` that is missing, does not parse or has no spec; the message says which."""


def record_text(info: dict[str, Any]) -> str:
    """The text of a ``trial.json`` holding ``info`` (its format filled in): the one
    serialiser, so every writer produces the same bytes for the same record."""
    return json.dumps({"format": STORE_FORMAT, **info}, indent=2, sort_keys=True) + "\n"


def _task_version(task_id: Any) -> int | None:
    if not isinstance(task_id, str) or "-v" not in task_id:
        return None
    tail = task_id.rsplit("-v", 1)[1]
    return int(tail) if tail.isdigit() else None


def _number(value: Any) -> float | None:
    return float(value) if is_number(value) else None


@dataclass(frozen=True)
class TrialRecord:
    """The typed content of one ``trial.json`` (any format, migrated to the current one)."""

    trial_id: str
    spec: dict[str, Any]
    """The resolved spec (:meth:`robench.trial.TrialSpec.resolve`; a failed trial's is the
    unresolved ``to_dict``)."""
    status: str = ""
    """``done`` or ``failed``; ``""`` when the record does not say (``robench train``'s)."""
    format: int = STORE_FORMAT
    """The store format it was written in (0 for files without one)."""
    versions: Versions | None = None
    """The declared versions it ran under; None when unknown (a format-0 record whose source
    hash was never mapped, :data:`robench.versions.MIGRATED_SOURCE_HASHES`)."""
    source_hash: str | None = None
    """Hash of the computing source that ran it (provenance and checkpoints only)."""
    k: float | None = None
    env_steps: int | None = None
    episodes: int | None = None
    iterations: int | None = None
    train_seconds: float | None = None
    eval_seconds: float | None = None
    test_sets: dict[str, dict[str, float]] = field(default_factory=dict)
    """Summary (``E0``, ``E1``, ``E21``, ``worst10``) per test set."""
    provenance: dict[str, Any] = field(default_factory=dict)
    data: dict[str, Any] = field(default_factory=dict, repr=False)
    """The whole parsed file, for fields this record does not type."""

    # --- derived -------------------------------------------------------------------------------
    @property
    def method(self) -> str | None:
        value = self.spec.get("method")
        return value if isinstance(value, str) else None

    @property
    def task_id(self) -> str | None:
        value = self.spec.get("task")
        return value if isinstance(value, str) else None

    @property
    def task(self) -> str | None:
        """The task's name without its version (``hopper``)."""
        tid = self.task_id
        return None if tid is None else tid.rsplit("-v", 1)[0]

    @property
    def seed(self) -> int | None:
        value = self.spec.get("seed")
        return value if isinstance(value, int) else None

    @property
    def evaluation(self) -> dict[str, Any]:
        """The spec's test protocol (``{}`` when it lacks one)."""
        ev = self.spec.get("evaluation")
        return ev if isinstance(ev, dict) else {}

    @property
    def test_set_names(self) -> list[str]:
        """The test sets the spec lists (in-range when it predates test sets)."""
        sets = self.evaluation.get("test_sets", [IN_RANGE])
        if isinstance(sets, str):
            return [sets]
        return [s for s in sets if isinstance(s, str)] if isinstance(sets, list) else []

    @property
    def test(self) -> dict[str, float]:
        """The summary on the paper's test set (in-range), ``{}`` when it has none."""
        return self.test_sets.get(IN_RANGE, {})

    @property
    def report_k(self) -> float:
        """k of the training curve's E_k column (1, its value before the spec recorded it)."""
        value = _number(self.spec.get("report_k"))
        return 1.0 if value is None else value

    # --- reading -------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, info: Any, trial_id: str | None = None) -> TrialRecord:
        """The record of a parsed ``trial.json``; raises :class:`RecordError` without a spec."""
        if not isinstance(info, dict):
            raise RecordError("trial.json does not hold an object")
        spec = info.get("spec")
        if not isinstance(spec, dict):
            raise RecordError("trial.json has no spec")
        fmt = info.get("format", 0)
        fmt = fmt if is_integer(fmt) else 0
        provenance = info.get("provenance") if isinstance(info.get("provenance"), dict) else {}
        source = provenance.get("source_hash", info.get("code_version"))
        source = source if isinstance(source, str) else None
        versions = Versions.from_dict(info.get("versions"))
        if versions is None and fmt == 0 and source in MIGRATED_SOURCE_HASHES:
            task_version = _task_version(spec.get("task"))
            if task_version is not None:  # every method was at version 0 then
                versions = Versions(MIGRATED_SOURCE_HASHES[source], 0, task_version)
        test_sets = info.get("test_sets")
        if not isinstance(test_sets, dict):  # format 0 before test sets: the in-range summary
            test_sets = {IN_RANGE: info["test"]} if isinstance(info.get("test"), dict) else {}
        test_sets = {
            str(name): {m: float(v) for m, v in summary.items() if _number(v) is not None}
            for name, summary in test_sets.items()
            if isinstance(summary, dict)
        }
        ints = {
            name: int(info[name]) if _number(info.get(name)) is not None else None
            for name in ("env_steps", "episodes", "iterations")
        }
        tid = info.get("trial_id")
        return cls(
            trial_id=tid if isinstance(tid, str) else (trial_id or ""),
            spec=spec,
            status=info.get("status") if isinstance(info.get("status"), str) else "",
            format=fmt,
            versions=versions,
            source_hash=source,
            k=_number(info.get("k")),
            train_seconds=_number(info.get("train_seconds")),
            eval_seconds=_number(info.get("eval_seconds")),
            test_sets=test_sets,
            provenance=provenance,
            data=info,
            **ints,
        )

    @classmethod
    def read(cls, folder: str | Path) -> TrialRecord:
        """The record in ``folder/trial.json``; raises :class:`RecordError` when it is missing,
        does not parse or has no spec."""
        folder = Path(folder)
        try:
            info = json.loads((folder / TRIAL_JSON).read_text())
        except OSError:
            raise RecordError("trial.json is missing or does not parse") from None
        except ValueError:
            raise RecordError("trial.json is missing or does not parse") from None
        return cls.from_dict(info, folder.name)

    @classmethod
    def read_or_none(cls, folder: str | Path) -> TrialRecord | None:
        """:meth:`read`, or None where it raises."""
        try:
            return cls.read(folder)
        except RecordError:
            return None
