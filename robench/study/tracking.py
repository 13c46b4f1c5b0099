"""TensorBoard logging of a study, written by the driver from the rows it already receives.

Workers never write to disk: the executors send every training iteration's curve row to the
driver (locally and from Ray), and the store's CSV files stay the source of truth. A
:class:`TensorBoardSink` is one more consumer of those rows, beside the progress display: one
TensorBoard run per trial, named so that a person finds it
(``<task>/<method>[-k<k>]/seed<seed>-<trial id>``), holding

- ``train/*``: the training curve (mean return, E_k, E_1, worst 10%), ``weights/*`` (kept
  fraction, ESS, largest weight share) and ``ppo/*`` (entropy, losses, approximate KL), at
  the env steps sampled so far;
- ``validation/*``: the held-out curve (``evaluation.curve``) in the registry's curve
  metrics (the paper's E_0, E_1 and worst 10%), each point as training measures it (the rows
  carry its returns), so a run's cards show it learn;
- ``test/<set>/*``: the finished trial's test metrics, at its last step, and ``test/summary``,
  the same as a table in the Text tab (a single point is all but invisible on a line chart).

A resumed trial does not write duplicate steps: its writer opens with ``purge_step`` at the
first step it writes, which hides what an interrupted run wrote past its checkpoint
(TensorBoard's own mechanism). The writer is ``tensorboardX`` (``pip install
robench[tracking]``), imported only when a sink is made.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from robench._typing import is_number
from robench.folder import CURVE, TRIAL_JSON, VALIDATION

__all__ = ["TRAIN_SCALARS", "TensorBoardSink", "export_store", "run_name", "test_summary_markdown"]

TRAIN_SCALARS = {  # curve.csv column -> TensorBoard tag
    "mean_return": "train/mean_return",
    "e_k": "train/e_k",
    "e1": "train/e1",
    "worst10": "train/worst10",
    "kept_fraction": "weights/kept_fraction",
    "ess": "weights/ess",
    "max_weight_share": "weights/max_weight_share",
    "entropy": "ppo/entropy",
    "policy_loss": "ppo/policy_loss",
    "value_loss": "ppo/value_loss",
    "approx_kl": "ppo/approx_kl",
}


def _writer_class():
    try:
        from tensorboardX import SummaryWriter
    except ImportError:
        raise ImportError(
            "TensorBoard logging needs tensorboardX: pip install 'robench[tracking]' "
            "(make installs it)"
        ) from None
    return SummaryWriter


def run_name(spec: dict[str, Any], trial_id: str) -> str:
    """``hopper/db-uor-k21/seed2-1f422a8c68c3`` of a trial's spec (``TrialSpec.to_dict``)."""
    k = spec.get("method_config", {}).get("k")
    method = spec["method"] + ("" if k is None else f"-k{float(k):g}")
    return f"{spec['task']}/{method}/seed{spec['seed']}-{trial_id}"


def _finite(value: Any) -> float | None:
    if is_number(value) and np.isfinite(value):
        return float(value)
    return None


class TensorBoardSink:
    """Writes each trial's rows into its own run under ``logdir`` as the driver receives them.

    Args:
        logdir: The TensorBoard log folder (``tensorboard --logdir LOGDIR``).
        specs: ``trial id → TrialSpec.to_dict()`` of the trials that may run.
    """

    def __init__(self, logdir: str | Path, specs: dict[str, dict[str, Any]]) -> None:
        self.logdir = Path(logdir)
        self.specs = specs
        self._writer_cls = _writer_class()
        self._writers: dict[str, Any] = {}
        self.last_step: dict[str, int] = {}
        self.validation_steps: dict[str, set[int]] = {}
        """The held-out points written as training went, which the end does not repeat."""

    def _writer(self, trial_id: str, first_step: int):
        if trial_id not in self._writers:
            path = self.logdir / run_name(self.specs[trial_id], trial_id)
            # a suffix of its own: two writers of one run in one second never share a file
            suffix = f".{time.time_ns()}"
            self._writers[trial_id] = self._writer_cls(
                str(path), purge_step=int(first_step), flush_secs=30, filename_suffix=suffix
            )
        return self._writers[trial_id]

    def trial_progress(self, trial_id: str, row: dict[str, Any]) -> None:
        """One iteration's curve row (``env_steps`` is the step)."""
        if trial_id not in self.specs or "env_steps" not in row:
            return
        step = int(row["env_steps"])
        writer = self._writer(trial_id, step)
        for column, tag in TRAIN_SCALARS.items():
            value = _finite(row.get(column))
            if value is not None:
                writer.add_scalar(tag, value, step)
        if "validation_env_steps" in row:  # this iteration measured a held-out point
            at = int(row["validation_env_steps"])
            _write_validation(writer, row.get("validation_returns", ()), at)
            self.validation_steps.setdefault(trial_id, set()).add(at)
        self.last_step[trial_id] = step

    def finished(self, trial_id: str, folder: Path | None) -> None:
        """A trial stored: its held-out curve and test metrics from its folder, then close."""
        if trial_id not in self.specs:
            return
        if folder is not None and (folder / TRIAL_JSON).exists():
            write_results(self, trial_id, folder)
        writer = self._writers.pop(trial_id, None)
        if writer is not None:
            writer.close()

    def close(self) -> None:
        for writer in self._writers.values():
            writer.close()
        self._writers.clear()


