"""How a report names and orders what it shows.

Labels come from the plugins themselves (``Method.label``, ``Task.label``), so a method or task
from a plugin reads well in every table and figure; a name whose plugin is not loaded (a store
from elsewhere) is shown as it is. The order is the paper's for its own methods and tasks, then
any other by name.
"""

from __future__ import annotations

from robench.task import IN_RANGE, OUT_OF_RANGE

__all__ = [
    "METHOD_ORDER",
    "TASK_ORDER",
    "TEST_SET_ORDER",
    "method_label",
    "ordered",
    "task_label",
    "without_uor",
]

METHOD_ORDER = ["dr-u", "dr-g", "epopt", "mrpo", "db-uor", "df-uor"]
TASK_ORDER = ["reacher", "hopper", "half-cheetah", "humanoid", "ant", "walker2d"]
TEST_SET_ORDER = [IN_RANGE, OUT_OF_RANGE]  # then any other set, by name


_LABELS: dict[tuple[str, str], str] = {}  # found labels only: a plugin may load later


def _label(kind: str, name: str) -> str:
    key = (kind, name)
    if key not in _LABELS:
        try:
            if kind == "method":
                from robench.registry import methods

                label = getattr(methods.get(name), "label", None)
            else:
                from robench.api import make_task

                label = getattr(make_task(name), "label", None)
        except Exception:  # an unknown name, or a plugin that fails to load: show the name
            return name
        if not (isinstance(label, str) and label):
            return name
        _LABELS[key] = label
    return _LABELS[key]


def method_label(name: str) -> str:
    """The method's display name (``DB-UOR``): its class's ``label``, else ``name``."""
    return _label("method", name)


def task_label(name: str) -> str:
    """The task's display name (``HalfCheetah``): its ``label``, else ``name``."""
    return _label("task", name)


def ordered(values, order) -> list[str]:
    """``values`` once each, those in ``order`` first in its order, then the rest by name."""
    values = list(dict.fromkeys(values))
    return [v for v in order if v in values] + sorted(v for v in values if v not in order)


def without_uor(title: str) -> str:
    """A table or figure title without its words on the k of UOR methods, for a report that
    has none (a suite without them once read "(UOR methods trained at k = 0; paper Table 3)")."""
    import re

    title = re.sub(r" \(UOR[^;)]*\)", "", title)  # "(UOR at k = 21)" whole
    return re.sub(r"\(UOR[^;]*; ", "(", title)  # "(UOR at k = 1; paper Table 2)"
