"""Declared versions: what enters a trial id, how old records migrate, what makes a trial stale.

The stores committed under ``results/reference`` are the contract: they were computed before
versions were declared, and every one of their trials stays current and keeps its id."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from robench.record import TrialRecord, record_text
from robench.trial import TrialSpec
from robench.versions import CORE_VERSION, MIGRATED_SOURCE_HASHES, STORE_FORMAT, Versions

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "results" / "reference"


def test_initial_versions_enter_no_id():
    assert Versions(0, 0, 0).in_id() == {}
    assert Versions(1, 0, 3).in_id() == {"core": 1}
    assert Versions(0, 2, 0).in_id() == {"method": 2}
    spec = TrialSpec("dr-g", "hopper", 2, 1000)
    assert "versions" not in spec.resolved
    assert spec.versions() == Versions(CORE_VERSION, 0, 0)


def test_a_bumped_method_or_core_version_is_a_new_trial(monkeypatch):
    from robench.methods.dr import DRGaussian

    spec = TrialSpec("dr-g", "hopper", 2, 1000)
    before = spec.id
    monkeypatch.setattr(DRGaussian, "version", 1)
    assert spec.resolved["versions"] == {"method": 1}
    bumped = spec.id
    assert bumped != before
    assert TrialSpec("dr-u", "hopper", 2, 1000).resolved.get("versions") is None  # only dr-g
    monkeypatch.setattr("robench.spec.CORE_VERSION", 1)
    assert spec.resolved["versions"] == {"core": 1, "method": 1}
    assert spec.versions() == Versions(1, 1, 0)
    assert spec.id not in (before, bumped)


def test_format_0_records_are_migrated_once():
    old = {"trial_id": "a", "spec": {"task": "hopper-v0", "method": "dr-g", "seed": 2}}
    mapped = TrialRecord.from_dict({**old, "code_version": "0c6d1d812520"})
    assert mapped.format == 0 and mapped.versions == Versions(0, 0, 0)
    assert mapped.source_hash == "0c6d1d812520"
    assert TrialRecord.from_dict(old).versions == Versions(MIGRATED_SOURCE_HASHES[None], 0, 0)
    unmapped = TrialRecord.from_dict({**old, "code_version": "ffffffffffff"})
    assert unmapped.versions is None and unmapped.source_hash == "ffffffffffff"
    task_v3 = {**old, "spec": {**old["spec"], "task": "hopper-v3"}}
    assert TrialRecord.from_dict({**task_v3, "code_version": "0c6d1d812520"}).versions.task == 3


def test_a_current_record_round_trips_through_the_one_writer():
    info = {
        "trial_id": "abc",
        "spec": {"task": "reacher-v0", "method": "db-uor", "seed": 4},
        "versions": {"core": 2, "method": 1, "task": 0},
        "provenance": {"source_hash": "123456789abc"},
        "k": 21.0,
        "test_sets": {"in-range": {"E0": -5.0, "worst10": -9.5}},
        "env_steps": 5000,
    }
    text = record_text(info)
    assert json.loads(text)["format"] == STORE_FORMAT and text.endswith("}\n")
    record = TrialRecord.from_dict(json.loads(text))
    assert record.versions == Versions(2, 1, 0) and record.source_hash == "123456789abc"
    assert (record.task, record.method, record.seed, record.k) == ("reacher", "db-uor", 4, 21.0)
    assert record.test == {"E0": -5.0, "worst10": -9.5} and record.env_steps == 5000
    # the versions a record states win over any migration of its source hash
    assert TrialRecord.from_dict({**info, "code_version": "0c6d1d812520"}).versions.core == 2


@pytest.mark.parametrize("suite", ["reduced", "reduced-walker", "mini"])
def test_committed_reference_trials_read_as_initial_versions(suite):
    records = [TrialRecord.read(p.parent) for p in (REFERENCE / suite).glob("*/DONE")]
    assert records and all(r.versions == Versions(0, 0, 0) for r in records)


def test_reference_store_is_current_whatever_the_source_bytes(tmp_path, monkeypatch):
    """A docstring edit changes the source hash: the reduced store must stay complete and
    current (nothing to train, nothing stale), which the source hash alone once broke."""
    from robench.method import make_method
    from robench.study.executors import LocalExecutor
    from robench.study.runner import run_suite
    from robench.study.suite import load_suite

    manifest = json.loads((REFERENCE / "reduced" / "suite.json").read_text())
    # the UOR methods are at version 1 since the ablation (issue 23): their trials, and only
    # theirs, are new ones; at their version 0 the store is the whole plan
    now = {t.id: t for t in load_suite(ROOT / "suites" / "reduced-first.yaml").trials}
    assert {t.spec.method for tid, t in now.items() if tid not in manifest["trials"]} == {
        "db-uor",
        "df-uor",
    }
    for name in ("db-uor", "df-uor"):
        cls = type(make_method(name, {}))
        monkeypatch.setattr(cls, "version", 0)
        monkeypatch.setattr(cls, "advantage_norm", "batch")
    shutil.copytree(REFERENCE / "reduced", tmp_path / "reduced")
    monkeypatch.setattr("robench.trial._SOURCE_HASH", ["edited-bytes"])
    suite = load_suite(ROOT / "suites" / "reduced-first.yaml")
    summary = run_suite(suite, tmp_path, LocalExecutor(workers=1))
    assert (summary.total, summary.skipped, summary.stale) == (90, 90, 0)
    assert sorted(manifest["trials"]) == sorted(t.id for t in suite.trials)
