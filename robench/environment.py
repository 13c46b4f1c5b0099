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
    "COORDINATES",
    "DECLARED",
    "NUMERIC_PACKAGES",
    "PLATFORM",
    "coordinates",
    "differences",
    "here",
    "installed",
    "main",
    "mismatch_line",
    "mixed_line",
    "platform_line",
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


PLATFORM = "platform"
"""The key of the numeric platform (:func:`robench.numeric.platform_id`) beside the package
versions: a trial's ``provenance.numeric_platform.id``, a golden file's ``environment``."""

COORDINATES = (*NUMERIC_PACKAGES, PLATFORM)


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


def here() -> dict[str, str | None]:
    """What this process computes with: :func:`installed` and, as ``platform``, the numeric
    platform (:func:`robench.numeric.platform_id`)."""
    from robench import numeric

    return {**installed(), PLATFORM: numeric.platform_id()}


def coordinates(provenance: Mapping[str, Any]) -> dict[str, str]:
    """What a trial's ``provenance`` recorded of :data:`COORDINATES`: its package versions and
    its numeric platform's id (each only where recorded)."""
    out: dict[str, str] = {}
    versions = provenance.get("versions")
    if isinstance(versions, Mapping):
        out.update({n: versions[n] for n in NUMERIC_PACKAGES if isinstance(versions.get(n), str)})
    plat = provenance.get("numeric_platform")
    if isinstance(plat, Mapping) and isinstance(plat.get("id"), str):
        out[PLATFORM] = plat["id"]
    return out


def differences(
    recorded: Mapping[str, Any], current: Mapping[str, Any] | None = None
) -> dict[str, tuple[str, str]]:
    """``{name: (recorded, current)}`` for each of :data:`COORDINATES` (the numeric packages,
    then ``platform``) that differs; one that ``recorded`` does not name is not compared (old
    records). ``current`` defaults to this process's (:func:`here`)."""
    if current is None:
        current = here()
    out = {}
    for name in COORDINATES:
        was = recorded.get(name)
        if isinstance(was, str) and was != current.get(name):
            out[name] = (was, str(current.get(name)))
    return out


def _recorded(provenances: Iterable[Mapping[str, Any]]) -> Counter:
    """``{((name, value), ...): trials}`` over the records' coordinates."""
    seen: Counter = Counter()
    for prov in provenances:
        coords = coordinates(prov) if isinstance(prov, Mapping) else {}
        key = tuple((n, coords[n]) for n in COORDINATES if n in coords)
        if key:
            seen[key] += 1
    return seen


def _describe(key: tuple) -> str:
    return ", ".join(f"numeric platform {v}" if n == PLATFORM else f"{n} {v}" for n, v in key)


def recorded_sets(provenances: Iterable[Mapping[str, Any]]) -> dict[str, int]:
    """``{"mujoco 4.0.1, numpy 2.4.6, gymnasium 1.4.0, numeric platform x86_64 …": trials,
    …}``, most trials first, over the records that name any of :data:`COORDINATES`."""
    return {_describe(key): n for key, n in _recorded(provenances).most_common()}


def _change(name: str, was: str, now: str) -> str:
    if name == PLATFORM:
        return f"numeric platform {was} (here {now})"
    return f"{name} {was} (installed {now})"


def mismatch_line(
    provenances: Iterable[Mapping[str, Any]], current: Mapping[str, Any] | None = None
) -> str | None:
    """One line when finished trials (their ``provenance`` dicts) recorded another version of a
    numeric package, or another numeric platform, than this process has, or recorded no
    platform at all (made before robench recorded one); None when all agree."""
    if current is None:
        current = here()
    provenances = [p for p in provenances if isinstance(p, Mapping)]
    seen = _recorded(provenances)
    differ: Counter = Counter()
    for key, n in seen.items():
        diff = differences(dict(key), current)
        if diff:
            differ[tuple(sorted(diff.items(), key=lambda kv: COORDINATES.index(kv[0])))] += n
    no_platform = sum(1 for p in provenances if PLATFORM not in coordinates(p))
    if not differ and not no_platform:
        return None
    total = len(provenances)
    parts = []
    for diff, n in differ.most_common():
        changes = ", ".join(_change(name, was, now) for name, (was, now) in diff)
        parts.append(f"{n} of {total} finished trials ran under {changes}")
    if no_platform:
        parts.append(
            f"{no_platform} of {total} finished trials recorded no numeric platform (made "
            "before robench recorded one)"
        )
    fix = FIX if any(name != PLATFORM for diff in differ for name, _ in diff) else PLATFORM_FIX
    return (
        "; ".join(parts)
        + ": they stay done, but new trials may differ from them in round-off and a resumed "
        f"checkpoint is no longer bit-identical; {fix}"
    )


PLATFORM_FIX = "docs/reproducibility.md says which machines compute the same bits"


def platform_line(
    provenances: Iterable[Mapping[str, Any]], platform: str | None = None
) -> str | None:
    """One line for a report when the trials were made on another numeric platform than this
    process's (``platform``, default :func:`robench.numeric.platform_id`), or recorded none;
    None when every trial recorded this one."""
    if platform is None:
        from robench import numeric

        platform = numeric.platform_id()
    recorded = [coordinates(p).get(PLATFORM) for p in provenances if isinstance(p, Mapping)]
    other = Counter(r for r in recorded if r is not None and r != platform)
    unrecorded = sum(1 for r in recorded if r is None)
    if not other and not unrecorded:
        return None
    parts = [f"{n} of {len(recorded)} made on numeric platform {r}" for r, n in other.items()]
    if unrecorded:
        parts.append(f"{unrecorded} of {len(recorded)} recorded no numeric platform")
    return (
        f"of the trials reported, {'; '.join(parts)} (this machine: {platform}): their numbers "
        f"are theirs, but retrained here they may differ in round-off; {PLATFORM_FIX}"
    )


def mixed_line(provenances: Iterable[Mapping[str, Any]]) -> str | None:
    """One line when the trials (their ``provenance`` dicts) were made under more than one set
    of numeric package versions and numeric platform; None when they share one."""
    seen = recorded_sets(provenances)
    if len(seen) < 2:
        return None
    groups = "; ".join(f"{name}: {n}" for name, n in seen.items())
    return (
        f"the trials pooled here ran under {len(seen)} sets of simulator/numpy/gymnasium "
        f"versions and numeric platforms ({groups}); their numbers may differ in round-off"
    )


def main() -> int:
    """``python -m robench.environment``: one line, the installed numeric versions against the
    current core version's; exit 1 when they differ (``make install`` runs it last)."""
    from robench import numeric
    from robench.versions import CORE_VERSION

    declared = DECLARED.get(CORE_VERSION, {})
    diff = differences(declared, installed())
    now = ", ".join(f"{n} {v}" for n, v in installed().items())
    plat = numeric.record()
    want = numeric.DECLARED.get(CORE_VERSION)
    if diff:
        changes = ", ".join(
            f"{n} {now_} (core v{CORE_VERSION}: {was})" for n, (was, now_) in diff.items()
        )
        print(f"robench: installed {changes}; {FIX}")
        return 1
    print(f"robench: {now}, the versions core v{CORE_VERSION} stands for")
    if plat["id"] == want:
        print(f"robench: numeric platform {numeric.describe(plat)}, the golden files' one")
    else:  # another platform runs, and its numbers are its own: said, not refused
        print(
            f"robench: numeric platform {numeric.describe(plat)}; the golden files were made on "
            f"{want}, so the golden test will say its digests do not apply here "
            f"({PLATFORM_FIX})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
