"""Numbers in words, for every message robench prints: ``plural(1, "trial")`` is "1 trial",
``ordinal(2)`` is "2nd", ``perfect_power(2)`` is "a perfect square", ``compact(200_000)`` is
"200k" (never "trial(s)" or "2-th")."""

from __future__ import annotations

__all__ = ["compact", "ordinal", "perfect_power", "plural"]


def plural(n: int | float, word: str, many: str | None = None) -> str:
    """``n`` and ``word``, in the plural unless ``n`` is 1: ``1 trial``, ``3 trials``,
    ``2 trial folders``; ``many`` gives an irregular plural (``plural(2, "entry", "entries")``)."""
    if n == 1:
        return f"{n:,} {word}" if isinstance(n, int) else f"{n:g} {word}"
    count = f"{n:,}" if isinstance(n, int) else f"{n:g}"
    return f"{count} {many or word + 's'}"


def ordinal(n: int) -> str:
    """``1st``, ``2nd``, ``3rd``, ``4th``, ``11th``, ``12th``, ``13th``, ``21st``, ``22nd``."""
    if 10 <= n % 100 <= 20:
        return f"{n}th"
    return f"{n}{ {1: 'st', 2: 'nd', 3: 'rd'}.get(n % 10, 'th') }"


def perfect_power(d: int) -> str:
    """What a number of blocks over ``d`` parameters must be: ``a whole number`` (d = 1), ``a
    perfect square``, ``a perfect cube``, ``a perfect 4th power``."""
    return {1: "a whole number", 2: "a perfect square", 3: "a perfect cube"}.get(
        d, f"a perfect {ordinal(d)} power"
    )


def compact(n: int) -> str:
    """``10M``, ``200k``, ``25.6M``, ``999``: a count of env steps in three figures, as the
    iteration table and ``robench check`` write a budget."""
    for size, suffix in ((1_000_000, "M"), (1_000, "k")):
        if n >= size:
            return f"{n / size:,.3g}{suffix}"
    return f"{n:,}"