def _write_validation(writer, returns, step: int) -> None:
    """A held-out point's ``validation/<metric>`` scalars: the registry's curve metrics
    (:func:`robench.stats.registry.curve_metrics`) of its returns."""
    from robench.stats.registry import curve_metrics

    returns = np.asarray(returns, dtype=np.float64)
    if not len(returns):
        return
    for entry in curve_metrics():
        value = _finite(entry(returns))
        if value is not None:
            writer.add_scalar(f"validation/{entry.name}", value, step)


def write_results(sink: TensorBoardSink, trial_id: str, folder: Path) -> None:
    """The held-out curve (``validation.csv``) and the test metrics of a stored trial."""
    import pandas as pd

    from robench.record import TrialRecord

    record = TrialRecord.read_or_none(folder)
    last = sink.last_step.get(trial_id, record.env_steps if record else 0) or 0
    writer = sink._writer(trial_id, last)
    validation = folder / VALIDATION
    written = sink.validation_steps.get(trial_id, set())
    if validation.exists():
        frame = pd.read_csv(validation)
        for _, group in frame.groupby("point", sort=True):
            step = int(group["env_steps"].iloc[0])
            if step in written:
                continue  # written as training went
            _write_validation(writer, group["return"].to_numpy(), step)
    if record is not None:
        step = int(record.env_steps or last)
        for name, summary in record.test_sets.items():
            for metric, value in summary.items():
                writer.add_scalar(f"test/{name}/{metric}", float(value), step)
        if record.test_sets:
            writer.add_text("test/summary", test_summary_markdown(record.test_sets), step)


def test_summary_markdown(test_sets: dict[str, dict[str, float]]) -> str:
    """The final test metrics as a Markdown table, a row per test set (TensorBoard's Text
    tab renders it)."""
    metric_names = list(dict.fromkeys(m for summary in test_sets.values() for m in summary))
    lines = [
        "| test set | " + " | ".join(metric_names) + " |",
        "|---|" + "---:|" * len(metric_names),
    ]
    for name, summary in test_sets.items():
        cells = [f"{summary[m]:.1f}" if m in summary else "" for m in metric_names]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def export_store(suite_dir: str | Path, logdir: str | Path) -> int:
    """Write the event files of every finished trial of one suite's store (its curves, held-out
    curves and test metrics) into ``logdir``; returns how many trials were written. A trial
    written before is replaced, not doubled: its run's earlier event files are removed first."""
    import pandas as pd

    from robench.record import TrialRecord
    from robench.study.store import check_trial

    suite_dir = Path(suite_dir)
    folders = sorted(p for p in suite_dir.iterdir() if p.is_dir() and not p.name.startswith("."))
    records = {}
    for folder in folders:
        record = TrialRecord.read_or_none(folder)
        if record is not None and check_trial(folder)[0] == "done":
            records[folder.name] = (folder, record)
    specs = {
        tid: {
            "task": r.task,
            "method": r.method,
            "seed": r.seed,
            "method_config": {} if r.k is None else {"k": r.k},
        }
        for tid, (_, r) in records.items()
    }
    sink = TensorBoardSink(logdir, specs)
    for tid, (folder, _) in records.items():
        # the whole run is written again: its earlier event files go, so that TensorBoard
        # sees one file a run (a purge step alone leaves the old file beside the new one)
        run = Path(logdir) / run_name(specs[tid], tid)
        for old in run.glob("events.out.tfevents.*") if run.is_dir() else ():
            old.unlink()
        curve = pd.read_csv(folder / CURVE)
        for row in curve.to_dict("records"):
            sink.trial_progress(tid, row)
        sink.finished(tid, folder)
    sink.close()
    return len(records)
