"""Top-level functions of the public API."""

from __future__ import annotations

import re

from robench.registry import tasks
from robench.task import Task

__all__ = ["catalogue", "list_tasks", "make_task"]


def make_task(name: str) -> Task:
    """The registered task called ``name`` (``"hopper"``, ``"half-cheetah"``, …), or one at a
    given version by its id (``"ant-v0"``: :meth:`Task.at_version`, what a stored trial
    records).

    Raises:
        robench.registry.UnknownNameError: no such task, or no such version of it; the message
            suggests close names.
    """
    versioned = re.fullmatch(r"(.+)-v(\d+)", name)
    if versioned and name not in tasks and versioned.group(1) in tasks:
        return make_task(versioned.group(1)).at_version(int(versioned.group(2)))
    obj = tasks.get(name)
    task = obj() if isinstance(obj, type) else obj
    if not isinstance(task, Task):
        raise TypeError(f"task plugin {name!r} is a {type(task).__name__}, not a robench.Task")
    return task


def list_tasks() -> list[Task]:
    """Every registered task, sorted by name (loads each plugin)."""
    return [make_task(n) for n in tasks.names()]


def catalogue() -> dict:
    """Every registered task and method as plain data (what ``robench list`` shows, and its
    ``--format json``), each task with its test sets (name → parameter → distribution)."""
    import dataclasses

    from robench.registry import methods

    out_tasks = []
    for task in list_tasks():
        out_tasks.append(
            {
                "name": task.name,
                "id": task.id,
                "gym_id": getattr(task, "gym_id", None),
                "max_episode_steps": task.max_episode_steps,
                "terminates_early": task.terminates_early,
                "description": task.description,
                "parameters": [
                    {
                        "name": p.name,
                        "label": p.label,
                        "low": p.low,
                        "high": p.high,
                        "uniform": task.uniform.describe(p.name),
                        "dist": task.dist.describe(p.name),
                    }
                    for p in task.space.params
                ],
                "test_sets": {
                    name: {p: dist.describe(p) for p in dist.box.names}
                    for name, dist in task.test_sets().items()
                },
            }
        )
    out_methods = []
    for name in methods.names():
        obj = methods.get(name)
        doc = (obj.__doc__ or "").strip().splitlines()
        config = getattr(obj, "Config", None)
        fields = dataclasses.fields(config) if config else []
        out_methods.append(
            {
                "name": name,
                "trains_on": {"uniform": "uniform", "dist": "D"}.get(
                    getattr(obj, "trains_on", ""), ""
                ),
                "uses_k": bool(getattr(obj, "uses_k", False)),
                "settings": {f.name: f.default for f in fields if f.name != "k"},
                "summary": doc[0] if doc else "",
            }
        )
    return {"tasks": out_tasks, "methods": out_methods}
