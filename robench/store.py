"""The results store: ``<results>/<suite>/<trial_id>/`` folders written by the driver alone.

A finished trial holds ``trial.json``, ``curve.csv``, ``eval.csv``, ``grid.csv``,
``policy.npz`` and, written last, ``DONE``. A failed trial holds ``trial.json`` (its spec and
provenance), ``error.txt`` (the traceback) and ``FAILED``. Every file is written through a
temporary file and a rename, and ``DONE`` only after everything else, so a crash at any moment
leaves no half-written trial that looks done; such a folder is simply run again.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pandas as pd

from robench.trial import write_atomic

__all__ = ["TrialStore", "load_eval", "load_trials"]

DONE, FAILED = "DONE", "FAILED"


class TrialStore:
    """The store of one suite: ``<root>/<suite>/``."""

    def __init__(self, root: str | Path, suite: str) -> None:
        self.root = Path(root)
        self.dir = self.root / suite

    def path(self, trial_id: str) -> Path:
        return self.dir / trial_id

    def is_done(self, trial_id: str) -> bool:
        return (self.path(trial_id) / DONE).exists()

    def done_ids(self) -> set[str]:
        if not self.dir.exists():
            return set()
        return {p.parent.name for p in self.dir.glob(f"*/{DONE}")}

    def _fresh(self, trial_id: str) -> Path:
        """An empty folder for the trial (a leftover of an interrupted attempt is cleared)."""
        out = self.path(trial_id)
        if out.exists():
            shutil.rmtree(out)
        out.mkdir(parents=True)
        return out

    def write_done(self, payload: dict[str, Any]) -> Path:
        """Store a finished trial from a worker's payload (see ``executors.execute``)."""
        out = self._fresh(payload["trial_id"])
        write_atomic(out / "curve.csv", payload["curve_csv"])
        write_atomic(out / "eval.csv", payload["eval_csv"])
        if payload.get("grid_csv") is not None:
            write_atomic(out / "grid.csv", payload["grid_csv"])
        write_atomic(out / "policy.npz", payload["policy_npz"])
        write_atomic(out / "trial.json", json.dumps(payload["info"], indent=2, sort_keys=True))
        write_atomic(out / DONE, "")
        return out

    def write_failed(self, payload: dict[str, Any]) -> Path:
        """Store a failed trial: its spec, its traceback and the FAILED marker."""
        out = self._fresh(payload["trial_id"])
        write_atomic(out / "trial.json", json.dumps(payload["info"], indent=2, sort_keys=True))
        write_atomic(out / "error.txt", payload["error"])
        write_atomic(out / FAILED, "")
        return out


def _status(path: Path) -> str:
    if (path / DONE).exists():
        return "done"
    if (path / FAILED).exists():
        return "failed"
    return "incomplete"


def load_trials(root: str | Path, suite: str | None = None) -> pd.DataFrame:
    """One row per trial folder under ``root`` (or ``root/<suite>``).

    Columns: ``suite``, ``trial_id``, ``status`` (done, failed, incomplete), ``method``,
    ``task``, ``seed``, ``k``, ``env_steps``, the test summary (``E0``, ``E1``, ``E21``,
    ``worst10``) and ``path``.
    """
    root = Path(root)
    suites = (
        [root / suite]
        if suite
        else sorted(p for p in root.iterdir() if p.is_dir())
        if (root.exists())
        else []
    )
    rows = []
    for sdir in suites:
        if not sdir.is_dir():
            continue
        for tdir in sorted(p for p in sdir.iterdir() if p.is_dir()):
            info_path = tdir / "trial.json"
            if not info_path.exists():
                rows.append(
                    {
                        "suite": sdir.name,
                        "trial_id": tdir.name,
                        "status": "incomplete",
                        "path": str(tdir),
                    }
                )
                continue
            info = json.loads(info_path.read_text())
            spec = info.get("spec", {})
            row = {
                "suite": sdir.name,
                "trial_id": tdir.name,
                "status": _status(tdir),
                "method": spec.get("method"),
                "task": spec.get("task", "").rsplit("-v", 1)[0] or None,
                "seed": spec.get("seed"),
                "k": info.get("k"),
                "env_steps": info.get("env_steps"),
                "path": str(tdir),
            }
            row.update(info.get("test", {}))
            rows.append(row)
    return pd.DataFrame(rows)


def load_eval(root: str | Path, suite: str | None = None) -> pd.DataFrame:
    """Every finished trial's eval.csv, one row per test episode, with the trial's columns."""
    trials = load_trials(root, suite)
    if trials.empty:
        return pd.DataFrame()
    frames = []
    for row in trials[trials["status"] == "done"].itertuples():
        df = pd.read_csv(Path(row.path) / "eval.csv")
        for col in ("suite", "trial_id", "method", "task", "seed", "k"):
            df[col] = getattr(row, col)
        frames.append(df)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
