"""What computed a store's finished trials: declared core versions, source hashes, robench
versions, git commits and dates, from the trials' records alone."""

from __future__ import annotations

from typing import Any

import pandas as pd


def trial_provenance(planned: pd.DataFrame) -> dict[str, Any]:
    """What computed the finished trials of ``planned``, from their records: ``done`` and
    ``planned`` (counts), ``core_versions`` (``v0``; ``unknown`` for a record whose versions
    were never mapped), ``source_hashes``, ``robench`` (package versions) and ``git_commits``
    (each ``{value: trials}``, most trials first; ``unrecorded`` where a trial lacks it),
    ``plugins`` (each plugin and the first 12 digits of its sha256: trials) and
    ``first``/``last`` (the earliest and latest finishing dates, ISO 8601), ``environments``
    (the simulator, numpy and Gymnasium versions, ``"mujoco 4.0.1, numpy 2.4.6, gymnasium
    1.4.0"``: trials; ``unrecorded`` for a record without them) and ``environment_mixed`` (one
    line when the trials ran under more than one such set, else None) and ``platform_note``
    (one line when trials were made on another numeric platform than this process's, or
    recorded none, else None)."""
    from collections import Counter

    from robench import environment
    from robench.record import TrialRecord

    done = planned[planned["status"] == "done"]
    cores, sources, packages, commits, dates = Counter(), Counter(), Counter(), Counter(), []
    plugins: Counter = Counter()
    provenances = []
    for path in done["path"]:
        record = TrialRecord.read_or_none(path)
        versions = None if record is None else record.versions
        prov = {} if record is None else record.provenance
        packages_seen = prov.get("versions") if isinstance(prov.get("versions"), dict) else {}
        cores["unknown" if versions is None else f"v{versions.core}"] += 1
        sources[str((record and record.source_hash) or "unrecorded")] += 1
        packages[str(packages_seen.get("robench") or "unrecorded")] += 1
        provenances.append(prov)
        commits[str(prov.get("git_commit") or "unrecorded")] += 1
        if isinstance(prov.get("date"), str):
            dates.append(prov["date"])
        for p in (record.spec.get("plugins") if record is not None else None) or []:
            if isinstance(p, dict) and isinstance(p.get("name"), str):
                plugins[f"{p['name']} (sha256 {str(p.get('sha256', ''))[:12]})"] += 1
    return {
        "done": len(done),
        "planned": len(planned),
        "core_versions": dict(cores.most_common()),
        "source_hashes": dict(sources.most_common()),
        "robench": dict(packages.most_common()),
        "git_commits": dict(commits.most_common()),
        "plugins": dict(plugins.most_common()),
        "environments": _environments(provenances),
        "environment_mixed": environment.mixed_line(provenances),
        "platform_note": environment.platform_line(provenances),
        "first": min(dates) if dates else None,
        "last": max(dates) if dates else None,
    }


def _environments(provenances: list) -> dict[str, int]:
    """The numeric versions' sets with their trials, ``unrecorded`` for records without any."""
    from robench import environment

    sets = environment.recorded_sets(provenances)
    unrecorded = len(provenances) - sum(sets.values())
    return {**sets, "unrecorded": unrecorded} if unrecorded else sets
