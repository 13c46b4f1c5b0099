"""The rich progress display of a training run (kept apart from the CLI dispatcher)."""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


def _label(trial, sep: str = " ") -> str:
    """A trial (:class:`robench.spec.Trial`) as people name it: ``db-uor k=21 hopper seed 4``."""
    k = "" if trial.k is None else f" k={trial.k:g}"
    return f"{trial.spec.method}{k}{sep}{trial.spec.task}{sep}seed {trial.seed}"


class TrainProgress:
    """``robench train``'s progress: the trial named on a line of its own, then, in a
    terminal, a bar over the budget (env steps, iterations or episodes) with the amount done,
    the iteration, mean return, E_k and an ETA, within 80 columns; in a pipe or a file, a
    plain line at every tenth of the budget instead (a bar there printed one cut line).

    On one row, the name, the bar and six columns were cut at 80 columns
    (``━━ 20… env steps it 5 return 78.0 E1 57.4 0… ETA 0:0…``)."""

    def __init__(self, console: Console, budget, title: str) -> None:
        self.console, self.title = console, title
        self.unit = budget.unit.replace("_", " ")
        self.amount = budget.amount
        self.tenths_said = 0
        self.progress = None
        if console.is_terminal:
            self.progress = Progress(
                BarColumn(bar_width=16),
                TextColumn("{task.fields[done]}"),
                TextColumn("{task.fields[stats]}"),
                TextColumn("ETA"),
                TimeRemainingColumn(),
                console=console,
                transient=False,
            )
            self.task_id = self.progress.add_task(
                title, total=budget.amount, done=self._done(0, budget.amount), stats=""
            )

    def _done(self, used: float, amount: float) -> str:
        return f"{_amount(used, amount)}/{_amount(amount)} {self.unit}"

    def __enter__(self) -> TrainProgress:
        self.console.print(
            f"[bold]training {self.title}[/]: {self.amount:,} {self.unit}", highlight=False
        )
        if self.progress is not None:
            self.progress.start()
        return self

    def __exit__(self, *exc) -> None:
        if self.progress is not None:
            self.progress.stop()

    def update(self, row: dict[str, Any]) -> None:
        stats = (
            f"it {row['iteration']}  return {row['mean_return']:.1f}  "
            f"E{row['k']:g} {row['e_k']:.1f}"
        )
        used, amount = min(row["budget_used"], row["budget_amount"]), row["budget_amount"]
        self.unit = row["budget_unit"].replace("_", " ")
        if self.progress is not None:
            self.progress.update(
                self.task_id,
                completed=used,
                total=amount,
                done=self._done(used, amount),
                stats=stats,
            )
            return
        tenths = int(10 * used / amount) if amount else 10
        if tenths > self.tenths_said:
            self.tenths_said = tenths
            self.console.print(
                f"  {self._done(row['budget_used'], amount)}  {stats}",
                highlight=False,
                markup=False,
                soft_wrap=True,
            )

    def evaluating(self) -> None:
        if self.progress is not None:
            self.progress.update(self.task_id, stats="evaluating")
        else:
            self.console.print("  evaluating on the test sets and the grid", highlight=False)


class SuiteProgress:
    """A bar over trials, and one line per running trial with its env steps, plus an ETA."""

    def __init__(self, console: Console) -> None:
        self.console = console
        self.progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[unit]}"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=console,
        )
        self.rows: dict[str, Any] = {}
        self.labels: dict[str, str] = {}
        self.overall = None
        self.failed = 0

    def __enter__(self) -> SuiteProgress:
        self.progress.start()
        return self

    def __exit__(self, *exc) -> None:
        self.progress.stop()

    def start(self, todo, skipped: int) -> None:
        total = len(todo) + skipped
        self.overall = self.progress.add_task(
            "[bold]trials", total=total, completed=skipped, unit="done"
        )
        for tid, spec in todo:
            self.labels[tid] = "  " + _label(spec, " · ")

    def trial_progress(self, trial_id: str, row: dict[str, Any]) -> None:
        if trial_id not in self.rows:
            label = self.labels.get(trial_id, trial_id)
            if row.get("iteration", 0) > 0:  # its first row is not iteration 0: resumed
                label += f" (resumed at {row['budget_used'] / row['budget_amount']:.0%})"
            self.rows[trial_id] = self.progress.add_task(
                label,
                total=row["budget_amount"],
                unit=row["budget_unit"].replace("_", " "),
            )
        completed = min(row["budget_used"], row["budget_amount"])
        self.progress.update(self.rows[trial_id], completed=completed)

    def finished(self, trial_id: str, status: str) -> None:
        if trial_id in self.rows:
            self.progress.remove_task(self.rows.pop(trial_id))
        if status != "done":
            self.failed += 1
            self.console.print(
                f"[red]failed[/] {self.labels.get(trial_id, trial_id).strip()} "
                f"({trial_id}): see its error.txt"
            )
        self.progress.advance(self.overall)


