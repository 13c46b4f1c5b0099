"""Type checks of config values read from YAML or the command line, before a dataclass is
built, so that a wrong type gets a one-line answer instead of a TypeError deep inside."""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import sys
import types
import typing
from typing import Any, Literal, Union, get_args, get_origin


class FieldError(ValueError):
    """A config value that is wrong, raised where the field is read: which field (a dotted
    path inside its config) and what is wrong with it, apart, so that a caller that knows
    where the config sits in a suite names the YAML path without parsing the message.

    ``str(error)`` is ``"field: problem"`` (or ``message`` where one is given), the line a
    direct caller has always read.
    """

    def __init__(self, field: str, problem: str, message: str | None = None) -> None:
        self.field = field
        """The field, dotted inside its config (``epsilon``, ``curve.every``); empty when the
        problem is the config's as a whole (a budget that names two units)."""
        self.problem = problem
        """What is wrong, without the field (``must be in (0, 1], got 1.5``)."""
        super().__init__(message or f"{field}: {problem}")

    def at(self, where: str) -> FieldError:
        """The same error named from one level up (``where`` the config's own path)."""
        path = f"{where}.{self.field}" if where and self.field else where or self.field
        return FieldError(path, self.problem)

    def line(self, where: str) -> str:
        """The one line of a suite's error: ``where.field: problem``."""
        return str(self.at(where))


def short(value: Any, limit: int = 40) -> str:
    """``repr(value)`` cut to ``limit`` characters: an error message never echoes a large input."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


MAX_INTEGER = 2**53
"""Largest integer a setting may hold. Every integer up to it is exact as a float, so YAML's
``1.0e6`` is the count it reads as; a float above it (``1.0e300``) is no sensible integer, and
no count, size or seed of a study comes near it."""


def is_number(value: Any) -> bool:
    """An int or a float, never a bool (YAML's ``yes`` and ``no`` load as bools, and a bool is
    an int to Python): the one "a number, not a bool" check."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def is_integer(value: Any) -> bool:
    """An integer (Python's or numpy's), never a bool: the one "an integer, not a bool" check."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def integer(value: Any) -> int:
    """``value`` as an int: an int, or a float that is one (``2.0``, ``1.0e6``), at most
    :data:`MAX_INTEGER` in size; never a bool or a string.

    Raises:
        ValueError: ``must be an integer, got 2.5`` (the caller prefixes the field's name).
    """
    if isinstance(value, float) and value.is_integer() and abs(value) <= MAX_INTEGER:
        value = int(value)
    if isinstance(value, float) and value.is_integer():
        raise ValueError(
            f"must be an integer of at most 2**53, got {value:g}, which is no sensible integer"
        )
    if not (isinstance(value, int) and is_number(value)):
        raise ValueError(f"must be an integer, got {short(value)}")
    if abs(value) > MAX_INTEGER:
        raise ValueError(
            f"must be an integer of at most 2**53, got {short(value)}, which is no sensible integer"
        )
    return value


def _optional(hint: Any) -> tuple[Any, bool]:
    """``(base, optional)`` of a field's type hint: ``int | None`` is ``(int, True)``."""
    if get_origin(hint) in (Union, types.UnionType):
        args = [a for a in get_args(hint) if a is not type(None)]
        if len(args) == 1 and len(args) < len(get_args(hint)):
            return args[0], True
    return hint, False


def choices(hint: Any) -> tuple[Any, ...] | None:
    """The values a ``Literal[...]`` hint allows (through ``| None`` too); None for any
    other hint. A field's legal values are written once, in its annotation."""
    base, _ = _optional(hint)
    return get_args(base) if get_origin(base) is Literal else None


def choice_words(values: tuple[Any, ...], optional: bool = False) -> str:
    """``'tanh' or 'relu'``, ``'a', 'b' or 'c', or null``: the allowed values in a message."""
    quoted = [repr(v) for v in values]
    text = quoted[0] if len(quoted) == 1 else f"{', '.join(quoted[:-1])} or {quoted[-1]}"
    return f"{text}, or null" if optional else text


@functools.cache
def field_hints(cls: type) -> dict[str, Any]:
    """The type hint of each field of the dataclass ``cls``, resolved (a module written with
    ``from __future__ import annotations`` keeps them as strings). A hint that cannot be
    resolved here (a name imported only for type checkers) is ``Any``: not checked."""
    try:
        return typing.get_type_hints(cls)
    except Exception:  # one unresolvable hint: resolve the others one by one
        hints: dict[str, Any] = {}
        for klass in reversed(cls.__mro__):
            namespace = vars(sys.modules.get(klass.__module__, object()))
            for name, hint in vars(klass).get("__annotations__", {}).items():
                try:
                    hints[name] = eval(hint, dict(namespace)) if isinstance(hint, str) else hint
                except Exception:
                    hints[name] = Any
        return hints


def coerce(name: str, hint: Any, value: Any) -> Any:
    """``value`` checked against a field's type hint (``float``, ``int``, ``bool``, a
    ``Literal``, ``tuple[int, ...]``, each possibly ``| None``), ints widened to float.

    Raises:
        FieldError: the value does not fit, naming ``name`` and what is allowed.
    """
    base, optional = _optional(hint)
    if value is None:
        if optional:
            return None
        raise FieldError(name, "must not be empty")
    if base is float:
        if not is_number(value):
            raise FieldError(name, f"must be a number, got {short(value)}")
        if not math.isfinite(value):
            raise FieldError(name, f"must be a finite number, got {value}")
        return float(value)
    if base is int:
        try:
            return integer(value)
        except ValueError as exc:
            raise FieldError(name, str(exc)) from None
    if base is bool:
        if not isinstance(value, bool):
            raise FieldError(name, f"must be true or false, got {short(value)}")
        return value
    allowed = choices(base)
    if allowed is not None:
        if value not in allowed:
            raise FieldError(name, f"must be one of {', '.join(allowed)}, got {short(value)}")
        return value
    if get_origin(base) is tuple and get_args(base)[:1] == (int,):
        if not (
            isinstance(value, (list, tuple))
            and value
            and all(isinstance(v, int) and is_number(v) for v in value)
        ):
            raise FieldError(name, f"must be a list of integers, got {short(value)}")
        return tuple(value)
    return value


def coerce_fields(cls: type, values: dict[str, Any]) -> dict[str, Any]:
    """Every entry of ``values`` coerced per the dataclass ``cls``'s field type hints."""
    hints = field_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    return {k: coerce(k, hints[k], v) if k in names else v for k, v in values.items()}
