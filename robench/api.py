"""Top-level functions of the public API."""

from __future__ import annotations

from robench.registry import tasks
from robench.task import Task

__all__ = ["list_tasks", "make_task"]


def make_task(name: str) -> Task:
    """The registered task called ``name`` (``"hopper"``, ``"half-cheetah"``, …).

    Raises:
        robench.registry.UnknownNameError: no such task; the message suggests close names.
    """
    obj = tasks.get(name)
    task = obj() if isinstance(obj, type) else obj
    if not isinstance(task, Task):
        raise TypeError(f"task plugin {name!r} is a {type(task).__name__}, not a robench.Task")
    return task


def list_tasks() -> list[Task]:
    """Every registered task, sorted by name (loads each plugin)."""
    return [make_task(n) for n in tasks.names()]
