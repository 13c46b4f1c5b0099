"""Running a suite: skip what is done, execute the rest, store each result as it arrives."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from robench.store import TrialStore
from robench.suite import Suite
from robench.trial import write_atomic

__all__ = ["RunSummary", "run_suite"]


@dataclass
class RunSummary:
    """What a run did."""

    total: int
    skipped: int
    done: int = 0
    failed: int = 0
    seconds: float = 0.0
    failed_ids: list[str] = field(default_factory=list)


class RunEvents:
    """Hooks a progress display implements (all optional)."""

    def start(self, todo: list[tuple[str, Any]], skipped: int) -> None: ...
    def trial_progress(self, trial_id: str, row: dict[str, Any]) -> None: ...
    def finished(self, trial_id: str, status: str) -> None: ...


def run_suite(
    suite: Suite,
    results: str | Path,
    executor,
    events: RunEvents | None = None,
    on_stored: Callable[[str, str], None] | None = None,
) -> RunSummary:
    """Run every trial of ``suite`` whose DONE marker is missing under ``results/<suite>/``.

    Returns:
        The :class:`RunSummary`. A finished suite returns at once, training nothing.
    """
    events = events or RunEvents()
    store = TrialStore(results, suite.name)
    ids = [(t.trial_id(), t) for t in suite.trials]
    done_before = store.done_ids()
    todo = [(tid, t) for tid, t in ids if tid not in done_before]
    summary = RunSummary(total=len(ids), skipped=len(ids) - len(todo))
    events.start(todo, summary.skipped)
    if not todo:
        return summary
    store.dir.mkdir(parents=True, exist_ok=True)
    manifest = {
        "suite": suite.name,
        "source": str(suite.path) if suite.path else None,
        "trials": {tid: t.to_dict() for tid, t in ids},
    }
    write_atomic(store.dir / "suite.json", json.dumps(manifest, indent=1, sort_keys=True))
    t0 = time.perf_counter()
    for payload in executor.run([t.to_dict() for _, t in todo], progress=events.trial_progress):
        if payload["status"] == "done":
            store.write_done(payload)
            summary.done += 1
        else:
            store.write_failed(payload)
            summary.failed += 1
            summary.failed_ids.append(payload["trial_id"])
        events.finished(payload["trial_id"], payload["status"])
        if on_stored is not None:
            on_stored(payload["trial_id"], payload["status"])
    summary.seconds = time.perf_counter() - t0
    return summary
