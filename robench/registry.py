"""Lazy plugin registries for methods and tasks.

A plugin is named in exactly one place: an entry point of an installed package (group
``robench.methods`` or ``robench.tasks``) or, for code that is not installed (a notebook, a
script), the :meth:`Registry.register` decorator. Nothing is imported until a plugin is asked
for by name, so ``import robench`` stays instant and a broken plugin breaks only itself.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable
from importlib.metadata import EntryPoint, entry_points
from typing import Any, Generic, TypeVar

__all__ = ["Registry", "UnknownNameError", "did_you_mean", "methods", "tasks"]

T = TypeVar("T")


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest choices, else ``"; choose from a, b"``."""
    choices = sorted(choices)
    close = difflib.get_close_matches(name, choices, n=3, cutoff=0.5)
    if close:
        return "; did you mean " + " or ".join(repr(c) for c in close) + "?"
    return "; choose from " + ", ".join(choices) if choices else ""


class UnknownNameError(KeyError, ValueError):
    """A name that no plugin carries. The message suggests the closest names."""

    def __str__(self) -> str:  # KeyError would print the message in quotes
        return str(self.args[0])


class Registry(Generic[T]):
    """Named plugins of one kind, loaded on first use.

    Args:
        kind: What the plugins are (``"task"``, ``"method"``), for error messages.
        group: The entry-point group scanned for installed plugins.
    """

    def __init__(self, kind: str, group: str) -> None:
        self.kind = kind
        self.group = group
        self._local: dict[str, Any] = {}
        self._loaded: dict[str, Any] = {}

    def _entry_points(self) -> dict[str, EntryPoint]:
        return {ep.name: ep for ep in entry_points(group=self.group)}

    def register(self, name: str) -> Callable[[T], T]:
        """Decorator that registers an object (class, factory or instance) under ``name``.

        Example::

            @robench.registry.methods.register("my-method")
            class MyMethod(robench.Method): ...
        """

        def deco(obj: T) -> T:
            if name in self._local or name in self._entry_points():
                raise ValueError(f"{self.kind} {name!r} is already registered")
            self._local[name] = obj
            return obj

        return deco

    def unregister(self, name: str) -> None:
        """Remove a decorator-registered plugin (tests and notebooks)."""
        self._local.pop(name, None)
        self._loaded.pop(name, None)

    def names(self) -> list[str]:
        """All registered names, sorted, without loading anything."""
        return sorted(set(self._entry_points()) | set(self._local))

    def __contains__(self, name: object) -> bool:
        return name in self._local or name in self._entry_points()

    def get(self, name: str) -> T:
        """The plugin object registered under ``name``, importing it on first use.

        Raises:
            UnknownNameError: ``name`` is not registered; the message suggests close names.
        """
        if name in self._local:
            return self._local[name]
        if name in self._loaded:
            return self._loaded[name]
        eps = self._entry_points()
        if name not in eps:
            raise UnknownNameError(
                f"unknown {self.kind} {name!r}{did_you_mean(name, self.names())} "
                f"(`robench list` shows them all)"
            )
        obj = eps[name].load()
        self._loaded[name] = obj
        return obj


tasks: Registry = Registry("task", "robench.tasks")
methods: Registry = Registry("method", "robench.methods")