def _amount(value: float, scale: float | None = None) -> str:
    """``1.88M`` for env steps and episodes past a million, ``20k`` past ten thousand, whole
    numbers below. With ``scale`` (the budget it counts towards), in the budget's unit, so
    that a progress reads ``3.7k/20k`` and ``0.42M/8M``, never ``3,685/20k``."""
    scale = value if scale is None else scale
    if scale >= 1e6:
        return _trimmed(f"{value / 1e6:.2f}") + "M"
    if scale >= 1e4:
        return _trimmed(f"{value / 1e3:.{1 if value < 1e4 else 0}f}") + "k"
    return f"{value:,.0f}"


def _trimmed(number: str) -> str:
    """``0.40`` → ``0.4``, ``2.00`` → ``2``, ``10`` stays ``10``."""
    return number.rstrip("0").rstrip(".") if "." in number else number


def format_clock(seconds: float) -> str:
    """``1:17`` (minutes) under an hour, ``5:31:00`` beyond."""
    seconds = max(0, round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class LogProgress:
    """The progress of a suite as plain lines, for a pipe or a log file: one when the run
    starts, one per finished trial, and every ``every`` seconds one per running trial and
    one for the suite, each starting with the time of day, e.g.
    ``12:04:31  dr-g humanoid seed 2  1.88M / 10M env steps  1,960/s  ETA 1:17``.
    ``every=0``: the start, finished trials and the end only."""

    def __init__(self, console: Console, every: float = 60.0, clock=None) -> None:
        import time

        self.console, self.every = console, every
        self.clock = clock or time.time
        self.labels: dict[str, str] = {}
        self.seen: dict[str, tuple[float, float]] = {}  # first (time, budget used) seen
        self.rows: dict[str, dict[str, Any]] = {}
        self.started = self.last = 0.0
        self.total = self.done = self.failed = 0

    def _print(self, text: str) -> None:
        import time

        stamp = time.strftime("%H:%M:%S", time.localtime(self.clock()))
        self.console.print(f"{stamp}  {text}", highlight=False, markup=False, soft_wrap=True)

    def __enter__(self) -> LogProgress:
        return self

    def __exit__(self, *exc) -> None:
        pass

    def start(self, todo, skipped: int) -> None:
        self.started = self.last = self.clock()
        self.total, self.done = len(todo) + skipped, skipped
        self.labels.update((tid, _label(spec)) for tid, spec in todo)
        self._print(f"trials: {len(todo)} to run, {skipped} already done, of {self.total}")

    def _line(self, trial_id: str, now: float) -> str:
        row = self.rows[trial_id]
        used, amount = row["budget_used"], row["budget_amount"]
        unit = row["budget_unit"].replace("_", " ")
        t0, used0 = self.seen[trial_id]
        text = f"{self.labels.get(trial_id, trial_id)}  {_amount(used, amount)} / "
        text += f"{_amount(amount)} {unit}"
        if now > t0 and used > used0:
            rate = (used - used0) / (now - t0)
            text += f"  {rate:,.0f}/s  ETA {format_clock((amount - used) / rate)}"
        return text

    def trial_progress(self, trial_id: str, row: dict[str, Any]) -> None:
        now = self.clock()
        self.seen.setdefault(trial_id, (now, row["budget_used"]))
        self.rows[trial_id] = row
        if self.every > 0 and now - self.last >= self.every:
            self.last = now
            for tid in list(self.rows):
                self._print(self._line(tid, now))
            running = len(self.rows)
            self._print(
                f"trials: {self.done} done, {running} running, of {self.total} "
                f"({format_clock(now - self.started)} so far)"
            )

    def finished(self, trial_id: str, status: str) -> None:
        now = self.clock()
        self.rows.pop(trial_id, None)
        t0 = self.seen.pop(trial_id, (now, 0))[0]
        self.done += 1
        label = self.labels.get(trial_id, trial_id)
        if status == "done":
            self._print(
                f"done    {label} ({trial_id}) in {format_clock(now - t0)}  "
                f"[{self.done}/{self.total}]"
            )
        else:
            self.failed += 1
            self._print(
                f"FAILED  {label} ({trial_id}): see its error.txt  [{self.done}/{self.total}]"
            )


class QuietProgress(LogProgress):
    """No progress at all (``--quiet``): failures, warnings and the summary only."""

    def start(self, todo, skipped: int) -> None:
        self.labels.update((tid, _label(spec)) for tid, spec in todo)

    def trial_progress(self, trial_id: str, row: dict[str, Any]) -> None:
        pass

    def finished(self, trial_id: str, status: str) -> None:
        if status != "done":
            self._print(
                f"FAILED  {self.labels.get(trial_id, trial_id)} ({trial_id}): see its error.txt"
            )


def suite_progress(console: Console, quiet: bool = False, every: float = 60.0):
    """The progress display of ``robench run``: live bars in a terminal, plain timestamped
    lines in a pipe or a file, nothing but failures with ``quiet``."""
    if quiet:
        return QuietProgress(console, every)
    if console.is_terminal:
        return SuiteProgress(console)
    return LogProgress(console, every)
