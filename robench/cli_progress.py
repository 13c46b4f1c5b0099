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


class TrainProgress:
    """A bar over env steps with the iteration, mean return, E_k and an ETA."""

    def __init__(self, console: Console, budget_env_steps: int, title: str) -> None:
        self.progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("env steps"),
            TextColumn("{task.fields[stats]}"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=console,
            transient=False,
        )
        self.task_id = self.progress.add_task(title, total=budget_env_steps, stats="")

    def __enter__(self) -> TrainProgress:
        self.progress.start()
        return self

    def __exit__(self, *exc) -> None:
        self.progress.stop()

    def update(self, row: dict[str, Any]) -> None:
        stats = (
            f"it {row['iteration']}  return {row['mean_return']:.1f}  "
            f"E{row['k']:g} {row['e_k']:.1f}"
        )
        completed = min(row["env_steps"], row["budget_env_steps"])
        self.progress.update(self.task_id, completed=completed, stats=stats)

    def evaluating(self) -> None:
        self.progress.update(self.task_id, stats="evaluated on the test set and the grid")
