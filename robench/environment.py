"""The numeric environment: the dependency versions a declared core version stands for.

A trial's numbers depend on more than robench's own code. The simulator (MuJoCo), numpy and
Gymnasium's environments compute the physics, the arithmetic and the observations; a new
release of any of them may move the round-off of every trajectory. So a declared core version
(:data:`robench.versions.CORE_VERSION`) stands for robench's computation *on* the versions in
:data:`DECLARED` (those that made its golden files and the committed reference stores), and the
lock file ``requirements/lock.txt`` installs exactly those (``make test``, ``make run``).

What robench does when the installed versions differ from a store's trials
(docs/reproducibility.md):

- a finished trial stays **done** (its declared versions are still current, and its numbers are
  what they are), but ``robench run`` prints one line naming each version that differs, since a
  new trial would be made on other physics or arithmetic than the ones it is pooled with;
- ``robench report`` says when the trials it pools were made under different versions;
- the golden test fails first with one line that names both versions.

Moving one of :data:`DECLARED` to a version that changes a fixed spec's numbers is a core
version bump, with its golden files and its own learning check; never a silent change.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping
from typing import Any

__all__ = [
    "DECLARED",
    "NUMERIC_PACKAGES",
    "differences",
    "installed",
    "main",
    "mismatch_line",
    "mixed_line",
    "recorded_sets",
]

NUMERIC_PACKAGES = ("mujoco", "numpy", "gymnasium")
"""The packages whose version a trial's numbers depend on (each recorded in ``trial.json``'s
``provenance.versions``)."""

DECLARED: dict[int, dict[str, str]] = {
    0: {"mujoco": "4.0.1", "numpy": "2.4.6", "gymnasium": "1.4.0"},
}
"""Per core version: the versions of :data:`NUMERIC_PACKAGES` it stands for. They made the
golden files (``tests/golden/core-v<C>/``) and the reference stores, and the lock pins them (a
test checks that ``requirements/lock.txt`` agrees)."""

FIX = "`make install` (or `pip install -r requirements/lock.txt`) installs the locked versions"


def installed(names: Iterable[str] = NUMERIC_PACKAGES) -> dict[str, str | None]:
    """The installed version of each of ``names`` (None where absent); by default
    :data:`NUMERIC_PACKAGES`."""
    from importlib.metadata import PackageNotFoundError, version

    out: dict[str, str | None] = {}
    for name in names:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def differences(
    recorded: Mapping[str, Any], current: Mapping[str, Any] | None = None
) -> dict[str, tuple[str, str]]:
    """``{package: (recorded, current)}`` for each of :data:`NUMERIC_PACKAGES` whose version
    differs; a package that ``recorded`` does not name is not compared (old records)."""
    current = installed() if current is None else current
    out = {}
    for name in NUMERIC_PACKAGES:
        was = recorded.get(name)
        if isinstance(was, str) and was != current.get(name):
            out[name] = (was, str(current.get(name)))
    return out


def _recorded(provenances: Iterable[Mapping[str, Any]]) -> Counter:
    """``{((package, version), ...): trials}`` over the records' ``provenance.versions``."""
    seen: Counter = Counter()
    for prov in provenances:
        versions = prov.get("versions") if isinstance(prov, Mapping) else None
        if not isinstance(versions, Mapping):
            continue
        key = tuple((n, versions[n]) for n in NUMERIC_PACKAGES if isinstance(versions.get(n), str))
        if key:
            seen[key] += 1
    return seen


def _describe(key: tuple) -> str:
    return ", ".join(f"{n} {v}" for n, v in key)


def recorded_sets(provenances: Iterable[Mapping[str, Any]]) -> dict[str, int]:
    """``{"mujoco 4.0.1, numpy 2.4.6, gymnasium 1.4.0": trials, …}``, most trials first, over
    the records that name any of :data:`NUMERIC_PACKAGES`."""
    return {_describe(key): n for key, n in _recorded(provenances).most_common()}


def mismatch_line(
    provenances: Iterable[Mapping[str, Any]], current: Mapping[str, Any] | None = None
) -> str | None:
    """One line when finished trials (their ``provenance`` dicts) recorded another version of a
    numeric package than the installed one; None when all agree (or none recorded any)."""
    current = installed() if current is None else current
    seen = _recorded(provenances)
    differ: Counter = Counter()
    for key, n in seen.items():
        diff = differences(dict(key), current)
        if diff:
            differ[tuple(sorted(diff.items()))] += n
    if not differ:
        return None
    total = sum(seen.values())
    parts = []
    for diff, n in differ.most_common():
        changes = ", ".join(f"{name} {was} (installed {now})" for name, (was, now) in diff)
        parts.append(f"{n} of {total} finished trials ran under {changes}")
    return (
        "; ".join(parts)
        + ": they stay done, but new trials may differ from them in round-off and a resumed "
        f"checkpoint is no longer bit-identical; {FIX}"
    )


def mixed_line(provenances: Iterable[Mapping[str, Any]]) -> str | None:
    """One line when the trials (their ``provenance`` dicts) were made under more than one set
    of numeric package versions; None when they share one."""
    seen = recorded_sets(provenances)
    if len(seen) < 2:
        return None
    groups = "; ".join(f"{name}: {n}" for name, n in seen.items())
    return (
        f"the trials pooled here ran under {len(seen)} sets of simulator/numpy/gymnasium "
        f"versions ({groups}); their numbers may differ in round-off"
    )


def main() -> int:
    """``python -m robench.environment``: one line, the installed numeric versions against the
    current core version's; exit 1 when they differ (``make install`` runs it last)."""
    from robench.versions import CORE_VERSION

    declared = DECLARED.get(CORE_VERSION, {})
    diff = differences(declared)
    now = ", ".join(f"{n} {v}" for n, v in installed().items())
    if diff:
        changes = ", ".join(
            f"{n} {now_} (core v{CORE_VERSION}: {was})" for n, (was, now_) in diff.items()
        )
        print(f"robench: installed {changes}; {FIX}")
        return 1
    print(f"robench: {now}, the versions core v{CORE_VERSION} stands for")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
